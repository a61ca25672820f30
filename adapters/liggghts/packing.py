# SPDX-License-Identifier: GPL-3.0-or-later
"""Deterministic non-overlapping packs in a region: a jittered (random) or a plain cubic lattice.

Both arrangements start from a cubic lattice of cells whose spheres lie wholly inside the region;
``count`` cells are drawn without replacement with ``seed``, and each sphere gets a radius drawn
from the number fractions. Spheres cannot overlap since each stays inside its own cell.

* ``lattice``: cells of edge h = 2 r_max (1 + gap), each sphere at its cell's centre. Spheres sit
  exactly above each other: a multi-layer pack dropped on a plate first stands in columns, then
  collapses when round-off breaks the symmetry.
* ``random`` (the default): cells of edge h = 2 r_max (1 + gap) + r_max / 2, each sphere moved
  from its cell's centre by an offset drawn uniformly in [-(h/2 - r), h/2 - r] along each axis (at
  least r_max / 4 each way), so that no two spheres share a vertical line and the pack settles at
  once. About half as many cells fit in a region as with ``lattice`` (for gap 0.05).
"""

from __future__ import annotations

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.spec import CylinderRegion, Pack, PackArrangement

__all__ = ["pack_positions", "cell_size"]


def cell_size(pack: Pack) -> float:
    """The edge of a pack's lattice cells [m] (see the module docstring)."""
    h = 2.0 * pack.radius_max * (1.0 + pack.gap)
    return h + 0.5 * pack.radius_max if pack.arrangement is PackArrangement.RANDOM else h


def pack_positions(pack: Pack, where: str = "pack") -> tuple[np.ndarray, np.ndarray]:
    """Return (positions (count, 3), radii (count,)) for a pack; the same on every rank."""
    rmax = pack.radius_max
    h = cell_size(pack)
    lo, hi = pack.region.bounds()
    random = pack.arrangement is PackArrangement.RANDOM
    # how far a cell's sphere can reach from the cell centre, along an axis and across the cylinder
    reach = h / 2 if random else rmax
    axes = [np.arange(lo[k] + reach, hi[k] - reach + 1e-12 * h, h) for k in range(3)]
    if any(a.size == 0 for a in axes):
        raise ConfigError(
            f"{where}.region: given a region {lo.tolist()}..{hi.tolist()}, expected room for at "
            f"least one cell of {h:.3g} m (spheres of radius {rmax}, arrangement "
            f"{pack.arrangement.value})"
        )
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    # a cell belongs to the region when the sphere it holds does, wherever it moves in the cell
    if random and isinstance(pack.region, CylinderRegion):
        reach *= np.sqrt(2.0)  # the cell's corner across the axis
    sites = grid[pack.region.contains(grid, reach * (1.0 - 1e-12))]
    if len(sites) < pack.count:
        raise ConfigError(
            f"{where}.count: given {pack.count}, expected at most {len(sites)} spheres of radius "
            f"{rmax} (gap {pack.gap}, arrangement {pack.arrangement.value}) in this region; enlarge "
            "the region or lower the count"
        )
    rng = np.random.default_rng(pack.seed)
    chosen = np.sort(rng.choice(len(sites), size=pack.count, replace=False))
    radii = rng.choice(np.asarray(pack.radii), size=pack.count, p=np.asarray(pack.fractions))
    x = sites[chosen]
    if random:
        room = (h / 2 - radii)[:, None]
        x = x + rng.uniform(-1.0, 1.0, size=x.shape) * room
    return x, radii
