# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's compiled Newton solve (adapters/dolfinx/beam_native.py) against its Python path.

The compiled solve calls the same FFCx kernel, adds its element vectors in dolfinx's order, applies
the kept factorization by PETSc's own ``MatSolve`` and takes PETSc's norms, with the tests of
:meth:`.NewtonSolver.solve` in the same order; the Newmark update and the end of step do the
numpy operations in the same order without fused multiply-adds. So the two paths must agree BIT
FOR BIT (tolerance 0): displacement, rotation increment, velocity, acceleration, the nodal
rotations and the quadrature-point history, the iteration histories and the work counters, on a
rod impact in miniature (a clamped rod under a moving contact force between nodes, modified
Newton, Newmark), with a prescribed support rotation (the lifting, called back from C), steps
with a point moment (they take the Python path inside the same run), a change of the time step,
and a failing solve
(the same error, the state put back). The Python path is the same model with
``GIPSY_BEAM_NATIVE=0``.
"""

from __future__ import annotations

import numpy as np
import pytest
from mpi4py import MPI

from gipsy_cosim.errors import DivergenceError

pytestmark = [pytest.mark.engine]

DT = 2e-4


def _spec(cantilever, *, turned=False, solver="modified", max_iterations=30):
    from gipsy_dolfinx import beam_spec as bs

    turn = {"rotation": (0.0, 0.0, 0.02), "ramp": 20 * DT} if turned else {}
    return cantilever(
        count=10, kind="newmark", solver=solver,
        supports=(bs.SupportSpec(at="start", fix="all", **turn),),
        coupling_points=tuple(np.linspace(0.0, 1.0, 14)),  # between the nodes
        integrator={"max_iterations": max_iterations},
    )


def _run(spec, steps, native, monkeypatch, moments=False, scale=1.0, change_dt=False):
    from gipsy_dolfinx.beam_structure import BeamStructure

    monkeypatch.setenv("GIPSY_BEAM_NATIVE", "1" if native else "0")
    beam = BeamStructure(spec, MPI.COMM_WORLD, dt=DT, interface_loads="mean")
    beam.initialize()
    m = beam.model
    solver = m.integrator.solver
    n = m.contact.n
    s = np.linspace(0.0, 1.0, n)
    results, error = [], None
    try:
        for k in range(steps):
            # an impact's force: a pulse that travels along the rod and comes back
            centre = 0.5 + 0.4 * np.sin(0.05 * k)
            f = np.zeros((n, 3))
            f[:, 1] = scale * 50.0 * np.exp(-(((s - centre) / 0.08) ** 2)) * np.sin(0.11 * k) ** 2
            f[:, 2] = -0.3 * f[:, 1]
            beam.write("rod", "contact_force", f)
            mom = np.zeros((n, 3))
            if moments and k % 7 == 3:
                mom[n // 2] = (0.0, 0.0, 0.2)
            beam.write("rod", "contact_moment", mom)
            beam.advance(DT if not change_dt or k < steps // 2 else DT / 2)
            results.append(m.integrator.solver.n_solve)
    except DivergenceError as err:
        error = err
    it = m.integrator
    out = {"w": m.w.x.array, "v": it.v_n.x.array, "a": it.a_n.x.array, "Q_nodes": m.Q_nodes,
           "Qn": m.Qn.x.array, "kn": m.kn.x.array, "Qm": m.Qm.x.array}
    out = {k: np.array(v, copy=True) for k, v in out.items()}
    out["counters"] = dict(it.counters)
    out["solves"] = results
    out["native"] = getattr(solver, "native_solves", 0)
    out["reason"] = getattr(solver, "native_reason", "no native solver")
    out["error"] = error
    beam.finalize()
    return out


def _same(a, b):
    for key in ("w", "v", "a", "Q_nodes", "Qn", "kn", "Qm"):
        assert a[key].tobytes() == b[key].tobytes(), (key, float(np.max(np.abs(a[key] - b[key]))))
    assert a["counters"] == b["counters"]
    assert a["solves"] == b["solves"]


@pytest.mark.parametrize("turned,moments", [(False, False), (True, True)])
def test_native_solve_is_bitwise_the_python_solve(cantilever, monkeypatch, turned, moments):
    steps = 150
    spec = _spec(cantilever, turned=turned)
    # the second case also halves the time step half-way (new Newmark constants, a new factorization)
    native = _run(spec, steps, True, monkeypatch, moments=moments, change_dt=turned)
    python = _run(spec, steps, False, monkeypatch, moments=moments, change_dt=turned)
    assert native["reason"] is None, native["reason"]
    assert python["native"] == 0 and python["reason"] == "GIPSY_BEAM_NATIVE=0"
    if moments:  # a solve with a point moment on (written 1 step in 7, its step mean carried on) is Python's
        assert steps // 3 < native["native"] < steps, native["native"]
    else:
        assert native["native"] == steps
    assert np.abs(native["w"]).max() > 1e-6 and np.abs(native["v"]).max() > 1e-4  # the rod moved
    assert native["counters"]["factor"] >= 2  # the kept factorization was renewed during the run
    _same(native, python)


def test_native_failure_is_the_python_failure(cantilever, monkeypatch):
    """A solve that cannot converge in the iterations allowed: the same error, the state put back."""
    spec = _spec(cantilever, solver="modified", max_iterations=2)
    native = _run(spec, 40, True, monkeypatch, scale=2e4)
    python = _run(spec, 40, False, monkeypatch, scale=2e4)
    assert native["error"] is not None and python["error"] is not None
    assert str(native["error"]) == str(python["error"])
    assert native["error"].history == python["error"].history
    assert native["native"] >= 1
    _same(native, python)


@pytest.mark.mpi
def test_the_compiled_path_is_taken_on_one_rank_only(cantilever):
    """Chosen automatically: on one rank every piece compiled; on more, the Python path (distributed beam)."""
    from gipsy_dolfinx.beam_structure import BeamStructure

    beam = BeamStructure(_spec(cantilever), MPI.COMM_WORLD, dt=DT, interface_loads="mean")
    beam.initialize()
    m = beam.model
    beam.advance(DT)
    reason = m.integrator.solver.native_reason
    if MPI.COMM_WORLD.size == 1:
        assert reason is None and m._native_finish and m.integrator._native_newmark is not None
    else:
        assert reason == "more than one rank" and m._native_finish is False and m._native_forces is False
    beam.finalize()
