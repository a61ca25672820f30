# SPDX-License-Identifier: GPL-3.0-or-later
"""Keep MUMPS' symmetric LDL^T instead of its LU when the assembled matrix is symmetric.

The kept factorization of modified Newton (and the factor-once linear solver) is used for every
back-substitution of a run (full Newton's serves one solve: it keeps MUMPS' LU, unmeasured); a
back-substitution reads the whole factor, so its cost follows the factor's size. MUMPS' LDL^T
(:mod:`.factorizations`) stores half of what its LU stores (6.5 M against 13.0 M entries for case
6.2's chute) and its back-substitution costs about 0.8 of the LU's (measured in
``cases/grains_on_shell/README.md``).

Whether a matrix is symmetric is measured, not assumed: after every assembly of the Jacobian the
relative asymmetry ``||A - A^T||_F / ||A||_F`` is computed (a transposed copy, made only when a
new factorization is made: a few per run with modified Newton) and LDL^T is used when it is below
:data:`SYMMETRY_TOLERANCE`, LU otherwise. A shell's Jacobian is the Hessian of its energy plus
the constant mass and Rayleigh damping terms (the stiffness-proportional one's derivative is a
third derivative of the energy, symmetric too), symmetric to round-off; the load stiffness of
moments fixed in space and of follower pressures makes it unsymmetric, and the LU is kept then
(or taken back, should such a load appear later). LDL^T
factors the upper triangle: on a matrix symmetric to round-off its solution differs from the LU's
at the level of that round-off (3e-12 relative on case 6.2's chute).
"""

from __future__ import annotations

from petsc4py import PETSc

from gipsy_dolfinx.factorizations import Factorization, use_factorization
from gipsy_dolfinx.linear import LinearSolver

__all__ = ["SYMMETRY_TOLERANCE", "asymmetry", "symmetric_factor_class"]

#: the largest relative asymmetry ``||A - A^T||_F / ||A||_F`` factored with LDL^T
SYMMETRY_TOLERANCE = 1e-12


def asymmetry(A: PETSc.Mat) -> float:
    """``||A - A^T||_F / ||A||_F`` (0 for a zero matrix; collective)."""
    scale = A.norm(PETSc.NormType.FROBENIUS)
    if scale == 0.0:
        return 0.0
    D = A.duplicate(copy=True)
    D.transpose()  # in place: A^T
    D.axpy(-1.0, A)
    out = D.norm(PETSc.NormType.FROBENIUS) / scale
    D.destroy()
    return out


def symmetric_factor_class(base: type) -> type:
    """A subclass of the solver class ``base`` that factors with LDL^T when its matrix is symmetric.

    ``base`` is :class:`~.newton.NewtonSolver` or :class:`~.linear.LinearSolver` (or a subclass);
    the attribute ``factorization`` says which factorization the solver keeps now.
    """

    class SymmetricFactor(base):
        factorization: Factorization = "lu"
        #: the asymmetry measured at the last Jacobian assembly
        last_asymmetry: float | None = None

        def assemble_jacobian(self) -> None:
            super().assemble_jacobian()
            if self._keeps_factor and self.factor_solver == "mumps":  # not PETSc's serial LU
                self._pick_factorization()

        @property
        def _keeps_factor(self) -> bool:
            """Whether a factorization serves many solves (full Newton's serves one: not measured)."""
            return self.options.modified or isinstance(self, LinearSolver)

        def restore_factorization(self, saved: dict | None) -> None:
            super().restore_factorization(saved)
            if saved is not None and self._fresh and self._keeps_factor and self.factor_solver == "mumps":
                self._pick_factorization()

        def _pick_factorization(self) -> None:
            self.last_asymmetry = asymmetry(self.A)
            want: Factorization = "ldlt" if self.last_asymmetry <= SYMMETRY_TOLERANCE else "lu"
            if want == self.factorization:
                return
            if want == "lu":
                self.A.setOption(PETSc.Mat.Option.SYMMETRIC, False)
            use_factorization(self, want)
            self.factorization = want
            # the matrix just assembled is the one to factor: the next solve factors it
            self._factored = True
            self._fresh = True

    SymmetricFactor.__name__ = SymmetricFactor.__qualname__ = f"SymmetricFactor{base.__name__}"
    return SymmetricFactor
