# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures of the rod bundle from a results folder (see README.md).

    docker/env.sh python3 cases/rod_bundle/make_figures.py results/rod_bundle [figures-dir]

Writes snapshots.png (side view x-z of the rods' contact spheres and the balls at six times) and
history.png (the rods' tip displacement and the smallest gap between neighbouring rods), and prints the
numbers of momentum.json if the folder has it (written by run_case.py).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

HERE = Path(__file__).resolve().parent
RODS = ("r1", "r2", "r3")
COLOURS = {"r1": "tab:blue", "r2": "tab:orange", "r3": "tab:green"}
R_ROD = 0.01


def main(out: Path, figs: Path) -> None:
    """Write the figures."""
    figs.mkdir(parents=True, exist_ok=True)
    with h5py.File(out / "results.h5", "r") as f:
        t = f["time"][:]
        ref = {n: f[f"structures/{n}/reference_position"][:] for n in RODS}
        disp = {n: f[f"structures/{n}/displacement"][:] for n in RODS}
        pos = f["particles/position"][:]
        rad = f["particles/radius"][:]
    picks = [int(np.argmin(np.abs(t - tt))) for tt in np.linspace(0.0, t[-1], 6)]
    fig, axes = plt.subplots(1, 6, figsize=(15, 4.2), sharey=True)
    for ax, k in zip(axes, picks, strict=True):
        for n in RODS:
            x = ref[n] + disp[n][k]
            for p in x:
                ax.add_patch(Circle((p[0], p[2]), R_ROD, fc=COLOURS[n], ec="none", alpha=0.35))
            ax.plot(x[:, 0], x[:, 2], color=COLOURS[n], lw=1)
        for p, r in zip(pos[k], rad, strict=True):
            ax.add_patch(Circle((p[0], p[2]), r, fc="0.3", ec="k"))
        ax.axhline(0.0, color="k", lw=2)
        ax.set_xlim(-0.08, 0.12)
        ax.set_ylim(-0.32, 0.01)
        ax.set_aspect("equal")
        ax.set_title(f"t = {1e3 * t[k]:.1f} ms")
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("z [m]")
    fig.suptitle("rod bundle: two balls strike r1, r1 swings into r2, r2 into r3 (contact spheres shaded)", y=1.03)
    fig.tight_layout()
    fig.savefig(figs / "snapshots.png", dpi=110, bbox_inches="tight")  # keep the axis labels
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for n in RODS:
        a1.plot(1e3 * t, 1e3 * disp[n][:, -1, 0], color=COLOURS[n], label=f"{n} tip")
    a1.set_ylabel("tip displacement x [mm]")
    a1.legend(loc="best", fontsize=8)
    for (p, q), c in ((("r1", "r2"), "tab:purple"), (("r2", "r3"), "tab:olive")):
        xp, xq = ref[p][None] + disp[p], ref[q][None] + disp[q]
        d = np.linalg.norm(xp[:, :, None, :] - xq[:, None, :, :], axis=3).min(axis=(1, 2))
        a2.plot(1e3 * t, 1e3 * (d - 2 * R_ROD), color=c, label=f"{p}-{q}")
    a2.axhline(0.0, color="k", lw=0.8)
    a2.set_ylabel("smallest gap between the\nsphere chains (3 mm at the top) [mm]")
    a2.set_xlabel("t [ms]")
    a2.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.subplots_adjust(left=0.14)
    fig.savefig(figs / "history.png", dpi=110)
    plt.close(fig)
    m = out / "momentum.json"
    if m.exists():
        print(json.dumps(json.loads(m.read_text()), indent=1))


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]) if len(sys.argv) > 2 else HERE / "figures")
