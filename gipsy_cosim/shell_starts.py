# SPDX-License-Identifier: GPL-3.0-or-later
"""Pre-run check: no particle starts inside a shell's contact surface.

A particle whose centre is nearer than its radius to a shell's contact triangles (the 4 linear
sub-triangles of each 6-node triangle, as LIGGGHTS sees them) starts in contact with a deep
overlap: the penalty force of the first step throws it off (or through the shell). The check
takes the exact point-to-triangle distance of each particle centre to the triangles whose
bounding boxes, inflated by its radius, contain it (vectorized), before any engine is built.
Beams have their own check (:mod:`gipsy_cosim.scene`, distance to the axis).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = ["point_triangle_distance", "nearest_within", "check_shell_starts"]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (P, T) of points p (P, 1, 3) to segments a-b (1, T, 3)."""
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Point-to-triangle distances for broadcastable points p and triangle corners a, b, c (..., 3)."""
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=-1, keepdims=True)
    unit = n / np.maximum(nn, 1e-300)
    h = np.sum((p - a) * unit, axis=-1)
    q = p - h[..., None] * unit
    inside = np.ones(h.shape, dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.sum(np.cross(v - u, q - u) * n, axis=-1) >= 0.0
    edge = np.minimum(_segment_distance(p, a, b), _segment_distance(p, b, c))
    edge = np.minimum(edge, _segment_distance(p, c, a))
    return np.where(inside & (nn[..., 0] > 0), np.abs(h), edge)


def point_triangle_distance(points: np.ndarray, tri: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Distance (P, T) of each point (P, 3) to each triangle (T, 3, 3) [m] (exact, vectorized).

    Inside the prism over a triangle the distance is the one to its plane; outside it is the
    nearest of the three edges (the closest point of a triangle is then on its boundary).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    tri = np.asarray(tri, dtype=float).reshape(-1, 3, 3)
    a, b, c = (tri[None, :, k, :] for k in range(3))
    out = np.empty((len(points), len(tri)))
    for s in range(0, len(points), chunk):
        out[s : s + chunk] = _distance(points[s : s + chunk, None, :], a, b, c)
    return out


def nearest_within(points: np.ndarray, radii: np.ndarray, tri: np.ndarray, chunk: int = 64) -> np.ndarray:
    """Distance of each point to the nearest triangle, exact where it is below the point's radius.

    Points farther than their radius from every triangle's bounding box get ``inf`` without an
    exact test: only the (point, triangle) pairs whose inflated boxes overlap are measured, so a
    pack of 2000 grains above a 12 000-triangle shell costs milliseconds, not the seconds of all
    pairs.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    tri = np.asarray(tri, dtype=float).reshape(-1, 3, 3)
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    out = np.full(len(points), np.inf)
    r = radii[:, None]
    near = np.flatnonzero(np.all((points >= lo.min(axis=0) - r) & (points <= hi.max(axis=0) + r), axis=1))
    for s in range(0, len(near), chunk):
        idx = near[s : s + chunk]
        p, r = points[idx], radii[idx, None, None]
        box = np.all((p[:, None, :] >= lo[None] - r) & (p[:, None, :] <= hi[None] + r), axis=2)
        ip, it = np.nonzero(box)
        if ip.size == 0:
            continue
        d = _distance(p[ip], tri[it, 0], tri[it, 1], tri[it, 2])
        np.minimum.at(out, idx[ip], d)
    return out


def _starts(scene: Any, out_dir: Path, base_dir: Path) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(YAML path, centres (n, 3), radii (n,)) of every particle entry, as the engine places them."""
    from gipsy_cosim import bridge
    from gipsy_cosim.adapters.liggghts.packing import pack_positions
    from gipsy_cosim.scene import Pack, SingleParticle

    out = []
    entries = scene.dem.particles
    for j, p in enumerate(entries):
        if isinstance(p, SingleParticle):
            out.append((f"dem.particles[{j}].position", np.array([p.position]), np.array([p.radius])))
    packs = [j for j, p in enumerate(entries) if isinstance(p, Pack)]
    if packs:
        spec = bridge.liggghts_spec(scene, [], out_dir, base_dir)
        for j, pk in zip(packs, spec.packs, strict=True):
            x, r = pack_positions(pk, f"dem.particles[{j}]")
            out.append((f"dem.particles[{j}].region", x, r))
    return out


def check_shell_starts(scene: Any, base_dir: Path, out_dir: Path) -> None:
    """Raise :class:`ConfigError` if a particle starts within its radius of a shell (rank-safe).

    Every rank computes the same answer from the same inputs (no communication).
    """
    from gipsy_cosim import bridge
    from gipsy_cosim.adapters.dolfinx.shell_surface import sub_triangles
    from gipsy_cosim.scene import Shell

    shells = [i for i, st in enumerate(scene.structures) if isinstance(st, Shell)]
    if scene.dem is None or not shells or not scene.dem.particles:
        return
    starts = _starts(scene, Path(out_dir), Path(base_dir))
    for i in shells:
        surf = bridge.shell_spec(scene, i, Path(base_dir)).surface_mesh()
        tri = surf.points[sub_triangles(np.asarray(surf.cells))]
        for where, x, r in starts:
            d = nearest_within(x, r, tri)
            bad = np.flatnonzero(d < r)
            if bad.size:
                k = int(bad[np.argmin(d[bad] / r[bad])])
                raise ConfigError(
                    f"given a particle at {np.round(x[k], 9).tolist()} of radius {r[k]:g} m whose centre "
                    f"is {d[k]:.4g} m from shell {scene.structures[i].name!r}; expected particles to start "
                    f"outside the shell (centre distance >= radius): move the particle or the shell",
                    where,
                )
