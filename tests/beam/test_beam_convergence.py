# SPDX-License-Identifier: GPL-3.0-or-later
"""Mesh convergence order of the 2-node and 3-node elements (fitted), and the divergence report.

Mesh order: a cantilever under an end moment M = EI/L (one radian at the tip) bends into a circular
arc of radius L (exact, nonlinear). The tip-position error over n = 2, 4, 8, 16 elements is fitted
in log-log. Observed: 2.00 for 2-node and 4.00 for 3-node elements (nodal superconvergence of the
reduced-integrated quadratic element).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import EI, LENGTH

pytestmark = [pytest.mark.engine]


def _tip_error(cantilever, nodes, count):
    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import LoadSpec

    phi = 1.0
    beam = BeamModel(
        cantilever(
            count=count, nodes=nodes, loads=[LoadSpec(at="end", moment=(0, 0, phi * EI / LENGTH), ramp=1.0)]
        )
    )
    beam.set_dt(0.25)
    beam.initialize()
    for _ in range(4):
        beam.step()
    R = LENGTH / phi
    exact = np.array([R * math.sin(phi), R * (1 - math.cos(phi)), 0.0])
    return np.linalg.norm(beam.node_positions()[-1] - exact)


@pytest.mark.parametrize("nodes,expected", [(2, 2.0), (3, 4.0)])
def test_mesh_convergence_order(cantilever, nodes, expected):
    ns = np.array([2, 4, 8, 16])
    errs = np.array([_tip_error(cantilever, nodes, n) for n in ns])
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    # the fitted order within 0.2 of the element's order at the nodes (observed 2.00 and 4.00)
    assert abs(slope - expected) < 0.2, f"{nodes}-node: fitted order {slope:.3f}, errors {errs}"


def test_a_step_that_cannot_converge_reports_and_keeps_the_last_state(cantilever):
    """Two small load steps converge; a jump to the full 2 pi roll-up in one step fails."""
    from gipsy_cosim.errors import DivergenceError
    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import LoadSpec

    M = 2 * math.pi * EI / LENGTH
    beam = BeamModel(
        cantilever(loads=[LoadSpec(at="end", moment=(0, 0, M), ramp=1.0)], integrator={"max_iterations": 12})
    )
    beam.set_dt(0.1)
    beam.initialize()
    beam.step()
    beam.step()
    before = beam.integrator.save_state()
    tip_before = beam.node_positions()[-1]
    beam.set_dt(0.8)
    with pytest.raises(DivergenceError) as info:
        beam.step()
    err = info.value
    assert err.step == 3, f"step {err.step}"
    assert len(err.history) >= 1 and {"it", "du", "energy"} <= set(err.history[0])
    # one line: the step, the load parameter and the last three residuals; the history is kept whole
    assert "step 3" in str(err) and "last residuals" in str(err) and "\n" not in str(err)
    after = beam.integrator.save_state()
    for key in ("w", "w_n"):
        assert np.array_equal(before[key], after[key]), key
    for key in ("Qn", "kn", "Q_nodes"):
        assert np.array_equal(before["model"][key], after["model"][key]), key
    assert after["t"] == before["t"] and after["step"] == before["step"]
    assert np.array_equal(beam.node_positions()[-1], tip_before)
    # and the run goes on from there with small steps, to the full circle
    beam.set_dt(0.1)
    for _ in range(8):
        beam.step()
    assert np.linalg.norm(beam.node_positions()[-1]) < 5e-3 * LENGTH


def test_modified_newton_reuses_the_factorization_and_agrees_with_full_newton(cantilever):
    """A large-deflection dynamic run: same answer, far fewer factorizations, refactoring when slow."""
    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import LoadSpec

    P = 2 * EI / LENGTH**2
    out = {}
    for solver in ("newton", "modified"):
        beam = BeamModel(
            cantilever(kind="newmark", solver=solver, loads=[LoadSpec(at="end", force=(0, -P, 0), ramp=0.2)])
        )
        beam.set_dt(0.02)
        beam.initialize()
        for _ in range(20):
            beam.step()
        out[solver] = (beam.node_positions(), beam.integrator.counters)
    (x_full, c_full), (x_mod, c_mod) = out["newton"], out["modified"]
    # both converge to 1e-8 relative increments: they agree far below the deflection (~0.3 L)
    assert np.abs(x_full - x_mod).max() < 1e-6 * LENGTH
    assert np.abs(x_full[-1, 1]) > 0.1 * LENGTH
    assert c_mod["factor"] < c_full["factor"] / 3, (c_mod, c_full)
    assert c_mod["factor"] > 1  # the contraction slowed at some point and a new factorization was made


@pytest.mark.parametrize("nodes", [2, 3])
def test_no_shear_locking_as_the_beam_gets_thin(cantilever, nodes):
    """Tip load on linear cantilevers with L/r = 1e2, 1e3, 1e4: the error does not grow with L/r.

    A locking element's deflection would fall like (r/L)^2; reduced integration keeps the error of
    10 elements at its slenderness-independent value (2-node: PL^3/(12 EI n^2) relative 1/(4 n^2)
    = 0.25 %; 3-node: nodally exact).
    """
    from beam_cases import POISSON, YOUNG

    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import LoadSpec, SectionSpec

    ratios = []
    for r in (1e-2, 1e-3, 1e-4):
        P = 1e-3 * YOUNG * math.pi * r**4 / 4 / LENGTH**2
        beam = BeamModel(
            cantilever(nodes=nodes, radius=r, model="linear", loads=[LoadSpec(at="end", force=(0, -P, 0))])
        )
        beam.initialize()
        beam.step()
        s = SectionSpec(radius=r).properties(YOUNG, POISSON, 1.0)
        exact = P * LENGTH**3 / (3 * s.EI2) + P * LENGTH / s.GA2
        ratios.append(-beam.node_displacements()[-1, 1] / exact)
    ratios = np.array(ratios)
    assert np.all(np.abs(ratios - 1) < 3e-3), f"{nodes}-node: deflection / exact = {ratios}"
    assert np.ptp(ratios) < 1e-4, f"{nodes}-node: the error depends on the slenderness: {ratios}"


@pytest.mark.parametrize("model", ["linear", "nonlinear"])
def test_a_beam_without_supports_is_reported_as_singular(cantilever, model):
    """A static beam with no support has rigid-body motions: the LU's null pivot names the cause.

    Serially the beam factorizes with PETSc's LU (a zero pivot fails the factorization); on more
    ranks with MUMPS (its null-pivot count).
    """
    from gipsy_cosim.errors import DivergenceError
    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import LoadSpec

    beam = BeamModel(cantilever(model=model, supports=(), loads=[LoadSpec(at="end", force=(0, -1e-3, 0))]))
    beam.initialize()
    with pytest.raises(DivergenceError, match="singular.*supports"):
        beam.step()
    assert np.all(beam.w.x.array == 0)  # nothing was applied


def test_the_serial_lu_and_mumps_give_the_same_dynamic_run(cantilever):
    """PETSc's LU (the serial default) and MUMPS: the same steps to round-off, with a prescribed
    root motion (the lifting of non-zero Dirichlet values) and contact forces and moments."""
    from mpi4py import MPI

    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import SupportSpec

    if MPI.COMM_WORLD.size > 1:
        pytest.skip("the serial LU is serial")
    out = {}
    for lu in ("petsc", "mumps"):
        spec = cantilever(
            kind="newmark",
            supports=(SupportSpec(at="start", fix="all", displacement=(0.0, 1e-3, 0.0), rotation=(0, 0, 0.05),
                                  ramp=0.02),),
        )
        beam = BeamModel(spec)
        beam.serial_factor_solver = lu
        beam.set_dt(2e-3)
        beam.initialize()
        assert beam.integrator.solver.factor_solver == lu
        beam.contact.force[-3] = (0.0, 0.0, -2.0)
        beam.contact.moment[-1] = (0.1, 0.0, 0.0)
        for _ in range(15):
            beam.step()
        out[lu] = (beam.node_positions(), beam.node_rotations(), beam.integrator.counters)
    (x_p, q_p, c_p), (x_m, q_m, c_m) = out["petsc"], out["mumps"]
    assert np.abs(x_p - x_m).max() < 1e-12 * LENGTH
    assert np.abs(q_p - q_m).max() < 1e-12
    assert np.abs(x_p[-1] - x_p[0]).max() > 1e-4  # it moved
    assert c_p == c_m  # the same Newton iterations
