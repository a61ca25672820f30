# SPDX-License-Identifier: GPL-3.0-or-later
"""PNG time-series plots of a ``results.h5`` (matplotlib, Agg backend; no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = ["plot_results"]


def plot_results(out_dir: Path) -> list[Path]:
    """Write ``structures.png``, ``particles.png`` and ``energy.png`` into ``out_dir``; return them."""
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(out_dir) / "results.h5"
    if not path.is_file():
        raise ConfigError(f"given {str(out_dir)!r}, expected a folder with results.h5", "plot")
    written = []
    with h5py.File(path, "r") as f:
        t = f["time"][:]
        if t.size == 0:
            raise ConfigError(f"given {str(path)!r} with no frames, expected at least one", "plot")
        names = list(f.get("structures", {}))
        if names:
            fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
            for name in names:
                g = f[f"structures/{name}"]
                u = g["displacement"][:]
                tip = np.linalg.norm(u[:, -1, :], axis=1) if u.size else np.zeros_like(t)
                ax[0].plot(t, u[:, -1, 0], label=f"{name}: last node u_x")
                ax[0].plot(t, tip, "--", label=f"{name}: last node |u|")
                ax[1].plot(t, np.linalg.norm(g["contact_force"][:], axis=1), label=f"{name}: |contact force|")
            ax[0].set_ylabel("displacement [m]")
            ax[1].set_ylabel("force [N]")
            ax[1].set_xlabel("time [s]")
            for a in ax:
                a.grid(True)
                a.legend(fontsize=8)
            fig.tight_layout()
            written.append(Path(out_dir) / "structures.png")
            fig.savefig(written[-1], dpi=120)
            plt.close(fig)
        if "particles" in f and f["particles/id"].size:
            v = f["particles/velocity"][:]
            fig, ax = plt.subplots(figsize=(7, 4))
            for j in range(min(v.shape[1], 5)):
                ax.plot(t, v[:, j, 0], label=f"particle {int(f['particles/id'][j])}: v_x")
            ax.set_xlabel("time [s]")
            ax.set_ylabel("velocity [m/s]")
            ax.grid(True)
            ax.legend(fontsize=8)
            fig.tight_layout()
            written.append(Path(out_dir) / "particles.png")
            fig.savefig(written[-1], dpi=120)
            plt.close(fig)
        fig, ax = plt.subplots(figsize=(7, 4))
        for term in f["energy"]:
            e = f[f"energy/{term}"][:]
            if np.any(np.isfinite(e)):
                ax.plot(t, e, label=term)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("energy [J]")
        ax.grid(True)
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(Path(out_dir) / "energy.png")
        fig.savefig(written[-1], dpi=120)
        plt.close(fig)
    return written
