# SPDX-License-Identifier: GPL-3.0-or-later
"""Deterministic non-overlapping packs: sites of a cubic lattice inside a region, drawn at random."""

from __future__ import annotations

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.spec import Pack

__all__ = ["LATTICE_SITES", "pack_positions"]

#: Lattices of at most this many sites (or 4 x count) are enumerated; larger ones are sampled.
LATTICE_SITES = 2**22


def pack_positions(pack: Pack, where: str = "pack") -> tuple[np.ndarray, np.ndarray]:
    """Return (positions (count, 3), radii (count,)) for a pack; the same on every rank.

    Sites are a cubic lattice of spacing 2 r_max (1 + gap) whose spheres lie wholly inside the
    region; ``count`` of them are drawn without replacement with ``seed``, and each gets a radius
    drawn from the number fractions. Spheres cannot overlap since each fits in its lattice cell.
    A lattice of more than :data:`LATTICE_SITES` (and 4 x count) sites is never built: its sites
    are drawn by their indices (memory in proportion to ``count``, not to the region).
    """
    rmax = pack.radius_max
    h = 2.0 * rmax * (1.0 + pack.gap)
    lo, hi = pack.region.bounds()
    if all(hi[k] - lo[k] >= 2.0 * rmax for k in range(3)):
        n_axis = [int(np.floor((hi[k] - lo[k] - 2.0 * rmax) / h + 1e-12)) + 1 for k in range(3)]
        if n_axis[0] * n_axis[1] * n_axis[2] > max(LATTICE_SITES, 4 * pack.count):
            return _sampled(pack, where, lo, rmax, h, n_axis)
    axes = [np.arange(lo[k] + rmax, hi[k] - rmax + 1e-12 * h, h) for k in range(3)]
    if any(a.size == 0 for a in axes):
        raise ConfigError(
            f"{where}.region: given a region {lo.tolist()}..{hi.tolist()}, expected room for at "
            f"least one sphere of radius {rmax}"
        )
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    sites = grid[pack.region.contains(grid, rmax * (1.0 - 1e-12))]
    if len(sites) < pack.count:
        raise ConfigError(
            f"{where}.count: given {pack.count}, expected at most {len(sites)} spheres of radius "
            f"{rmax} (gap {pack.gap}) in this region; enlarge the region or lower the count"
        )
    rng = np.random.default_rng(pack.seed)
    chosen = np.sort(rng.choice(len(sites), size=pack.count, replace=False))
    radii = rng.choice(np.asarray(pack.radii), size=pack.count, p=np.asarray(pack.fractions))
    return sites[chosen], radii


def _sampled(
    pack: Pack, where: str, lo: np.ndarray, rmax: float, h: float, n_axis: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` distinct lattice sites inside the region, drawn by index (a huge, sparse lattice)."""
    if max(n_axis) > 2**52:  # indices drawn as floats: exact up to 2^53
        raise ConfigError(
            f"given {rmax:g} m in a region {max(n_axis) * h:.3g} m wide: {max(n_axis):.3g} lattice sites "
            "along an axis, expected at most 2^52 (a larger radius, or a smaller region)",
            f"{where}.radius",
        )
    rng = np.random.default_rng(pack.seed)
    n = np.array(n_axis, dtype=np.int64)
    found = np.empty((0, 3), dtype=np.int64)
    for _ in range(64):
        need = pack.count - len(found)
        idx = (rng.random((2 * need + 64, 3)) * n).astype(np.int64).clip(0, n - 1)
        x = lo + rmax + idx * h
        idx = idx[pack.region.contains(x, rmax * (1.0 - 1e-12))]
        allidx = np.vstack([found, idx])
        _, first = np.unique(allidx, axis=0, return_index=True)
        found = allidx[np.sort(first)][: pack.count]
        if len(found) == pack.count:
            radii = rng.choice(np.asarray(pack.radii), size=pack.count, p=np.asarray(pack.fractions))
            return lo + rmax + found * h, radii
    raise ConfigError(
        f"given {pack.count}, expected fewer spheres of radius {rmax} (gap {pack.gap}): "
        f"{len(found)} distinct places found in this region; enlarge the region or lower the count",
        f"{where}.count",
    )
