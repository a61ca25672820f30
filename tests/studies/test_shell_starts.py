# SPDX-License-Identifier: GPL-3.0-or-later
"""Particles that start inside a shell are refused before any engine is built (issue: stability).

The point-to-triangle distance is checked against closed forms (above the face, beyond an edge,
beyond a vertex) and against a brute-force minimum over a fine barycentric sampling; then
``gipsy validate``'s check and ``gipsy run``'s builder refuse a particle (single, or of a pack)
that starts within its radius of a shell, with the YAML path, and accept the cases as they are.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from gipsy_cosim.assembly import Assembly
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import point_triangle_distance
from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene

ROOT = Path(__file__).resolve().parents[2]
PLATE = ROOT / "tests" / "coupling" / "scenes" / "drop_on_plate.yaml"
CHUTE = ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml"
TRI = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])


def test_distance_closed_forms():
    pts = np.array(
        [
            [0.2, 0.2, 0.3],  # above the face: its height
            [0.5, -0.4, 0.3],  # beyond edge 01: distance to the x axis
            [-0.3, -0.4, 0.0],  # beyond vertex 0
            [1.0, 1.0, 0.0],  # beyond the hypotenuse, in plane: (2 - 1) / sqrt(2)
        ]
    )
    ref = np.array([0.3, 0.5, 0.5, 1.0 / np.sqrt(2.0)])
    assert np.allclose(point_triangle_distance(pts, TRI)[:, 0], ref, rtol=0, atol=1e-15)


def test_distance_matches_brute_force_on_random_triangles():
    rng = np.random.default_rng(7)
    tri = rng.normal(size=(20, 3, 3))
    pts = rng.normal(size=(50, 3)) * 2
    d = point_triangle_distance(pts, tri, chunk=7)  # several chunks
    n = 200
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    u, v = i[keep] / n, j[keep] / n
    samples = tri[:, 0, None] + u[None, :, None] * (tri[:, 1] - tri[:, 0])[:, None] + v[None, :, None] * (
        tri[:, 2] - tri[:, 0]
    )[:, None]  # (T, S, 3)
    brute = np.min(np.linalg.norm(pts[:, None, None, :] - samples[None], axis=-1), axis=-1)
    # the sampling only over-estimates, by at most the sample spacing (edge length / 200)
    spacing = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=-1), axis=1) / n
    assert np.all(d <= brute + 1e-12)
    assert np.all(brute - d <= spacing[None, :]), np.max(brute - d - spacing[None, :])


def _plate(position) -> dict:
    d = yaml.safe_load(PLATE.read_text())
    d["dem"]["particles"][0]["position"] = position
    return d


def test_validate_refuses_a_particle_inside_the_plate(tmp_path):
    # The plate (2 mm thick) is touched on its faces, 1 mm above and below its mid-surface z = 0;
    # the ball's radius is 5 mm. The limit is the closed form: centre height z >= radius + t/2
    # (1e-6 relative on each side of it).
    for z in (0.0065, 0.006 * (1 + 1e-6)):  # the scene as it is (0.5 mm above its radius); touching
        Assembly(parse_scene(_plate([0.1437, 0.0431, z])), PLATE.parent, tmp_path)  # accepted
    with pytest.raises(ConfigError) as exc:
        Assembly(parse_scene(_plate([0.1437, 0.0431, 0.006 * (1 - 1e-6)])), PLATE.parent, tmp_path)
    assert "0.005 m from shell 'plate'" in str(exc.value), str(exc.value)
    bad = _plate([0.1437, 0.0431, 0.003])  # 2 mm from the top face, radius 5 mm
    with pytest.raises(ConfigError) as exc:
        Assembly(parse_scene(bad), PLATE.parent, tmp_path)
    assert exc.value.path == "dem.particles[0].position"
    assert "0.002 m from shell 'plate'" in str(exc.value) and "radius 0.005" in str(exc.value), str(exc.value)


@pytest.mark.engine
def test_run_refuses_a_pack_that_straddles_the_chute(tmp_path):
    d = yaml.safe_load(CHUTE.read_text())
    Assembly(parse_scene(d), CHUTE.parent, tmp_path / "ok")  # the case as it is passes
    d["dem"]["particles"][0]["region"] = {"box": [[0.047, -0.018, -0.02], [0.103, 0.018, 0.073]]}
    scene = parse_scene(d)
    with pytest.raises(ConfigError) as exc:
        build(scene, yaml.safe_dump(d), tmp_path / "bad", CHUTE.parent)
    assert exc.value.path == "dem.particles[0].region", (exc.value.path, str(exc.value))
    assert "from shell 'chute'" in str(exc.value)
    assert not (tmp_path / "bad" / "input.liggghts").exists()  # refused before any engine


def test_the_box_prefilter_gives_the_all_pairs_answer_where_it_matters():
    """nearest_within measures only pairs whose inflated boxes overlap: where a point is within
    its radius of the shell it gives the all-pairs distance exactly, elsewhere a value >= r."""
    from gipsy_cosim.geometry import nearest_within, point_triangle_distance

    rng = np.random.default_rng(4)
    xs = np.linspace(0.0, 0.1, 21)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    z = 0.01 * np.sin(30 * X) * np.cos(20 * Y)  # a wavy sheet
    pts = np.stack([X, Y, z], axis=-1)
    tri = []
    for i in range(20):
        for j in range(20):
            a, b, c, d = pts[i, j], pts[i + 1, j], pts[i + 1, j + 1], pts[i, j + 1]
            tri += [[a, b, c], [a, c, d]]
    tri = np.array(tri)
    p = rng.uniform([-0.01, -0.01, -0.02], [0.11, 0.11, 0.02], size=(3000, 3))
    r = rng.uniform(0.001, 0.006, size=3000)
    exact = point_triangle_distance(p, tri).min(axis=1)
    fast = nearest_within(p, r, tri)
    close = exact < r
    assert close.sum() > 300 and (~close).sum() > 300  # both kinds are tested
    assert np.array_equal(fast[close], exact[close])
    assert np.all(fast[~close] >= r[~close])
