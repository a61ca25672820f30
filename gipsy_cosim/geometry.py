# SPDX-License-Identifier: GPL-3.0-or-later
"""Distances between points, segments and triangles (vectorized numpy), and sphere masses.

Shared by the scene's pre-run checks (:mod:`gipsy_cosim.scene`, :mod:`gipsy_cosim.starts`) and
the energy audit.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["segment_distance", "point_triangle_distance", "nearest_within", "sphere_mass"]


def sphere_mass(density: float | np.ndarray, radius: float | np.ndarray) -> float | np.ndarray:
    """Mass of a solid sphere [kg]: density * 4/3 pi r^3."""
    return density * 4.0 / 3.0 * math.pi * radius**3


def segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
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
    edge = np.minimum(segment_distance(p, a, b), segment_distance(p, b, c))
    edge = np.minimum(edge, segment_distance(p, c, a))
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
