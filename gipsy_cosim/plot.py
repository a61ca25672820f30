# SPDX-License-Identifier: GPL-3.0-or-later
"""PNG time-series plots of a ``results.h5`` (matplotlib, Agg backend; no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.outdir import fresh

__all__ = ["plot_results"]


def plot_results(out_dir: Path, times: list[float] | None = None, magnify: float = 1.0) -> list[Path]:
    """Write ``structures.png``, ``particles.png``, ``snapshots.png`` and ``energy.png``; return them."""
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
            fig.savefig(fresh(written[-1]), dpi=120)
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
            fig.savefig(fresh(written[-1]), dpi=120)
            plt.close(fig)
        written.append(_snapshots(f, t, Path(out_dir) / "snapshots.png", plt, times, magnify))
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
        fig.savefig(fresh(written[-1]), dpi=120)
        plt.close(fig)
    return written


def _snapshots(
    f, t: np.ndarray, path: Path, plt, times: list[float] | None = None, magnify: float = 1.0, n: int = 6
) -> Path:
    """Side views (the two coordinates of largest extent) of structures and particles.

    At ``times`` (nearest frames; default ``n`` evenly spaced), structure displacements scaled
    by ``magnify``; the axes are the same in every panel.
    """
    if times:
        frames = np.unique([int(np.argmin(np.abs(t - x))) for x in times])
    else:
        frames = np.unique(np.linspace(0, len(t) - 1, n).round().astype(int))
    has_p = "particles" in f and f["particles/id"].size > 0
    views = {}
    for name in f.get("structures", {}):
        g = f[f"structures/{name}"]
        views[name] = g["reference_position"][:][None] + magnify * g["displacement"][:][frames]
    pos = f["particles/position"][:][frames] if has_p else np.zeros((len(frames), 0, 3))
    allp = np.concatenate([v.reshape(-1, 3) for v in views.values()] + [pos.reshape(-1, 3)])
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    rmax = float(f["particles/radius"][:].max()) if has_p else 0.0
    lo, hi = allp.min(axis=0) - rmax, allp.max(axis=0) + rmax
    a, b = sorted(np.argsort(hi - lo)[-2:])
    pad = 0.05 * max(hi[a] - lo[a], hi[b] - lo[b])
    names = "xyz"
    fig, axes = plt.subplots(1, len(frames), figsize=(2.6 * len(frames), 4), sharey=True, squeeze=False)
    for i, (ax, k) in enumerate(zip(axes[0], frames, strict=True)):
        for x in views.values():
            ax.plot(x[i, :, a], x[i, :, b], "-", color="tab:blue", lw=2)
        if has_p:
            for c, rr in zip(pos[i], f["particles/radius"][:], strict=True):
                if np.all(np.isfinite(c)):
                    ax.add_patch(plt.Circle((c[a], c[b]), rr, color="tab:red"))
        ax.set_xlim(lo[a] - pad, hi[a] + pad)
        ax.set_ylim(lo[b] - pad, hi[b] + pad)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t[k]:.3g} s", fontsize=9)
        ax.set_xlabel(f"{names[a]} [m]")
    axes[0][0].set_ylabel(f"{names[b]} [m]")
    if magnify != 1.0:
        fig.suptitle(f"structure displacements x {magnify:g}", fontsize=9)
    fig.tight_layout()
    fig.savefig(fresh(path), dpi=110)
    plt.close(fig)
    return path
