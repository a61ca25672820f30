# SPDX-License-Identifier: GPL-3.0-or-later
"""A shell's contact faces (:mod:`gipsy_dolfinx.shell_faces`): geometry, loads and rotations."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.rotations import np_expm, np_tangent
from gipsy_dolfinx.shell_faces import ShellFaces, rotate, spin
from gipsy_dolfinx.shell_spec import ShellLoad
from gipsy_dolfinx.shell_structure import ShellStructure

from ._cases import cantilever

T = 0.01


def _plate(side: str) -> tuple[ShellFaces, np.ndarray]:
    surf = sm.plate(0.3, 0.2, 3, 2)
    return ShellFaces(surf.points, surf.cells, T, side), np.asarray(surf.points)


def test_rotate_and_spin_are_the_matrix_forms():
    # the vector forms the faces use against the matrices of gipsy_dolfinx.rotations, from tiny
    # angles (series) to beyond pi
    rng = np.random.default_rng(5)
    theta = rng.normal(size=(200, 3)) * np.logspace(-9, 0.7, 200)[:, None]
    v, w = rng.normal(size=(200, 3)), rng.normal(size=(200, 3))
    np.testing.assert_allclose(
        rotate(theta, v), np.einsum("nij,nj->ni", np_expm(theta), v), rtol=0, atol=1e-14
    )
    np.testing.assert_allclose(
        spin(theta, w), np.einsum("nij,nj->ni", np_tangent(theta), w), rtol=0, atol=1e-14
    )


def test_both_faces_close_the_shell_volume():
    faces, pts = _plate("both")
    x = faces.positions(pts, np.zeros_like(pts))
    tri = faces.triangles
    # a closed, consistently oriented surface: each directed edge once, with its reverse once
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    directed = {tuple(a) for a in e.tolist()}
    assert len(directed) == len(e) and all((b, a) in directed for a, b in directed)
    # its normals point out: the divergence theorem gives the plate's volume A t exactly
    p = x[tri]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
    assert volume == pytest.approx(0.3 * 0.2 * T, rel=1e-12)
    assert set(faces.groups.tolist()) == {0, 1, 2}
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(n[faces.groups == 0, 2] > 0) and np.all(n[faces.groups == 1, 2] < 0)
    assert np.allclose(x[: len(pts), 2], T / 2) and np.allclose(x[len(pts) :, 2], -T / 2)


def test_faces_of_a_folded_channel_are_mitred():
    # the chute: flat floor and walls at 45 degrees. At a fold the faces stay t/2 from both parts'
    # planes (the offset is the bisector lengthened by 1 / cos 22.5 deg), so the closed surface of
    # both faces holds the volume A t exactly; unit bisectors would leave 0.8 % of it out here.
    surf = sm.chute(0.1, 0.06, 0.02, 2, 2)
    faces = ShellFaces(surf.points, surf.cells, T, "both")
    pts = np.asarray(surf.points)
    p = faces.positions(pts, np.zeros_like(pts))[faces.triangles]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
    m = pts[faces.triangles[faces.groups == 0]]
    area = 0.5 * np.linalg.norm(np.cross(m[:, 1] - m[:, 0], m[:, 2] - m[:, 0]), axis=1).sum()
    assert volume == pytest.approx(area * T, rel=1e-12)
    stretch = np.linalg.norm(faces.directors, axis=1)
    assert stretch.max() == pytest.approx(1 / np.cos(np.pi / 8), rel=1e-12)
    np.testing.assert_allclose(np.sort(stretch)[: len(stretch) // 2], 1.0, rtol=1e-12)


@pytest.mark.parametrize("side, z", [("top", T / 2), ("bottom", -T / 2)])
def test_one_face(side, z):
    faces, pts = _plate(side)
    assert faces.n_points == len(pts) and np.all(faces.groups == (0 if side == "top" else 1))
    np.testing.assert_allclose(faces.positions(pts, np.zeros_like(pts))[:, 2], z)


def test_refused_inputs():
    surf = sm.plate(0.3, 0.2, 2, 2)
    with pytest.raises(ConfigError, match="contact_side"):
        ShellFaces(surf.points, surf.cells, T, "upper")
    cells = np.array(surf.cells)
    cells[0] = cells[0, [0, 2, 1, 5, 4, 3]]  # one cell turned over
    with pytest.raises(ConfigError, match="consistently oriented"):
        ShellFaces(surf.points, cells, T, "both")


@pytest.mark.parametrize("linear", [False, True])
def test_face_loads_do_the_work_of_the_face_forces(linear):
    # the nodal force and moment do, in any virtual motion of the nodes, the work the face forces
    # do on the face points' motion (to round-off)
    faces, pts = _plate("both")
    rng = np.random.default_rng(3)
    n = len(pts)
    theta = rng.normal(scale=0.7, size=(n, 3))  # the linear model's lever does not depend on it
    f = rng.normal(size=(faces.n_points, 3))
    du, dphi = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    F, M = faces.loads(f, theta, linear)
    d = faces.directors if linear else np.einsum("nij,nj->ni", np_expm(theta), faces.directors)
    dp = np.concatenate([du + T / 2 * np.cross(dphi, d), du - T / 2 * np.cross(dphi, d)])
    assert np.sum(F * du) + np.sum(M * dphi) == pytest.approx(np.sum(f * dp), rel=1e-12)
    np.testing.assert_allclose(F.sum(axis=0), f.sum(axis=0), rtol=1e-12)


def test_faces_follow_the_rotations_of_a_rolled_strip():
    # Sze's cantilever rolled into a half circle by the end moment pi E I / L (as in
    # test_shell_static): the face inside the bend is shorter than the outside one by t times the
    # tip rotation pi. A face that only translated with the nodes would keep both lengths equal.
    L, EI = 10.0, 1.2e6 * 1.0 * 0.1**3 / 12
    spec = replace(
        cantilever(16, 1),
        loads=(ShellLoad(group="x1", moment=(0.0, -np.pi * EI / L, 0.0), ramp_until=1.0),),
        contact_side="both",
    )
    s = ShellStructure(spec)
    s.initialize()
    for t in np.arange(1, 9) / 8:
        s.advance(t - s.time)
    x = s.read("plate", "surface_position")
    mid = s.mid_positions()
    s.finalize()
    n = len(mid)
    ref = s.coupling.reference_points
    line = np.flatnonzero(np.abs(ref[:, 1]) < 1e-9)
    line = line[np.argsort(ref[line, 0])]  # the nodes along y = 0, root to tip
    top, bottom = x[:n][line], x[n : 2 * n][line]
    length = lambda p: np.linalg.norm(np.diff(p, axis=0), axis=1).sum()  # noqa: E731
    # 1 %: the FE tip rotation is within 0.5 % of pi (test_shell_static), the chords of 32
    # segments of a circle are 4e-4 short on both faces alike
    assert length(bottom) - length(top) == pytest.approx(np.pi * 0.1, rel=1e-2)
    assert length(mid[line]) == pytest.approx(L, rel=1e-2)
    # the faces stay t/2 from the mid-surface whatever the rotation
    np.testing.assert_allclose(np.linalg.norm(x[:n] - mid, axis=1), 0.05, rtol=1e-12)
