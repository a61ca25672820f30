# SPDX-License-Identifier: GPL-3.0-or-later
"""The shared Newton loop on a pointwise cubic problem with a known root.

R(w) = w^3 + w - f on every cell (DG0, mass-weighted), f = 10: the root is w = 2 exactly.
From w = 0 the first Jacobian is 1, so modified Newton's second increment with that stale
factorization is -1000 (it grows 100x): it must be rejected and redone with a fresh Jacobian.
"""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def _problem(comm):
    import ufl
    from dolfinx import fem, mesh

    msh = mesh.create_unit_interval(comm, 8)
    V = fem.functionspace(msh, ("DG", 0))
    w, v = fem.Function(V), ufl.TestFunction(V)
    F = (w**3 + w - 10.0) * v * ufl.dx
    return w, F


@pytest.mark.parametrize("modified", [False, True])
def test_newton_finds_the_root(comm, modified):
    from gipsy_dolfinx.newton import NewtonOptions, NewtonSolver

    w, F = _problem(comm)
    solver = NewtonSolver(F, w, options=NewtonOptions(modified=modified, max_it=60))
    result = solver.solve(step=1)
    # The loop stops at |du_k| <= 1e-8 |du_0| (|du_0| = 2 sqrt(8) here). Full Newton contracts
    # quadratically, so the error left is round-off (1e-12). Modified Newton contracts linearly at
    # a rate below refactor_rate = 0.3, so the error left is below |du_k| rate / (1 - rate) < 1e-7.
    atol = 1e-7 if modified else 1e-12
    assert np.allclose(w.x.array, 2.0, rtol=0, atol=atol), (w.x.array - 2.0, result.history)
    if modified:
        assert any(h.get("rejected") for h in result.history), result.history
        assert result.factorizations < result.iterations
    solver.destroy()


def test_newton_failure_keeps_the_state_and_reports_the_history(comm):
    from gipsy_cosim.errors import DivergenceError
    from gipsy_dolfinx.newton import NewtonOptions, NewtonSolver

    w, F = _problem(comm)
    w.x.array[:] = 0.5
    solver = NewtonSolver(F, w, options=NewtonOptions(max_it=2))
    with pytest.raises(DivergenceError, match=r"failed in step 7: no convergence in 2 iterations") as err:
        solver.solve(step=7)
    assert err.value.step == 7 and len(err.value.history) == 2
    assert np.all(w.x.array == 0.5)  # the state at the start of the step is kept
    solver.destroy()
