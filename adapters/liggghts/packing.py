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

__all__ = ["LATTICE_SITES", "pack_positions", "cell_size"]

#: Lattices of at most this many sites (or 4 x count) are enumerated; larger ones are sampled by
#: index (memory in proportion to ``count``, not to the region).
LATTICE_SITES = 2**22


def cell_size(pack: Pack) -> float:
    """The edge of a pack's lattice cells [m] (see the module docstring)."""
    h = 2.0 * pack.radius_max * (1.0 + pack.gap)
    return h + 0.5 * pack.radius_max if pack.arrangement is PackArrangement.RANDOM else h


def pack_positions(pack: Pack, where: str = "pack") -> tuple[np.ndarray, np.ndarray]:
    """Return (positions (count, 3), radii (count,)) for a pack; the same on every rank.

    A lattice of more than :data:`LATTICE_SITES` (and 4 x count) cells is never built: its cells
    are drawn by their indices.
    """
    rmax = pack.radius_max
    h = cell_size(pack)
    lo, hi = pack.region.bounds()
    random = pack.arrangement is PackArrangement.RANDOM
    # how far a cell's sphere can reach from the cell centre, along an axis and across the cylinder
    reach = h / 2 if random else rmax
    # a cell belongs to the region when the sphere it holds does, wherever it moves in the cell
    inside = reach * (np.sqrt(2.0) if random and isinstance(pack.region, CylinderRegion) else 1.0)
    if all(hi[k] - lo[k] >= 2.0 * reach for k in range(3)):
        n_axis = [int(np.floor((hi[k] - lo[k] - 2.0 * reach) / h + 1e-12)) + 1 for k in range(3)]
        if n_axis[0] * n_axis[1] * n_axis[2] > max(LATTICE_SITES, 4 * pack.count):
            x, radii, rng = _sampled(pack, where, lo + reach, inside, h, n_axis)
            return _jittered(x, radii, h, rng) if random else x, radii
    axes = [np.arange(lo[k] + reach, hi[k] - reach + 1e-12 * h, h) for k in range(3)]
    if any(a.size == 0 for a in axes):
        raise ConfigError(
            f"{where}.region: given a region {lo.tolist()}..{hi.tolist()}, expected room for at "
            f"least one cell of {h:.3g} m (spheres of radius {rmax}, arrangement "
            f"{pack.arrangement.value})"
        )
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    sites = grid[pack.region.contains(grid, inside * (1.0 - 1e-12))]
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
    return _jittered(x, radii, h, rng) if random else x, radii


def _jittered(x: np.ndarray, radii: np.ndarray, h: float, rng: np.random.Generator) -> np.ndarray:
    """Each sphere moved inside its cell of edge ``h`` by a uniform offset (``random``)."""
    room = (h / 2 - radii)[:, None]
    return x + rng.uniform(-1.0, 1.0, size=x.shape) * room


def _sampled(
    pack: Pack, where: str, first: np.ndarray, inside: float, h: float, n_axis: list[int]
) -> tuple[np.ndarray, np.ndarray, np.random.Generator]:
    """``count`` distinct cells inside the region, drawn by index (a huge, sparse lattice)."""
    rmax = pack.radius_max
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
        x = first + idx * h
        idx = idx[pack.region.contains(x, inside * (1.0 - 1e-12))]
        allidx = np.vstack([found, idx])
        _, first_seen = np.unique(allidx, axis=0, return_index=True)
        found = allidx[np.sort(first_seen)][: pack.count]
        if len(found) == pack.count:
            radii = rng.choice(np.asarray(pack.radii), size=pack.count, p=np.asarray(pack.fractions))
            return first + found * h, radii, rng
    raise ConfigError(
        f"given {pack.count}, expected fewer spheres of radius {rmax} (gap {pack.gap}): "
        f"{len(found)} distinct places found in this region; enlarge the region or lower the count",
        f"{where}.count",
    )
