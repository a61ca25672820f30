# SPDX-License-Identifier: GPL-3.0-or-later
"""Smoke test of the dolfinx side: a 3D elasticity solve against a closed form.

An elastic column (nu = 0) of height L hangs under its own weight, fixed axially at z = 0 and
held on the symmetry planes x = 0 and y = 0. The exact solution is uniaxial:
u = (0, 0, -rho g (L z - z^2/2) / E). It is quadratic in z, so P2 tetrahedra reproduce it up to
round-off: the tolerance 1e-9 relative leaves room for the LU solve's round-off (~1e-13 cond).
"""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def test_column_under_self_weight_matches_closed_form(comm):
    import ufl
    from dolfinx import fem, mesh
    from dolfinx.fem.petsc import LinearProblem
    from mpi4py import MPI

    L, E, nu, rho, g = 2.0, 1.0e7, 0.0, 1000.0, 9.81
    msh = mesh.create_box(comm, [np.zeros(3), np.array([0.3, 0.2, L])], [2, 2, 6],
                          mesh.CellType.tetrahedron)
    V = fem.functionspace(msh, ("Lagrange", 2, (3,)))
    lmbda, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)

    def sigma(w):
        eps = ufl.sym(ufl.grad(w))
        return 2 * mu * eps + lmbda * ufl.tr(eps) * ufl.Identity(3)

    f = fem.Constant(msh, np.array([0.0, 0.0, -rho * g]))
    a = ufl.inner(sigma(u), ufl.sym(ufl.grad(v))) * ufl.dx
    rhs = ufl.inner(f, v) * ufl.dx
    fdim = msh.topology.dim - 1
    bcs = []
    for axis, where in ((2, lambda x: np.isclose(x[2], 0.0)), (0, lambda x: np.isclose(x[0], 0.0)),
                        (1, lambda x: np.isclose(x[1], 0.0))):
        facets = mesh.locate_entities_boundary(msh, fdim, where)
        Vi, _ = V.sub(axis).collapse()
        dofs = fem.locate_dofs_topological((V.sub(axis), Vi), fdim, facets)
        zero = fem.Function(Vi)
        bcs.append(fem.dirichletbc(zero, dofs, V.sub(axis)))
    problem = LinearProblem(a, rhs, bcs=bcs, petsc_options={
        "ksp_type": "preonly", "pc_type": "lu", "pc_factor_mat_solver_type": "mumps"})
    uh = problem.solve()

    exact = fem.Function(V)
    exact.interpolate(lambda x: np.vstack([0 * x[0], 0 * x[0], -rho * g * (L * x[2] - x[2] ** 2 / 2) / E]))
    err = fem.assemble_scalar(fem.form(ufl.inner(uh - exact, uh - exact) * ufl.dx))
    ref = fem.assemble_scalar(fem.form(ufl.inner(exact, exact) * ufl.dx))
    rel = np.sqrt(comm.allreduce(err) / comm.allreduce(ref))
    assert rel < 1e-9, f"relative L2 error {rel:.3e} of a quadratic field with P2 elements"
    tip = rho * g * L**2 / (2 * E)
    assert np.isclose(comm.allreduce(-uh.x.array.min(), op=MPI.MAX), tip, rtol=1e-9)
