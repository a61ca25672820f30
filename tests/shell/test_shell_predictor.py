# SPDX-License-Identifier: GPL-3.0-or-later
"""The nonlinear shell's predictor and its Newton test against the step (adapters/dolfinx/predictors.py).

A cantilever plate (1 m x 0.1 m x 10 mm aluminium, clamped at x = 0, nonlinear model, modified
Newton to 1e-8, Newmark) swings freely in its first mode from a 5 mm tip deflection, 40 steps per
period. The mode shape's P2 interpolant also holds modes far above 1/dt (shear, membrane), which
average-acceleration Newmark carries undamped: the predictors extrapolate their accelerations
and every predicted step diverges. It is then solved again from w_n, and must give the answer
of the unpredicted run.
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import ShellIntegrator, ShellMaterial, ShellNewton, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

from .test_shell_dynamics import BETA_L, F_REF, RHO, B, E, L, T, _first_mode

pytestmark = pytest.mark.engine


def _swing(predictor: str, reference: str, steps: int = 12):
    spec = ShellSpec(
        name="plate",
        thickness=T,
        material=ShellMaterial(E, 0.0, RHO),
        surface=sm.plate(L, B, 8, 1),
        model="nonlinear",
        integrator=ShellIntegrator("newmark"),
        newton=ShellNewton(modified=True),
        supports=(ShellSupport(group="x0"),),
    )
    s = ShellStructure(spec)
    s.predictor, s.newton_reference = predictor, reference
    s.initialize()
    X = s.coupling.reference_points
    w, dw = _first_mode(X[:, 0])
    q0 = np.zeros((len(X), 6))
    q0[:, 2], q0[:, 4] = 0.0025 * w, -0.0025 * dw  # tip 5 mm, the director along the slope
    s.set_initial(q0)
    its, history = [], []
    for _ in range(steps):
        s.advance(1.0 / F_REF / 40)
        its.append(s.last_result.iterations)
        history.append(s.node_values())
    failures = s.integrator.predictor_failures
    s.finalize()
    return np.array(history), its, failures


def test_a_failed_prediction_is_solved_again_and_test_against_the_step_keeps_the_answer():
    assert BETA_L > 0  # the first mode of test_shell_dynamics (Euler-Bernoulli)
    old, its_old, _ = _swing("none", "first")
    step, its_step, _ = _swing("none", "step")
    ca, _, failures_ca = _swing("constant_acceleration", "step")
    en, _, failures_en = _swing("explicit_newmark", "step")
    # each stops when its last correction (or the error left, estimated from the contraction
    # rate) is below 1e-8 of the step's increment (12 steps, increments ~ 1e-1 of the amplitude);
    # 1e-7 of the amplitude bounds what they may differ by (observed 1e-9)
    scale = np.abs(old).max()
    for other in (step, ca, en):
        np.testing.assert_allclose(other, old, rtol=0, atol=1e-7 * scale)
    assert failures_ca > 0 and failures_en > 0, (failures_ca, failures_en)  # what the docstring says
    # the test against the step (with the error estimated from the contraction) stops no later
    assert sum(its_step) <= sum(its_old), (its_step, its_old)
