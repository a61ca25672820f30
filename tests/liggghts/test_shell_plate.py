# SPDX-License-Identifier: GPL-3.0-or-later
"""A sphere resting on a shell mesh plate that is moved node by node as z(t) = -A (1 - cos w t) / 2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.shells import split_p2
from gipsy_liggghts.spec import LiggghtsSpec, Particle, ShellSurface
from tests.support.liggghts_specs import box, penalty, steel

from .cases import sphere_mass

R, G, KN = 0.005, 9.81, 1e5
A, W = 2e-3, 2 * math.pi * 5.0  # amplitude [m], angular frequency [rad/s]; peak acceleration 0.1 g


def plate(n: int, half: float) -> tuple[np.ndarray, np.ndarray]:
    """A square plate of n x n cells of 6-node triangles, split into linear sub-triangles."""
    k = 2 * n + 1
    xs = np.linspace(-half, half, k)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), np.zeros(k * k)])
    idx = np.arange(k * k).reshape(k, k)
    tri6 = []
    for i in range(0, 2 * n, 2):
        for j in range(0, 2 * n, 2):
            a, b, c, d = idx[i, j], idx[i + 2, j], idx[i + 2, j + 2], idx[i, j + 2]
            tri6.append([a, b, c, idx[i + 1, j], idx[i + 2, j + 1], idx[i + 1, j + 1]])
            tri6.append([a, c, d, idx[i + 1, j + 1], idx[i + 1, j + 2], idx[i, j + 1]])
    return nodes, split_p2(np.array(tri6))


def z_plate(t: float) -> float:
    return -A * (1 - math.cos(W * t)) / 2


def _resting_on(tmp_out, nodes, tris, e: float, x0: np.ndarray) -> LiggghtsEngine:
    """A steel sphere (restitution e) at x0 on the plate 'sheet' (penalty KN), under gravity.

    Skin 1 mm: the plate travels 2 mm, so node motion must trigger neighbour rebuilds (> skin / 2).
    """
    spec = LiggghtsSpec(
        domain=box(),
        dt=1e-5,
        output_dir=tmp_out,
        materials={"ball": steel(e=e), "sheet": steel(e=e)},
        gravity=(0, 0, -G),
        particles=[Particle("ball", R, tuple(x0))],
        skin=1e-3,
        shells=[ShellSurface("sheet", nodes, tris, "sheet")],
        contacts=[penalty(("ball", "sheet"), KN, restitution=0.2)],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    return eng


@pytest.mark.engine
@pytest.mark.mpi
def test_sphere_on_moving_plate_force_nodal_sum_and_moment(tmp_out):
    nodes, tris = plate(4, 0.03)
    m = sphere_mass(steel(), R)
    x0 = np.array([0.0031, -0.0047, R - m * G / KN])  # at the static penalty overlap, inside a triangle
    eng = _resting_on(tmp_out, nodes, tris, e=0.5, x0=x0)
    h = 2e-4  # coupling interval: 20 DEM steps, positions interpolated over them
    worst = 0.0
    for k in range(250):
        t0, t1 = k * h, (k + 1) * h
        x = nodes.copy()
        x[:, 2] = z_plate(t1)
        eng.write("sheet", "surface_position", x)
        eng.write(
            "sheet", "surface_velocity", np.tile([0.0, 0.0, (z_plate(t1) - z_plate(t0)) / h], (len(x), 1))
        )
        eng.advance(h)
        if t1 < 0.05:
            continue  # let the contact oscillation started by the initial jerk decay (zeta = 0.46)
        f = eng.read("sheet", "contact_force")
        total = f.sum(axis=0)
        # reference: the time average over [t0, t1] of m (g + z''), i.e. m g + m (z'(t1) - z'(t0)) / h
        zd = lambda t: -A * W * math.sin(W * t) / 2  # noqa: E731
        ref = -(m * G + m * (zd(t1) - zd(t0)) / h)
        # 0.5 %: the bound. The sphere lags the plate through its contact spring (omega_c =
        # 4950 rad/s); with 2 zeta w / omega_c ~ 0.6 % of the 0.1 g inertial part that is ~ 0.06 %.
        err = abs(total[2] / ref - 1)
        worst = max(worst, err)
        assert err < 0.005, f"t = {t1:.4g} s: force on plate {total[2]:.6g} N, m (g + a) = {ref:.6g} N"
        assert np.all(np.abs(total[:2]) < 1e-9 * abs(ref)), (
            f"tangential force {total[:2]} on a frictionless lift"
        )
        # consistent nodal forces: only the 3 nodes of the contact triangle carry load, with the
        # moment about any point equal to that of the resultant applied at the contact point
        p = eng.particles().position[0]
        contact = np.array([p[0], p[1], z_plate(t1)])
        pivot = np.array([0.02, 0.01, -0.01])
        mom = np.cross(x - pivot, f).sum(axis=0)
        ref_mom = np.cross(contact - pivot, total)
        assert np.allclose(mom, ref_mom, rtol=0, atol=1e-9 * np.abs(ref_mom).max()), (mom, ref_mom)
        assert np.count_nonzero(np.abs(f[:, 2]) > 0) == 3
    assert eng.energy()["work_sheet"] != 0.0
    eng.finalize()
    assert worst < 0.005


@pytest.mark.engine
@pytest.mark.mpi
def test_sphere_stays_on_a_ridge_formed_by_bending_the_plate(tmp_out):
    """A flat plate folds into a ridge under a resting sphere: the ridge edges must become active.

    LIGGGHTS sets edge activity once from coplanarity; on the flat plate the edges under the sphere
    are inactive, and without the refresh a sphere on the new ridge falls through it.
    """
    nodes, tris = plate(4, 0.03)
    m = sphere_mass(steel(), R)
    x0 = np.array([0.0, 0.0037, R - m * G / KN])  # above the edge line x = 0
    eng = _resting_on(tmp_out, nodes, tris, e=0.3, x0=x0)
    slope, h = 0.3, 2e-4
    for k in range(200):
        s = slope * min(1.0, (k + 1) / 100)  # fold over 0.02 s, then hold
        x = nodes.copy()
        x[:, 2] = -s * np.abs(nodes[:, 0])
        eng.write("sheet", "surface_position", x)
        eng.advance(h)
    f = eng.read("sheet", "contact_force").sum(axis=0)
    p = eng.particles().position[0]
    eng.finalize()
    # on the ridge, at rest: the sphere touches the ridge line (height 0) at distance R - overlap
    assert p[2] > R - 10 * m * G / KN, f"sphere at z = {p[2]:.6g} m fell through the ridge"
    # 1e-3: the sphere is at rest (0.02 s of hold, contact damped with zeta 0.46)
    assert abs(f[2] / (-m * G) - 1) < 1e-3, f"force on ridge {f} N, weight {m * G:.6g} N"


@pytest.mark.engine
@pytest.mark.mpi
def test_fast_geometry_matches_liggghts_own_routines(tmp_out):
    """The helper refreshes element geometry itself; it must equal LIGGGHTS' recalculation."""
    nodes, tris = plate(3, 0.03)
    spec = LiggghtsSpec(
        domain=box(),
        dt=1e-5,
        output_dir=tmp_out,
        materials={"s": steel()},
        particles=[Particle("s", R, (0.0, 0.0, 0.02))],
        shells=[ShellSurface("sheet", nodes, tris, "s")],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    rng = np.random.default_rng(1)
    x = nodes + rng.uniform(-2e-3, 2e-3, nodes.shape)  # a warped, non-flat shape
    eng.write("sheet", "surface_position", x)
    eng.advance(1e-5)
    diff = eng.lmp.shell_geometry_check(eng.surfaces["sheet"].index)
    eng.finalize()
    # round-off only: the same formulas, evaluated in a different order for the centres
    assert diff < 1e-12, diff
