# SPDX-License-Identifier: GPL-3.0-or-later
"""The linear-model solver shared by beam and shell.

Assemble and factorize once, then one back-substitution per step.

:class:`LinearSolver` has the interface of :class:`~.newton.NewtonSolver` (``solve(step)``,
``invalidate()``, ``assemble_rhs()``, the hooks, the counters) so that an integrator takes either.
For a residual ``R(w)`` that is affine in ``w`` (a linear model), one step of Newton from any
``w`` is exact: ``w += J^{-1} (-R(w))``. ``J`` is assembled and factorized at the first solve
(and again only after :meth:`LinearSolver.invalidate`, e.g. when the time step changes).
"""
from __future__ import annotations

import math

from gipsy_dolfinx.newton import NewtonResult, NewtonSolver

__all__ = ["LinearSolver"]


class LinearSolver(NewtonSolver):
    """One back-substitution per solve with a factorization made once (see the module docstring).

    Takes the same arguments as :class:`~.newton.NewtonSolver`; ``options`` is not used (there is
    no iteration). The result reports 1 iteration and the increment norm.
    """

    def solve(self, step: int | str = 0) -> NewtonResult:
        """Apply the one exact increment of the affine residual."""
        self.x.copy(self._backup)
        self.assemble_rhs()
        made = 0
        if not self._factored:
            self.assemble_jacobian()
            made = 1
        self._linear_solve(step)
        dnorm = self.du.norm()
        energy = abs(self.du.dot(self.b))
        history = [{"it": 0, "du": dnorm, "energy": energy, "refactored": bool(made)}]
        if not (math.isfinite(dnorm) and math.isfinite(energy)):
            self._fail(step, history, "a non-finite increment")
        self.update(self.du)
        if self.on_increment is not None:
            self.on_increment(0)
        return NewtonResult(iterations=1, factorizations=made, history=history)
