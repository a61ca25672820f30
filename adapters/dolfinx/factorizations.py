# SPDX-License-Identifier: GPL-3.0-or-later
"""Which sparse factorization the Newton loop keeps: LU, or MUMPS' symmetric LDL^T; low-rank or not.

:func:`use_factorization` gives a :class:`~.newton.NewtonSolver` a new KSP (``preonly``) with

``lu``
    MUMPS' LU of the whole matrix (the default of :func:`~.newton.make_lu_solver`).
``ldlt``
    MUMPS' symmetric LDL^T (PETSc's ``cholesky`` preconditioner with MUMPS, which factors the
    upper triangle; indefinite matrices are fine). Half the factor's memory and a cheaper
    back-substitution. The matrix must be symmetric, or, with modified Newton, nearly so: its
    factorization is then one more approximation of the current Jacobian, which the
    modified-Newton loop tolerates (a contraction that slows down refactorizes; a growing
    increment is rejected). The shell's Jacobian is the Hessian of its energy plus the constant
    mass and mass-proportional damping, symmetric but for the load stiffness of nodal moments.

and optionally MUMPS' block low-rank compression (``blr``: ICNTL(35) = 2, CNTL(7) = the
dropping tolerance), an approximate factorization. Null-pivot detection (ICNTL(24)) stays on, so
a singular matrix is still refused.
"""

from __future__ import annotations

from typing import Literal

from petsc4py import PETSc

__all__ = ["Factorization", "make_factor_solver", "use_factorization"]

Factorization = Literal["lu", "ldlt"]


def make_factor_solver(comm, A: PETSc.Mat, prefix: str, kind: Factorization,
                       blr: float | None = None) -> PETSc.KSP:
    """A KSP ``preonly`` with MUMPS' ``kind`` factorization of ``A`` (see the module docstring)."""
    if kind not in ("lu", "ldlt"):
        raise ValueError(f"given factorization {kind!r}, expected lu or ldlt")
    if blr is not None and not (0 < blr < 1):
        raise ValueError(f"given blr={blr!r}, expected a dropping tolerance in (0, 1)")
    ksp = PETSc.KSP().create(comm)
    ksp.setOptionsPrefix(prefix)
    ksp.setOperators(A)
    ksp.setType(PETSc.KSP.Type.PREONLY)
    pc = ksp.getPC()
    pc.setType(PETSc.PC.Type.CHOLESKY if kind == "ldlt" else PETSc.PC.Type.LU)
    pc.setFactorSolverType("mumps")
    ksp.setFromOptions()
    pc.setFactorSetUpSolverType()
    F = pc.getFactorMatrix()
    F.setMumpsIcntl(24, 1)
    if blr is not None:
        F.setMumpsIcntl(35, 2)
        F.setMumpsCntl(7, float(blr))
    return ksp


def use_factorization(solver, kind: Factorization, blr: float | None = None) -> None:
    """Give ``solver`` (a NewtonSolver) this factorization from now on; the next solve factorizes."""
    if kind == "ldlt":
        solver.A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
    ksp = make_factor_solver(solver.comm, solver.A, solver.prefix, kind, blr)
    solver.ksp.destroy()
    solver.ksp = ksp
    solver.factor_solver = "mumps"
    solver._factored = False
