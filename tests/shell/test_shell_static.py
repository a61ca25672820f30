# SPDX-License-Identifier: GPL-3.0-or-later
"""Static shell benchmarks against published references (real dolfinx).

Nonlinear references: Sze, Liu & Lo (2004), "Popular benchmark problems for geometric nonlinear
analysis of shells", Finite Elem. Anal. Des. 40 (ABAQUS S4R). Linear: MacNeal & Harder (1985).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import ShellLoad, ShellMaterial, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

from ._cases import STATIC, cantilever, hemisphere, node_at, scordelis_lo

pytestmark = pytest.mark.engine


def _solve(spec, schedule):
    s = ShellStructure(spec)
    s.initialize()
    out = []
    for t in schedule:
        s.advance(t - s.time)
        out.append(s.node_values())
    s.finalize()
    return s, out


def test_scordelis_lo_roof_linear():
    # Mesh: quarter roof, 12 x 12 squares = 288 six-node triangles (625 nodes).
    s, (u,) = _solve(scordelis_lo(12), [1.0])
    i = node_at(s.coupling.reference_points, (25.0, 25 * np.sin(np.deg2rad(40)), 25 * np.cos(np.deg2rad(40))))
    w = -u[i, 2]
    # 1 %: the tolerance of the issue; this mesh is 0.56 % below 0.3024 (16 x 16: 0.34 %).
    assert w == pytest.approx(0.3024, rel=0.01), f"midpoint deflection {w:.5f}, reference 0.3024"


def test_cantilever_end_shear_nonlinear():
    # Mesh: 16 x 1 squares = 32 six-node triangles; 4 load steps of 1 (full Newton).
    s, (_, u_half, _, u_full) = _solve(cantilever(16, 1), [0.25, 0.5, 0.75, 1.0])
    tip = node_at(s.coupling.reference_points, (10.0, 0.5, 0.0))
    got = {
        "-U(P/2)": -u_half[tip, 0],
        "W(P/2)": u_half[tip, 2],
        "-U(P)": -u_full[tip, 0],
        "W(P)": u_full[tip, 2],
    }
    ref = {"-U(P/2)": 1.604, "W(P/2)": 4.933, "-U(P)": 3.286, "W(P)": 6.698}
    for k, r in ref.items():
        # 1 %: the tolerance; observed within 0.07 % of Sze's S4R values on this mesh.
        assert got[k] == pytest.approx(r, rel=0.01), f"{k} = {got[k]:.4f}, Sze et al. {r}"


def test_end_moment_rolls_the_plate_into_a_half_circle():
    # Finite rotations: a moment M = pi E I / L bends the cantilever into a half circle of radius
    # L / pi (Euler's elastica; nu = 0 so the plate is a beam): the tip rotates by pi and sits
    # at u = -L, w = 2 L / pi. Mesh 16 x 1 squares, 8 load steps, full Newton.
    L, EI = 10.0, 1.2e6 * 1.0 * 0.1**3 / 12
    spec = replace(
        cantilever(16, 1), loads=(ShellLoad(group="x1", moment=(0.0, -np.pi * EI / L, 0.0), ramp_until=1.0),)
    )
    s, states = _solve(spec, np.arange(1, 9) / 8)
    tip = states[-1][node_at(s.coupling.reference_points, (L, 0.5, 0.0))]
    # 0.5 % of L: observed 0.15 %; the P2 interpolation of a circle of radius L/pi with
    # 16 elements is 0.1 % off, and the total rotation vector is exact for a planar rotation.
    assert tip[0] == pytest.approx(-L, abs=5e-3 * L), f"u_tip = {tip[0]:.4f}, exact {-L}"
    assert tip[2] == pytest.approx(2 * L / np.pi, abs=5e-3 * L), (
        f"w_tip = {tip[2]:.4f}, exact {2 * L / np.pi:.4f}"
    )
    assert tip[4] == pytest.approx(-np.pi, rel=5e-3), f"tip rotation {tip[4]:.4f}, exact -pi"


def test_pinched_hemisphere_linear():
    # Mesh: quarter hemisphere, 32 x 32 squares = 2048 six-node triangles. Full-model F = 2,
    # so each quarter-model point carries 1.
    s, (u,) = _solve(hemisphere(32, 1.0, "linear"), [1.0])
    ua = u[s.model.surface.groups["A"][0], 0]
    vb = -u[s.model.surface.groups["B"][0], 1]
    # 2 %: the tolerance; this mesh is about 1 % below 0.094 (membrane locking decays slowly).
    assert ua == pytest.approx(0.094, rel=0.02), f"U_A = {ua:.5f}, reference 0.094"
    assert vb == pytest.approx(0.094, rel=0.02), f"-V_B = {vb:.5f}, reference 0.094"


@pytest.mark.slow
def test_pinched_hemisphere_nonlinear():
    # Mesh: quarter hemisphere, 32 x 32 squares = 2048 six-node triangles (P2 + bubble), full
    # Newton, 6 load steps at t = (k/6)^1.5 (small first steps: the response stiffens).
    # P_max = 400 is the full-model force, so each quarter-model point carries 200.
    steps = (np.arange(1, 7) / 6) ** 1.5
    s, states = _solve(hemisphere(32, 200.0, "nonlinear"), steps)
    u = states[-1]
    ua = u[s.model.surface.groups["A"][0], 0]
    vb = -u[s.model.surface.groups["B"][0], 1]
    # 2 %: the tolerance. Observed -0.5 % and -1.6 %; the mesh study (16, 24, 32, 48)
    # converges from below towards about 4.09 and 8.17 (residual membrane locking).
    assert ua == pytest.approx(4.067, rel=0.02), f"U_A = {ua:.4f}, Sze et al. 4.067"
    assert vb == pytest.approx(8.178, rel=0.02), f"-V_B = {vb:.4f}, Sze et al. 8.178"


def test_folded_surface_transmits_the_bending_moment():
    # An L-shaped strip (a 90 degree fold, no analytic parametrisation: each facet keeps its own
    # reference director, the rotation is shared at the fold), clamped at one end, pushed at the
    # other along the first leg. Frame theory by virtual work: d = P L2^3/(3 EI) + P L2^2 L1/EI
    # (axial and shear terms are below 1e-5 relative here). Mesh: 8 squares per leg, 1 across.
    E, b, t, L1, L2, P = 7.0e10, 0.1, 0.01, 1.0, 1.0, 1.0
    spec = ShellSpec(
        name="frame",
        thickness=t,
        material=ShellMaterial(E, 0.0, 2700.0),
        surface=sm.extrusion([(0.0, 0.0), (L1, 0.0), (L1, L2)], b, 1, 8),
        model="linear",
        integrator=STATIC,
        supports=(ShellSupport(group="s0"),),
        loads=(ShellLoad(group="s1", force=(0.0, P, 0.0)),),
    )
    s, (u,) = _solve(spec, [1.0])
    EI = E * b * t**3 / 12
    ref = P * L2**3 / (3 * EI) + P * L2**2 * L1 / EI
    tip = u[np.isclose(s.coupling.reference_points[:, 2], L2), 1]
    # 0.2 %: observed -0.016 % (4 squares per leg: -0.15 %)
    np.testing.assert_allclose(tip, ref, rtol=2e-3)


@pytest.mark.parametrize("model", ["linear", "nonlinear"])
def test_inflated_cylinder_follower_pressure(model):
    # A long cylinder (quarter ring, plane sections held) under internal pressure p, nu = 0:
    # pure hoop stretch. Linear: r = R (1 + k), k = p R / (E t). Nonlinear (Green-Lagrange
    # membrane, pressure following the deformed surface): hoop force lambda S = p lambda R with
    # S = E t (lambda^2 - 1)/2, so lambda = sqrt(1 + 2 k). k = 0.1 (10 % stretch), 4 load steps.
    R, t, E, k = 1.0, 0.01, 1.0e6, 0.1
    spec = ShellSpec(
        name="tube",
        thickness=t,
        material=ShellMaterial(E, 0.0, 1.0),
        surface=sm.cylinder_panel(R, 0.2, 90.0, 1, 8),
        model=model,
        integrator=STATIC,
        supports=(
            ShellSupport(group="crown", fix=("uy", "rx", "rz")),  # symmetry plane y = 0
            ShellSupport(group="edge", fix=("uz", "rx", "ry")),  # symmetry plane z = 0
            ShellSupport(group="x0", fix=("ux", "ry", "rz")),
            ShellSupport(group="x1", fix=("ux", "ry", "rz")),
        ),
        loads=(ShellLoad(group="all", pressure=k * E * t / R, ramp_until=1.0),),
    )
    s, _ = _solve(spec, [0.25, 0.5, 0.75, 1.0])
    r = np.linalg.norm(s.read("tube", "surface_position")[:, 1:], axis=1)
    exact = R * (1 + k) if model == "linear" else R * np.sqrt(1 + 2 * k)
    # 1e-4: observed 7e-6 (the P2 arc of 8 cells and the t^2/R^2 bending of the Naghdi measure)
    np.testing.assert_allclose(r, exact, rtol=1e-4)
