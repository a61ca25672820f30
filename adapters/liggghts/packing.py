# SPDX-License-Identifier: GPL-3.0-or-later
"""Deterministic non-overlapping packs: sites of a cubic lattice inside a region, drawn at random."""

from __future__ import annotations

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.spec import Pack

__all__ = ["pack_positions"]


def pack_positions(pack: Pack, where: str = "pack") -> tuple[np.ndarray, np.ndarray]:
    """Return (positions (count, 3), radii (count,)) for a pack; the same on every rank.

    Sites are a cubic lattice of spacing 2 r_max (1 + gap) whose spheres lie wholly inside the
    region; ``count`` of them are drawn without replacement with ``seed``, and each gets a radius
    drawn from the number fractions. Spheres cannot overlap since each fits in its lattice cell.
    """
    rmax = pack.radius_max
    h = 2.0 * rmax * (1.0 + pack.gap)
    lo, hi = pack.region.bounds()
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
