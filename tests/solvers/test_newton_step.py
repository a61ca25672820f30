# SPDX-License-Identifier: GPL-3.0-or-later
"""Newton's test against the step's own increment (reference="step") and the dynamic predictors.

The engine tests take the pointwise cubic of ``test_newton.py``: R(w) = w^3 + w - f on every cell
of a DG0 field (f a Constant), whose root is known in closed form.
"""
from __future__ import annotations

import math

import numpy as np
import pytest


def test_predictors_are_consistent_with_the_newmark_update():
    from gipsy_dolfinx.predictors import predicted_increment

    # Newmark's acceleration of an increment dw: a = c0 dw - c1 v - c2 a_n (integrators.py)
    rng = np.random.default_rng(3)
    v, a, dt = rng.normal(size=5), rng.normal(size=5), 1e-3
    for beta in (0.25, 0.3025):
        c0, c1, c2 = 1 / (beta * dt * dt), 1 / (beta * dt), 1 / (2 * beta) - 1
        for kind, expected in (("constant_acceleration", a), ("explicit_newmark", 0 * a)):
            dw = np.empty(5)
            assert predicted_increment(kind, v, a, dt, beta, dw)
            # 1e-9 of |a|: c0 dw and c1 v are 1e6 |a| here and cancel, so round-off is 1e6 eps |a|
            np.testing.assert_allclose(c0 * dw - c1 * v - c2 * a, expected, rtol=0, atol=1e-9)
    untouched = np.full(5, 7.0)
    assert not predicted_increment("none", v, a, dt, 0.25, untouched) and np.all(untouched == 7.0)


def test_estimated_error_takes_the_slower_of_the_last_two_rates():
    from gipsy_dolfinx.step_test import estimated_error

    assert estimated_error([1.0, 1e-5]) == math.inf  # one rate says little: not used
    # rates 1e-5 then 1e-2: theta = 1e-2, the error left is 1e-2/(1 - 1e-2) times the last one
    assert estimated_error([1.0, 1e-5, 1e-7]) == pytest.approx(1e-7 * 1e-2 / 0.99, rel=1e-12)
    assert estimated_error([1.0, 0.5, 0.6]) == math.inf  # not contracting
    # after two corrections, with the previous step's slow rate for the missing one
    assert estimated_error([1.0, 1e-5], previous_rate=1e-2) == pytest.approx(1e-5 * 1e-2 / 0.99, rel=1e-12)
    assert estimated_error([1.0, 1e-1], previous_rate=1e-2) == pytest.approx(1e-1 * 1e-1 / 0.9, rel=1e-12)


def _cubic(comm, f: float):
    import ufl
    from dolfinx import fem, mesh

    msh = mesh.create_unit_interval(comm, 8)
    V = fem.functionspace(msh, ("DG", 0))
    w, v = fem.Function(V), ufl.TestFunction(V)
    c = fem.Constant(msh, f)
    return w, (w**3 + w - c) * v * ufl.dx, c


def _root(f: float) -> float:
    """The real root of w^3 + w = f (Cardano)."""
    s = math.sqrt(f * f / 4 + 1 / 27)
    return math.copysign(abs(f / 2 + s) ** (1 / 3), f / 2 + s) - abs(s - f / 2) ** (1 / 3)


@pytest.mark.engine
@pytest.mark.mpi
def test_step_reference_converges_to_the_root_and_a_still_step_at_once(comm):
    from gipsy_cosim.errors import DivergenceError
    from gipsy_dolfinx.newton import NewtonOptions, NewtonSolver

    counts = {}
    for reference in ("first", "step"):
        w, F, _ = _cubic(comm, 3.0)  # an irrational root: the residual there is round-off, not 0
        # atol and eatol far below round-off, so that only the relative tests can stop a solve
        opts = NewtonOptions(reference=reference, atol=1e-300, eatol=1e-300)
        solver = NewtonSolver(F, w, options=opts)
        first = solver.solve(step=1)  # from 0 (the step's start: the solve's start) to the root
        # 1e-12: full Newton contracts quadratically; the last correction is below 1e-8 of the
        # step (||dw|| = 1.2 sqrt(8)), the error after it is of its square
        assert np.allclose(w.x.array, _root(3.0), rtol=0, atol=1e-12), first.history
        # a step that starts at its answer (a perfect predictor): w_n = 0, so the step moved by
        # 1.2 per cell and its first correction is round-off, far below 1e-8 of the step
        start = w.x.petsc_vec.copy()
        start.set(0.0)
        solver.step_start = start
        try:
            counts[reference] = solver.solve(step=2).iterations
        except DivergenceError:  # iterating on round-off until max_it
            counts[reference] = None
        start.destroy()
        solver.destroy()
    # measured against the step it is done at once; against its own first correction (the
    # classical test, atol out of the way) it iterates on round-off to max_it
    assert counts == {"first": None, "step": 1}, counts


@pytest.mark.engine
@pytest.mark.mpi
def test_the_floor_stops_a_step_that_barely_moves(comm):
    from gipsy_cosim.errors import DivergenceError
    from gipsy_dolfinx.newton import NewtonOptions, NewtonSolver

    results = {}
    for floor in (1e-3, 1e-300):
        w, F, c = _cubic(comm, 10.0)
        # atol and eatol far below round-off, so that only the relative tests can stop a solve
        opts = NewtonOptions(reference="step", step_floor=floor, atol=1e-300, eatol=1e-300, max_it=12)
        solver = NewtonSolver(F, w, options=opts)
        solver.solve(step=1)  # the first step: w from 0 to 2, the scale of a step
        c.value = 10.0 + 1e-12  # the next step moves the root by 1e-12 / 13: at round-off level
        try:
            results[floor] = solver.solve(step=2).iterations
        except DivergenceError:
            results[floor] = None
        if floor == 1e-3:
            # the answer is the root to round-off (the last correction is below 1e-8 of a
            # thousandth of the first step, 5.7e-11; Newton's error after it is far smaller)
            assert np.allclose(w.x.array, _root(10.0 + 1e-12), rtol=0, atol=1e-13)
        solver.destroy()
    # with the floor: converged in at most two corrections; without it the step's own increment
    # (1e-13) sets a target of 1e-21, below the round-off of the residual: no convergence
    assert results[1e-3] is not None and results[1e-3] <= 2, results
    assert results[1e-300] is None, results
