# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared builders of the beam tests: a straight cantilever along x, clamped at the start."""

from __future__ import annotations

import pytest
from beam_cases import DENSITY, LENGTH, POISSON, RADIUS, YOUNG


@pytest.fixture
def cantilever():
    """A factory ``cantilever(**overrides) -> BeamSpec`` of a clamped-free rod along x."""
    from gipsy_dolfinx import beam_spec as bs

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
