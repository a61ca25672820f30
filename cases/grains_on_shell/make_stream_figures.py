# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures and numbers of a case 6.2 stream run (``case_stream.yaml``): load on the chute, weight on it.

The load on the chute against the weight of the grains on it, and a snapshot of the stream.

    docker/env.sh python3 cases/grains_on_shell/make_stream_figures.py RESULTS_DIR [--window 0.5 1.0]
        [--landed 0.4 0.6] [--time 0.8] [--figures DIR]

Writes ``stream_load.png`` (the chute's normal and downhill load against the weight of the grains
on it and that weight plus the momentum the stream brings and takes, and the mass on the chute
against feed rate x residence time) and ``stream_snapshot.png`` (the stream seen from the side,
gravity vertical, and from above) into ``--figures`` (default RESULTS_DIR), and prints the
window's means (README.md, "Case 6.2 with a stream"). The balance: ``stream_balance.py``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stream_balance import balance, window  # noqa: E402

DENSITY = 2000.0  # the grains' [kg/m^3] (case_stream.yaml)
LENGTH = 0.15  # the trough's length [m] (make_mesh.py)
# the grains that can touch the chute within a frame: centres from behind the clamped end to 4 mm
# past the free end (a frame's travel is 1 mm), above 3 mm below the trough (outlets: make_figures)
BOX = ((-0.004, -0.05, -0.003), (LENGTH + 0.004, 0.05, 0.05))


def running(a: np.ndarray, w: int) -> np.ndarray:
    """Running mean over ``w`` samples (full windows only)."""
    return np.convolve(a, np.ones(w) / w, mode="valid")


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--window", type=float, nargs=2, default=[0.5, 1.0], help="the steady window [s]")
    ap.add_argument("--landed", type=float, nargs=2, default=[0.4, 0.6],
                    help="residence over the grains landing in this window [s] (they must leave by the end)")
    ap.add_argument("--time", type=float, default=0.8, help="the snapshot's time [s]")
    ap.add_argument("--figures", default=None, help="where to write the figures (default: DIR)")
    args = ap.parse_args()
    out = Path(args.dir)
    figs = Path(args.figures) if args.figures else out
    b = balance(out, DENSITY, BOX)
    g = b.gravity
    theta = math.atan2(g[0], -g[2])  # the chute's inclination
    t1, t2 = args.window
    w = window(b, t1, t2)
    res = window(b, *args.landed)
    mdot_in = w.mass_rate
    rate = mdot_in / float(np.median(b.mass))
    print(f"inclination {math.degrees(theta):.3g} deg; window {t1:g}-{t2:g} s")
    for name, k, sign in (("normal (-z)", 2, -1.0), ("downhill (+x)", 0, 1.0)):
        ratio = w.load[k] / w.weight_on[k]
        print(f"  {name}: load {sign * w.load[k]:.5g} +- {w.load_sem[k]:.2g} N, weight on chute "
              f"{sign * w.weight_on[k]:.5g} +- {w.weight_sem[k]:.2g} N (ratio {ratio:.4f}); "
              f"brought {sign * w.influx[k]:.4g}, taken {sign * w.outflux[k]:.4g}, "
              f"stored {sign * w.storage[k]:.3g} N; weight + brought - taken - stored "
              f"{sign * (w.weight_on[k] - w.momentum_rate[k]):.5g} N")
    gh = g / np.linalg.norm(g)
    print(f"  along gravity: load {w.load @ gh:.5g} N, weight {w.weight_on @ gh:.5g} N, "
          f"ratio {(w.load @ gh) / (w.weight_on @ gh):.4f}")
    gap = np.linalg.norm(w.load - w.weight_on + w.momentum_rate) / np.linalg.norm(w.weight_on)
    print(f"  identity (2): max residual {w.residual_max:.3g} of W_on per frame; window mean residual "
          f"{gap:.3g} of W_on")
    v_land = w.influx / mdot_in
    v_leave = w.outflux / mdot_in
    print(f"  landing velocity {v_land} m/s, leaving {v_leave} m/s (mass-weighted means)")
    print(f"  feed: landing {mdot_in:.4g} kg/s ({rate:.4g} grains/s; {w.landings} landed, {w.leavings} left, "
          f"{w.leavings_tip} over the free end)")
    print(f"  grains on the chute {w.n_on:.4g}; residence (landing in {args.landed}) "
          f"{res.stay_time:.4g} s over {res.stays} grains ({res.unfinished} still on at the end); "
          f"rate x residence {res.landings / (args.landed[1] - args.landed[0]) * res.stay_time:.4g} grains")

    # ------------------------------------------------------------------ the load figure
    t_leave = float(b.t[b.last[(b.last >= 0) & (b.last < len(b.t) - 1)].min()])  # the first leaving
    wr = max(1, int(round(0.02 / float(np.median(b.dt)))))  # 20 ms
    tr = running(b.t, wr)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for ax, k, sign, label in ((axes[0], 2, -1.0, "normal to the trough (-z)"),
                               (axes[1], 0, 1.0, "downhill, along the trough (+x)")):
        ax.plot(b.t, sign * b.load[:, k], lw=0.3, color="#ccc", label="load on the chute (each 1 ms frame)")
        ax.plot(tr, running(sign * b.load[:, k], wr), color="C0", label="load, running mean 20 ms")
        ax.plot(tr, running(sign * b.weight_on[:, k], wr), color="k", ls="--",
                label="weight of the grains on it")
        # the steady prediction (3): the weight plus mdot (v_land - v_leave), the window's means
        pred = b.weight_on[:, k] + w.influx[k] - np.where(b.t > t_leave, w.outflux[k], 0.0)
        pred = running(sign * pred, wr)
        if k == 0:  # downhill, the filling chute stores momentum: the prediction is for the steady stream
            pred[tr < t_leave + 0.02] = np.nan
        ax.plot(tr, pred, color="C3", lw=1, label="weight + mdot (v_land - v_leave) (steady means)")
        ax.axvspan(t1, t2, color="C2", alpha=0.08,
                   label=f"steady window: load/weight {w.load[k] / w.weight_on[k]:.3f}")
        ax.set_xlabel("t [s]"), ax.set_ylabel("force [N]"), ax.set_title(label, fontsize=10)
        lo, hi = np.percentile(sign * b.load[:, k], [0.5, 99.5])
        ax.set_ylim(min(0.0, lo), 1.3 * max(hi, sign * w.weight_on[k]))
        ax.legend(fontsize=7, loc="lower right")
    ax = axes[2]
    mass_on = b.n_on * float(np.median(b.mass)) * 1e3
    ax.plot(b.t, mass_on, color="k", label="mass of the grains on the chute")
    ax.axhline(mdot_in * res.stay_time * 1e3, color="C1", ls=":",
               label=f"feed {mdot_in * 1e3:.3g} g/s x residence {res.stay_time:.3g} s")
    with h5py.File(out / "results.h5", "r") as f:
        tf = f["time"][:]
        fed = f["flows/inlets/mass_total"][:, 0] * 1e3
        gone = f["flows/outlets/mass_total"][:].sum(axis=1) * 1e3
    ax.plot(tf, fed - gone, color="C2", lw=0.8, label="fed - removed by the outlets (all in the domain)")
    ax.axvspan(t1, t2, color="C2", alpha=0.08)
    ax.set_xlabel("t [s]"), ax.set_ylabel("mass [g]"), ax.set_title("hold-up", fontsize=10)
    ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"case 6.2 with a stream: chute at {math.degrees(theta):.3g} deg, "
                 f"feed {mdot_in * 1e3:.3g} g/s")
    fig.tight_layout()
    fig.savefig(figs / "stream_load.png", dpi=110)
    plt.close(fig)

    # ------------------------------------------------------------------ the snapshot
    with h5py.File(out / "results.h5", "r") as f:
        i = int(np.argmin(np.abs(tf - args.time)))
        x, v = f["particles/position"][i], f["particles/velocity"][i]
        ref = f["structures/chute/reference_position"][:]
    ok = np.all(np.isfinite(x), axis=1)
    x, speed = x[ok], np.linalg.norm(v[ok], axis=1)
    c, s = math.cos(theta), math.sin(theta)

    def lab(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # the chute's frame turned so that g is down
        return p[:, 0] * c + p[:, 2] * s, -p[:, 0] * s + p[:, 2] * c

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6.5), gridspec_kw={"height_ratios": [1.4, 1]})
    bottom = ref[np.abs(ref[:, 1]) < 1e-9]
    rim = ref[np.abs(ref[:, 1]) > ref[:, 1].max() - 1e-9]
    for p, st in ((bottom, "-"), (rim, ":")):
        p = p[np.argsort(p[:, 0])]
        a1.plot(*lab(p), color="#678", ls=st, lw=1.5)
    xl, zl = lab(x)
    top = max(1e-9, float(np.percentile(speed, 99)))
    sc = a1.scatter(xl, zl, c=speed, s=6, cmap="viridis", vmin=0, vmax=top)
    a1.set_aspect("equal"), a1.set_xlabel("along the slope [m]"), a1.set_ylabel("up [m]")
    a1.set_title(f"t = {tf[i]:.3g} s, side view (gravity down; the trough's lowest line solid, its rim "
                 f"dotted); {ok.sum()} grains", fontsize=9)
    fig.colorbar(sc, ax=a1, label="speed [m/s]", shrink=0.8)
    a2.plot([0, LENGTH, LENGTH, 0, 0], [rim[:, 1].min(), rim[:, 1].min(), rim[:, 1].max(), rim[:, 1].max(),
                                        rim[:, 1].min()], color="#678")
    a2.scatter(x[:, 0], x[:, 1], c=speed, s=6, cmap="viridis", vmin=0, vmax=top)
    a2.set_aspect("equal"), a2.set_xlabel("x (along the trough) [m]"), a2.set_ylabel("y [m]")
    a2.set_title("from above (the trough's outline; the inlet at x = 10 mm, the outlet from x = 170 mm)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(figs / "stream_snapshot.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
