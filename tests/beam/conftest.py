# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared builders of the beam tests: a straight cantilever along x, clamped at the start."""

from __future__ import annotations

import math

import pytest

# A slender steel-like rod in consistent units: L = 1, r = 0.01 (L/r = 100), E = 1e7.
# Shear and axial compliance relative to bending are ~1e-4 and ~3e-5: an Euler-Bernoulli
# reference (Mattiasson, the elastica, the vibration frequencies) is then exact to well below
# the tolerances used.
LENGTH, RADIUS, YOUNG, POISSON, DENSITY = 1.0, 0.01, 1.0e7, 0.3, 1000.0
EI = YOUNG * math.pi * RADIUS**4 / 4


@pytest.fixture
def cantilever():
    """A factory ``cantilever(**overrides) -> BeamSpec`` of a clamped-free rod along x."""
    from gipsy_cosim.adapters.dolfinx import beam_spec as bs

    def make(
        count=10,
        nodes=3,
        model="nonlinear",
        kind="static",
        loads=(),
        radius=RADIUS,
        solver="newton",
        supports=None,
        **kw,
    ):
        return bs.BeamSpec(
            name="rod",
            geometry=kw.pop("geometry", bs.GeometrySpec(start=(0.0, 0.0, 0.0), end=(LENGTH, 0.0, 0.0))),
            section=bs.SectionSpec(shape="circle", radius=radius),
            material=bs.MaterialSpec(YOUNG, POISSON, DENSITY),
            elements=bs.ElementsSpec(count, nodes),
            model=model,
            integrator=bs.IntegratorSpec(kind=kind, solver=solver, **kw.pop("integrator", {})),
            supports=supports if supports is not None else (bs.SupportSpec(at="start", fix="all"),),
            loads=tuple(loads),
            **kw,
        )

    return make
