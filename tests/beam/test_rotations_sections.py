# SPDX-License-Identifier: GPL-3.0-or-later
"""Rotation formulas (numpy and UFL twins) and section properties against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import LENGTH, YOUNG


def _rodrigues(psi):
    """Reference: the matrix exponential by its series (60 terms; exact to round-off for |psi| < 7)."""
    P = np.array([[0, -psi[2], psi[1]], [psi[2], 0, -psi[0]], [-psi[1], psi[0], 0]])
    out, term = np.eye(3), np.eye(3)
    for k in range(1, 60):
        term = term @ P / k
        out = out + term
    return out


def test_numpy_exponential_logarithm_and_tangent():
    from gipsy_dolfinx import rotations as rot

    rng = np.random.default_rng(3)
    psi = np.vstack(
        [
            rng.normal(size=(20, 3)),
            1e-5 * rng.normal(size=(5, 3)),
            np.zeros((1, 3)),
            [[0.0, 0.0, math.pi - 1e-9]],
            [[3.0, 0.0, 0.0]],
        ]
    )
    R = rot.np_expm(psi)
    for p, r in zip(psi, R, strict=True):
        assert np.abs(r - _rodrigues(p)).max() < 1e-13
    assert np.abs(R @ np.transpose(R, (0, 2, 1)) - np.eye(3)).max() < 1e-14
    # log inverts exp on |psi| <= pi (rotation vectors beyond pi come back as their principal value)
    small = np.linalg.norm(psi, axis=1) < math.pi
    assert np.abs(rot.np_logm(R[small]) - psi[small]).max() < 1e-7
    # tangent: d(exp(psi)) exp(psi)^T = skew(T(psi) dpsi), checked by central differences
    h = 1e-6
    T = rot.np_tangent(psi)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        dR = (rot.np_expm(psi + e) - rot.np_expm(psi - e)) / (2 * h)
        W = dR @ np.transpose(R, (0, 2, 1))
        w = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
        assert np.abs(w - T[:, :, j]).max() < 1e-8


@pytest.mark.engine
def test_ufl_exponential_matches_numpy_including_zero():
    import basix
    import ufl
    from dolfinx import fem, mesh
    from mpi4py import MPI

    from gipsy_dolfinx import rotations as rot

    msh = mesh.create_unit_interval(MPI.COMM_SELF, 4)
    V = fem.functionspace(msh, ("DG", 0, (3,)))
    f = fem.Function(V)
    rng = np.random.default_rng(5)
    vals = np.vstack([np.zeros(3), 1e-4 * rng.normal(size=3), rng.normal(size=3), [0, 0, 4.0]])
    f.x.array[:] = vals.ravel()
    X, _ = basix.make_quadrature(basix.CellType.interval, 0)
    for ufl_fn, np_fn in ((rot.expm, rot.np_expm), (rot.tangent, rot.np_tangent)):
        e = fem.Expression(ufl_fn(f), X, comm=MPI.COMM_SELF)
        got = e.eval(msh, np.arange(4, dtype=np.int32)).reshape(4, 3, 3)
        assert np.abs(got - np_fn(vals)).max() < 1e-14
    # d exp(psi)/d psi is finite at psi = 0 (the Taylor branch) and equals skew(e_j) there
    fv = ufl.variable(f)
    g = fem.Expression(ufl.diff(rot.expm(fv), fv), X, comm=MPI.COMM_SELF)
    d = g.eval(msh, np.arange(4, dtype=np.int32)).reshape(4, 3, 3, 3)
    assert np.all(np.isfinite(d))
    assert np.abs(d[0] - np.transpose(rot.np_skew(np.eye(3)), (1, 2, 0))).max() < 1e-14


def test_section_properties():
    from gipsy_dolfinx.beam_spec import SectionSpec

    E, nu, rho = 2.0e11, 0.3, 7800.0
    G = E / (2 * (1 + nu))
    c = SectionSpec(shape="circle", radius=0.02).properties(E, nu, rho)
    A, I2 = math.pi * 0.02**2, math.pi * 0.02**4 / 4
    assert math.isclose(c.EA, E * A) and math.isclose(c.EI2, E * I2) and math.isclose(c.EI3, E * I2)
    assert math.isclose(c.GJ, G * 2 * I2) and math.isclose(c.GA2, 6 * (1 + nu) / (7 + 6 * nu) * G * A)
    assert math.isclose(c.rhoA, rho * A)
    # rectangle: Saint-Venant torsion constants beta a b^3 (Timoshenko & Goodier): beta = 0.1406
    # (square), 0.229 (a/b = 2), 0.291 (a/b = 4); the series approximation is within 0.5 %
    for ratio, beta in ((1, 0.1406), (2, 0.229), (4, 0.281)):
        b = 0.01
        r = SectionSpec(shape="rectangle", width=ratio * b, height=b).properties(E, nu, rho)
        assert abs(r.GJ / (G * beta * ratio * b * b**3) - 1) < 5e-3, (ratio, r.GJ)
    r = SectionSpec(shape="rectangle", width=0.04, height=0.01).properties(E, nu, rho)
    assert math.isclose(r.EI2, E * 0.04 * 0.01**3 / 12) and math.isclose(r.EI3, E * 0.01 * 0.04**3 / 12)


@pytest.mark.engine
def test_rectangle_bends_about_the_right_axes(cantilever):
    """Linear cantilever with a 4:1 rectangle (width along e2 = z here): tip loads in y and z."""
    from gipsy_dolfinx import beam_spec as bs
    from gipsy_dolfinx.beam_model import BeamModel

    w, h, P = 0.04, 0.01, 1e-3
    spec = bs.BeamSpec(
        name="bar",
        geometry=bs.GeometrySpec(start=(0, 0, 0), end=(LENGTH, 0, 0), orientation=(0, 0, 1)),
        section=bs.SectionSpec(shape="rectangle", width=w, height=h),
        material=bs.MaterialSpec(YOUNG, 0.3, 1000.0),
        model="linear",
        integrator=bs.IntegratorSpec(kind="static"),
        supports=(bs.SupportSpec(at="start"),),
        loads=(bs.LoadSpec(at="end", force=(0, P, P)),),
    )
    beam = BeamModel(spec)
    beam.initialize()
    beam.step()
    props = spec.section.properties(YOUNG, 0.3, 1000.0)
    tip = beam.node_displacements()[-1]
    # orientation z: e2 = z carries the width, e3 = t0 x e2 = -y the height; a deflection along y
    # (e3) bends about e2 (EI2 = E w h^3/12), one along z (e2) about e3 (EI3 = E h w^3/12)
    uy = P * LENGTH**3 / (3 * props.EI2) + P * LENGTH / props.GA2
    uz = P * LENGTH**3 / (3 * props.EI3) + P * LENGTH / props.GA3
    # 3-node reduced-integrated elements are nodally exact for a tip load (observed ~1e-10)
    assert abs(tip[1] / uy - 1) < 1e-6 and abs(tip[2] / uz - 1) < 1e-6, (tip, uy, uz)
