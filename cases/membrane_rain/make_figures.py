# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures and checks of a membrane_rain run: the load on the drum and its centre deflection.

    docker/env.sh python3 cases/membrane_rain/make_figures.py RESULTS_DIR [--steady T0] [--out DIR]

Reads ``RESULTS_DIR/results.h5`` and writes into ``--out`` (default RESULTS_DIR):

- ``load.png``: the vertical contact force on the drum against the weight of the grains on it,
  and the drum's centre deflection against the prestressed-membrane formula for that load;
- ``snapshots.png``: side views of the grains and the drum's section (deflection magnified);
- ``checks.json``: the means over the steady window (t >= T0) and their ratios.

The formula: a point load F at radius rho on a drum of radius R and tension T (linear membrane
theory, T lap w = -q) lowers its centre by F ln(R / rho) / (2 pi T) (the disk's Green's function at
the centre, which depends on |x| only). A grain resting on the drum (or on grains on it) puts its
weight m g there, so w0 = sum m g ln(R / rho_i) / (2 pi T); rho is taken at least the grain radius
(the load of a grain at the very centre spreads over its contact and the cells around it).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import matplotlib
import numpy as np
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

G = 9.81


def _scene(f: h5py.File) -> dict:
    return yaml.safe_load(f.attrs["scene_yaml"])


def _velocity(src: Path) -> np.ndarray:
    with h5py.File(src / "results.h5", "r") as f:
        return f["particles/velocity"][:]


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--steady", type=float, default=0.45, help="start of the steady window [s]")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    src = Path(args.dir)
    out = Path(args.out) if args.out else src
    out.mkdir(parents=True, exist_ok=True)
    with h5py.File(src / "results.h5", "r") as f:
        sc = _scene(f)
        t = f["time"][:]
        x = f["particles/position"][:]
        r = f["particles/radius"][:]
        s = f["structures/drum"]
        ref = s["reference_position"][:]
        u = s["displacement"][:]
        force = s["contact_force"][:]
        timings = json.loads(f.attrs.get("timings", "{}"))
    drum = sc["structures"][0]
    R, T = drum["geometry"]["radius"], drum["prestress"]
    rho_p = sc["dem"]["materials"]["bead"]["density"]
    m = 4.0 / 3.0 * np.pi * r**3 * rho_p
    v = _velocity(src)
    rho = np.linalg.norm(x[..., :2], axis=2)
    # arrival: the first frame a grain is within 3 mm of the drum's plane (its sag is below 1.5 mm);
    # its impact speed from its last frame before, falling freely to touch z = 0
    near = np.isfinite(rho) & (x[..., 2] - r[None, :] < 3e-3)
    arrived = np.maximum.accumulate(near, axis=0)
    first = np.where(arrived.any(axis=0), np.argmax(arrived, axis=0), -1)
    k = np.maximum(first - 1, 0)
    idx = np.arange(len(r))
    v_imp = np.sqrt(v[k, idx, 2] ** 2 + 2 * G * np.maximum(x[k, idx, 2] - r, 0.0))
    t_arr = np.where(first > 0, t[np.maximum(first, 0)], np.inf)
    # on the drum: arrived, inside its rim and above the catch floor (NaN: left the box)
    on = arrived & np.isfinite(rho) & (rho < R) & (x[..., 2] > -0.01)
    weight = (on * m[None, :]).sum(axis=1) * G
    green = np.log(R / np.maximum(np.where(on, rho, R), r[None, :])) / (2 * np.pi * T)
    w_formula = (on * m[None, :] * G * green).sum(axis=1)
    centre = int(np.argmin(np.linalg.norm(ref[:, :2], axis=1)))
    w0 = -u[:, centre, 2]
    load = -force[:, 2]
    steady = t >= args.steady - 1e-12
    checks = {
        "steady_window_s": [float(t[steady][0]), float(t[-1])],
        "grains_on_drum": int(on[-1].sum()),
        "grains_total": int(len(r)),
        "mean_load_N": float(load[steady].mean()),
        "weight_on_drum_N": float(weight[steady].mean()),
        "load_over_weight": float(load[steady].mean() / weight[steady].mean()),
        "mean_centre_deflection_m": float(w0[steady].mean()),
        "formula_centre_deflection_m": float(w_formula[steady].mean()),
        "deflection_over_formula": float(w0[steady].mean() / w_formula[steady].mean()),
        "load_std_over_weight": float(load[steady].std() / weight[steady].mean()),
        "arrival_s": [float(t_arr[np.isfinite(t_arr)].min()), float(t_arr[np.isfinite(t_arr)].max())],
        "impact_speed_m_s": [float(v_imp[first > 0].min()), float(v_imp[first > 0].max())],
        "timings_s": timings,
    }
    (out / "checks.json").write_text(json.dumps(checks, indent=2) + "\n")
    print(json.dumps(checks, indent=2))

    fig, ax = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    ax[0].plot(t, load, lw=0.8, label="contact load on the drum (down)")
    ax[0].plot(t, weight, "k--", lw=1.2, label="weight of the grains on the drum")
    ax[0].axvspan(args.steady, t[-1], color="0.9", zorder=-1)
    ax[0].set_ylabel("force [N]")
    ax[0].set_ylim(0, 2.0 * max(weight.max(), 1e-12))
    ax[0].legend(loc="upper right", fontsize=8)
    ax[0].set_title(
        f"mean over the grey window: load / weight = {checks['load_over_weight']:.4f}, "
        f"deflection / formula = {checks['deflection_over_formula']:.4f}",
        fontsize=9,
    )
    ax[1].plot(t, 1e3 * w0, lw=0.8, label="centre deflection (FE)")
    ax[1].plot(t, 1e3 * w_formula, "k--", lw=1.2, label=r"$\sum m g \ln(R/\rho_i) / (2\pi T)$")
    ax[1].axvspan(args.steady, t[-1], color="0.9", zorder=-1)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("deflection [mm]")
    ax[1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "load.png", dpi=120)
    plt.close(fig)

    times = [0.0, 0.08, 0.12, float(t[-1])]
    mag = 10.0
    fig, axes = plt.subplots(1, len(times), figsize=(3.6 * len(times), 3.4), sharey=True)
    band = np.abs(ref[:, 1]) < 0.25 * R / drum["geometry"]["divisions"]
    order = np.argsort(ref[band, 0])
    for a, time in zip(axes, times, strict=True):
        i = int(np.argmin(np.abs(t - time)))
        a.plot(ref[band, 0][order], mag * u[i, band, 2][order], "b-", lw=1.2)
        ok = np.isfinite(x[i, :, 0])
        a.scatter(x[i, ok, 0], x[i, ok, 2], s=4, c="#c33")
        a.set_title(f"t = {t[i]:.3g} s", fontsize=9)
        a.set_xlim(-1.1 * R, 1.1 * R)
        a.set_ylim(-0.03, 0.105)
        a.set_xlabel("x [m]")
        a.set_aspect("equal")
    axes[0].set_ylabel("z [m]")
    fig.suptitle(f"grains on the drum (side view; drum section y = 0, deflection x {mag:g})", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "snapshots.png", dpi=120, bbox_inches="tight")  # keep the axis labels
    plt.close(fig)


if __name__ == "__main__":
    main()
