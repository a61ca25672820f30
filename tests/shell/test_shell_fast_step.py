# SPDX-License-Identifier: GPL-3.0-or-later
"""The shell's cheaper modified-Newton step: learned contraction rates and LDL^T (session 5).

``adapters/dolfinx/step_test.py`` learns, across steps, the contraction rate of each correction of
the kept factorization (the estimate of the error left), and ``adapters/dolfinx/symmetric_factor.py``
keeps MUMPS' LDL^T instead of its LU when the assembled Jacobian is symmetric. Checked here:

* the learned estimate's arithmetic (no engine);
* on case 6.2's reduced chute (real dolfinx, the nonlinear shell, modified Newton to 1e-8,
  Newmark at dt 1e-4) under a rough grains-like load: the new step takes fewer iterations than
  the old one (LU, rates of the solve only) and gives the same displacements;
* the Jacobian is measured: LDL^T for the symmetric one, LU when a moment fixed in space
  (its load stiffness is unsymmetric) acts; on one and two ranks (``-m mpi``).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI
from petsc4py import PETSc

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import (
    ShellIntegrator,
    ShellLoad,
    ShellMaterial,
    ShellNewton,
    ShellSpec,
    ShellSupport,
)
from gipsy_dolfinx.shell_structure import ShellStructure
from gipsy_dolfinx.step_test import StepReference, estimated_error
from gipsy_dolfinx.symmetric_factor import SYMMETRY_TOLERANCE

CASE = Path(__file__).resolve().parents[2] / "cases" / "grains_on_shell"
DT = 1e-4


def _reference() -> StepReference:
    x = PETSc.Vec().createSeq(2, comm=PETSc.COMM_SELF)
    return StepReference(x, None, 1e-3)


def test_learned_rates_predict_the_next_correction_and_expire():
    ref = _reference()
    # three solves with the chute's profile: rates 1e-5, 1e-2, then 1e-4 (the fourth correction)
    for _ in range(3):
        ref.converged([1.0, 1e-5, 1e-7, 1e-11])
    # after three corrections: the learned rate of the fourth, 1e-4 (the solve's own rates say 1e-2)
    got = ref.estimate([1.0, 1e-5, 1e-7])
    assert math.isclose(got, 1e-4 / (1 - 1e-4) * 1e-7, rel_tol=1e-12), got
    assert estimated_error([1.0, 1e-5, 1e-7], ref.rate) > 100 * got  # what it was before
    # a solve contracting 10 x slower than the learned at its last position: 10 x the learned rate
    got = ref.estimate([1.0, 1e-5, 1e-6])
    assert math.isclose(got, 1e-3 / (1 - 1e-3) * 1e-6, rel_tol=1e-12), got
    # nothing learned beyond the fourth correction: the solve's own rates
    assert ref.estimate([1.0, 1e-5, 1e-7, 1e-11]) == estimated_error([1.0, 1e-5, 1e-7, 1e-11], ref.rate)
    # solves that stop at three corrections do not measure the fourth: after `window` of them
    # the learned rate has expired and the solve's own rates are used (so one measures it again)
    for _ in range(ref.window):
        ref.converged([1.0, 1e-5, 1e-7])
    assert ref.estimate([1.0, 1e-5, 1e-7]) == estimated_error([1.0, 1e-5, 1e-7], ref.rate)
    # a new factorization drops what was learned with the old one
    ref.converged([1.0, 1e-5, 1e-7, 1e-11])
    ref.converged([1.0, 1e-3, 1e-4], refactored=True)
    assert ref.estimate([1.0, 1e-5, 1e-7]) == estimated_error([1.0, 1e-5, 1e-7], ref.rate)
    ref.destroy()


def _chute(old: bool):
    from gipsy_cosim.scene.loading import load_scene
    from gipsy_dolfinx.shell_plugin import shell_spec

    scene, _ = load_scene(CASE / "case_reduced.yaml")
    spec = dataclasses.replace(shell_spec(scene, 0, CASE), contact_side="mid")  # loads at the nodes
    s = ShellStructure(spec, MPI.COMM_WORLD)
    s.initialize()
    if old:
        s.model.solver_class = None  # MUMPS' LU always
    s.integrator = s._make_integrator(DT)
    if old:
        s.integrator.solver._step.window = 0  # the error estimated from the solve's own rates
    return s


def _grains_like_load(s: ShellStructure, steps: int, record_from: int) -> tuple[list[int], np.ndarray]:
    """The grains' weight (0.171 N) landing on the trough's middle strip over 2-7 ms, with nodal
    weights drawn anew at every step (seeded) and relaxed with w = 0.1, as the coupling does."""
    x = s.coupling.reference_points
    strip = np.abs(x[:, 1]) < 0.02
    applied = np.zeros((s.n_points, 3))
    its = []
    for k in range(steps):
        rng = np.random.default_rng(1000 + k)
        ramp = min(1.0, max(0.0, (k * DT - 0.002) / 0.005))
        w = rng.random(s.n_points) * strip
        f = np.zeros_like(applied)
        f[:, 2] = -0.171 * ramp * w / w.sum()
        applied += 0.1 * (f - applied)
        s.write(s.name, "contact_force", applied)
        s.advance(DT)
        if k >= record_from:
            its.append(s.last_result.iterations)
    return its, s.node_values()


@pytest.mark.engine
def test_the_new_step_takes_fewer_iterations_for_the_same_answer_on_the_reduced_chute():
    old, new = _chute(old=True), _chute(old=False)
    its_old, q_old = _grains_like_load(old, 110, 80)  # the load is on from step 70
    its_new, q_new = _grains_like_load(new, 110, 80)
    assert getattr(old.integrator.solver, "factorization", "lu") == "lu"
    assert new.integrator.solver.factorization == "ldlt"
    assert new.integrator.solver.last_asymmetry <= SYMMETRY_TOLERANCE
    # observed over these 30 steps: 3.13 against 3.03 iterations per step (the old test's fourth
    # correction only confirmed the third); an iteration count, not a time
    assert sum(its_new) < sum(its_old), (its_new, its_old)
    assert max(its_new) <= 4
    # both stop with the error estimated below 1e-8 of each step's increment; over 110 steps of
    # this damped chute the displacements may differ by far less than 1e-7 of the largest
    # (observed 2e-9 at the tip); LDL^T's round-off is 3e-12 of a solution
    u_old, u_new = q_old[:, :3], q_new[:, :3]
    scale = np.abs(u_old).max()
    assert scale > 1e-7  # the load bent the chute (about 1 um)
    np.testing.assert_allclose(u_new, u_old, rtol=0, atol=1e-7 * scale)
    for s in (old, new):
        s.finalize()


def _plate(moment: bool) -> ShellSpec:
    # the plate of test_shell_predictor.py (the same forms); the load at the one node in the box,
    # the middle of the tip edge (a nodal load: no form of its own)
    tip = ((0.99, 0.04, -0.01), (1.01, 0.06, 0.01))
    load = (ShellLoad(box=tip, moment=(0.0, 50.0, 0.0)) if moment
            else ShellLoad(box=tip, force=(0.0, 0.0, -50.0)))
    return ShellSpec(
        name="plate", thickness=0.01, material=ShellMaterial(7.0e10, 0.0, 2700.0),
        surface=sm.plate(1.0, 0.1, 8, 1), model="nonlinear", integrator=ShellIntegrator("newmark"),
        newton=ShellNewton(modified=True), supports=(ShellSupport(group="x0"),), loads=(load,),
    )


@pytest.mark.engine
@pytest.mark.mpi
def test_the_jacobian_is_measured_ldlt_when_symmetric_lu_under_a_moment_fixed_in_space():
    # A cantilever plate (1 m x 0.1 m x 10 mm, clamped at x = 0, nonlinear, modified Newton):
    # under a tip force its Jacobian is symmetric (round-off: observed 9e-17); a tip moment fixed
    # in space adds its load stiffness, unsymmetric (observed 2.9e-9 relative)
    got = {}
    for moment in (False, True):
        s = ShellStructure(_plate(moment), MPI.COMM_WORLD)
        s.initialize()
        for _ in range(3):
            s.advance(1e-3)
        solver = s.integrator.solver
        got[moment] = (solver.factorization, solver.last_asymmetry, s.node_values())
        s.finalize()
    assert got[False][0] == "ldlt" and got[False][1] <= SYMMETRY_TOLERANCE, got[False][:2]
    assert got[True][0] == "lu" and got[True][1] > SYMMETRY_TOLERANCE, got[True][:2]
    # the same answer as MUMPS' LU of the same steps: within 1e-8 of each step's increment
    s = ShellStructure(_plate(False), MPI.COMM_WORLD)
    s.initialize()
    s.model.solver_class = None
    for _ in range(3):
        s.advance(1e-3)
    q_lu = s.node_values()
    s.finalize()
    scale = np.abs(q_lu[:, :3]).max()
    np.testing.assert_allclose(got[False][2][:, :3], q_lu[:, :3], rtol=0, atol=1e-8 * scale)
