# SPDX-License-Identifier: GPL-3.0-or-later
"""The grains of case 6.2 land on the chute's top face, t/2 above the mid-surface (real engines).

The 20 grains of ``scenes/bench_drop.yaml`` fall from rest onto the reduced trough (1 mm thick),
once with ``contact_side: mid`` (the former contact with the mid-surface) and once with the
default ``both``. Closed form: each grain falls freely, z(t) = z0 - g t^2 / 2 (velocity Verlet is
exact for a constant force), until its centre is r from the contact surface; the first load on the
chute comes in the coupling step that holds the earliest of these times. The faces are half the
thickness higher, so the grains land about 2.6 ms earlier (observed 20.5 ms -> 17.9 ms).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gipsy_cosim as gc
from gipsy_cosim.geometry import point_triangle_distance

SCENE = Path(__file__).parent / "scenes" / "bench_drop.yaml"
G, H, DEM_DT, T = 9.81, 1.0e-4, 2.0e-5, 1.0e-3

pytestmark = pytest.mark.engine


def _first_contact(tmp_path: Path, side: str):
    # the linear model: the same surface until the first load, one factorization (cheap)
    scene = gc.load(SCENE, {"structures.chute.contact_side": side, "structures.chute.model": "linear"})
    with gc.simulate(scene, out_dir=tmp_path / side) as sim:
        p = sim.particles()
        shell = sim.structure("chute")
        points = shell.read("chute", "surface_position")
        tri = shell.coupling.triangles if shell.faces is None else shell.faces.triangles
        mid = shell.coupling.reference_points[shell.coupling.triangles]
        hit: list[float] = []

        def landed(s) -> bool:
            if np.any(s.interface_force("chute")):
                hit.append(s.time)
            return bool(hit)

        sim.run(callback=landed)
    return p["position"], p["radius"], points[tri], mid, hit[0]


def _landing_time(x0: np.ndarray, r: np.ndarray, tri: np.ndarray) -> float:
    """The earliest time a grain falling from rest at x0 comes within its radius of the triangles."""
    drop = np.linspace(0.0, 6e-3, 601)  # 10 um steps, then bisection to 1e-12 m
    z = x0[:, None, 2] - drop[None, :]
    pts = np.repeat(x0[:, None, :], len(drop), axis=1)
    pts[..., 2] = z
    gap = point_triangle_distance(pts.reshape(-1, 3), tri).min(axis=1).reshape(z.shape) - r[:, None]
    k = np.argmax(gap < 0.0, axis=1)
    assert np.all(gap[np.arange(len(k)), k] < 0.0)
    lo, hi = drop[k - 1], drop[k]
    for _ in range(40):
        m = 0.5 * (lo + hi)
        c = x0.copy()
        c[:, 2] -= m
        inside = point_triangle_distance(c, tri).min(axis=1) < r
        hi, lo = np.where(inside, m, hi), np.where(inside, lo, m)
    return float(np.sqrt(2.0 * hi / G).min())


def test_grains_land_on_the_top_face(tmp_path):
    times = {}
    for side in ("mid", "both"):
        x0, r, tri, mid, first = _first_contact(tmp_path, side)
        t_star = _landing_time(x0, r, tri)
        # the first load is in the coupling step that holds the first DEM step with an overlap
        # (the shell's own sag before that, 2e-6 m, moves it by 1e-5 s: less than a DEM step)
        assert first - H - DEM_DT <= t_star < first, (side, t_star, first)
        times[side] = t_star
        if side == "both":
            # every face point is t/2 from the mid-surface's triangles: along the node's normal,
            # which makes at most 5 degrees with the planes of the node's sub-triangles (10 degree
            # chords of the trough), so t/2 (1 - cos 5 deg) = 1.9e-6 m nearer at most; and the
            # mitre of the cells' slight kinks at the nodes lengthens it by 9e-7 of t/2 at most
            d = point_triangle_distance(np.unique(tri.reshape(-1, 3), axis=0), mid).min(axis=1)
            assert np.all((d > T / 2 - 2.5e-6) & (d < T / 2 * (1 + 1e-5))), (d.min(), d.max())
    # landing t/2 higher: 2.6 ms earlier (26 coupling steps), not a step-size effect
    assert times["mid"] - times["both"] > 2.0e-3, times
