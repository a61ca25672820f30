# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures and numbers of the rockfall case from a results folder.

    docker/env.sh python3 cases/rockfall_net/make_figures.py results/rockfall_net [figures-dir]

Writes side.png (the ropes and the boulder seen along the ropes' spacing, y, at a few times, and
from the side) and history.png (the boulder's height and speed, the ropes' contact forces), and
prints the case's numbers: the peak force on the ropes, the stopping distance, the rebound speed,
the energy balance and the iterations per step. The energy balance is the independent check: the
system is conservative (no damping, elastic contact), so the boulder's kinetic energy plus m g z
plus the ropes' kinetic and strain energy must stay what it was at the start, once the contact
(whose spring energy the audit does not book for beams with several contacts) is over.
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import matplotlib
import numpy as np
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

G = 9.81


def main(out: Path, figs: Path) -> None:
    """Write the two figures and print the numbers."""
    figs.mkdir(parents=True, exist_ok=True)
    with h5py.File(out / "results.h5", "r") as f:
        t = f["time"][()]
        xp = f["particles/position"][:, 0, :]
        vz = f["particles/velocity"][:, 0, 2]
        r = float(np.ravel(f["particles/radius"][()])[0])
        names = sorted(k for k in f["structures"])
        ref = {n: f[f"structures/{n}/reference_position"][()] for n in names}
        disp = {n: f[f"structures/{n}/displacement"][()] for n in names}
        fz = {n: -f[f"structures/{n}/contact_force"][:, 2] for n in names}  # upward on the boulder
        e = {k: f[f"energy/{k}"][()] for k in ("kinetic_particles", "kinetic_structures", "strain")}
        attrs = dict(f.attrs)
    m = 2650.0 * 4.0 / 3.0 * np.pi * r**3
    e0 = float(e["kinetic_particles"][0])
    total = sum(fz.values())
    touch = np.flatnonzero(total > 0.0)
    low = int(np.argmin(xp[:, 2]))
    mech = e["kinetic_particles"] + m * G * xp[:, 2] + e["kinetic_structures"] + e["strain"]
    after = t > t[touch[-1]] if touch.size else np.ones_like(t, bool)
    steps = round(t[-1] / float(yaml.safe_load(attrs["scene_yaml"])["time"]["dt"]))  # coupling steps
    print(f"boulder {m:.1f} kg, E0 = {e0:.1f} J; ropes {', '.join(names)}")
    print(f"contact {t[touch[0]] * 1e3:.1f} .. {t[touch[-1]] * 1e3:.1f} ms (frames)")
    peak = int(np.argmax(total))
    each = ", ".join(f"{n} {fz[n].max() / 1e3:.1f} kN" for n in names)
    print(f"peak force on the ropes {total.max() / 1e3:.1f} kN at t = {t[peak] * 1e3:.1f} ms; {each}")
    sag = max(-d[:, :, 2].min() for d in disp.values())
    print(f"stopping distance {(xp[0, 2] - xp[low, 2]) * 1e3:.1f} mm (lowest at t = {t[low] * 1e3:.1f} ms); "
          f"largest rope sag {sag * 1e3:.1f} mm")
    print(f"speed after the contact {vz[touch[-1] + 1]:.3f} m/s upward (in {-vz[0]:.3f} m/s)")
    gap = np.max(np.abs(mech[after] - mech[0])) / e0
    held = (e["kinetic_structures"][-1] + e["strain"][-1]) / e0
    print(f"energy balance after the contact: max |E - E0| = {gap:.2e} E0; ropes hold {held:.4f} E0 at end")
    its, bad, drops = attrs["iterations_total"], attrs["unconverged_steps"], attrs.get("qn_resets", 0)
    print(f"iterations {its} over {steps} steps, unconverged {bad}, quasi-Newton drops {drops}")

    first, last = (int(touch[0]), int(touch[-1])) if touch.size else (0, len(t) - 1)
    picks = [0, first + (low - first) // 2, low, last]
    fig, axes = plt.subplots(2, 1, figsize=(9, 7.5))
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(picks)))
    for c, i in zip(colours, picks, strict=True):
        for n in names:
            x = ref[n] + disp[n][i]
            axes[0].plot(x[:, 0], x[:, 2], color=c, lw=1.2)
        axes[0].add_patch(plt.Circle((xp[i, 0], xp[i, 2]), r, fill=False, color=c, lw=1.0))
        axes[0].plot([], [], color=c, label=f"t = {t[i] * 1e3:.1f} ms")
    axes[0].set_aspect("equal")
    axes[0].set_xlim(-0.05, 2.05)
    axes[0].set_ylim(-0.2, 0.7)
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("z [m]")
    axes[0].set_title("side view (x-z, true scale): the ropes and the boulder")
    axes[0].legend(fontsize=8, loc="upper left")
    mid = names[len(names) // 2]
    for c, i in zip(colours, picks, strict=True):
        x = ref[mid] + disp[mid][i]
        axes[1].plot(x[:, 0], x[:, 2] * 1e3, color=c)
    axes[1].set_xlabel("x [m]")
    axes[1].set_ylabel("z [mm]")
    axes[1].set_title(f"the middle rope ({mid}), z magnified")
    fig.tight_layout()
    fig.savefig(figs / "side.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    axes[0].plot(t * 1e3, (xp[:, 2] - xp[0, 2]) * 1e3)
    axes[0].set_ylabel("boulder z - z0 [mm]")
    axes[1].plot(t * 1e3, vz)
    axes[1].set_ylabel("boulder v_z [m/s]")
    for n in names:
        axes[2].plot(t * 1e3, fz[n] / 1e3, label=n)
    axes[2].plot(t * 1e3, total / 1e3, "k--", label="all")
    axes[2].set_ylabel("force on the boulder [kN]\n(frames: step means)")
    axes[2].set_xlabel("t [ms]")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(figs / "history.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/rockfall_net")
    main(out, Path(sys.argv[2]) if len(sys.argv) > 2 else Path(__file__).resolve().parent / "figures")
