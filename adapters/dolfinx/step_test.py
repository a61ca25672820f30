# SPDX-License-Identifier: GPL-3.0-or-later
"""Newton's convergence test measured against the step's own increment (``reference="step"``).

With a predictor (:mod:`.predictors`) the first Newton increment ``du_0`` is the predictor's error,
not the step's motion, so the classical test ``||du_k|| <= rtol ||du_0||`` would ask for a
tighter answer the better the predictor is. This test measures every correction against the step
instead: with ``dw = w_k+1 - w_n`` (the iterate after the correction minus the last converged
state) a step is converged when BOTH

* the increment: ``min(||du_k||, e_k) <= rtol * max(||dw||, floor * S)`` (or ``||du_k|| <= atol``),
  where ``e_k = theta / (1 - theta) ||du_k||`` is the error left after the correction estimated
  from the measured contraction rate ``theta`` (the larger of the last two; from the second
  correction on, with the slow rate of the previous step for the missing one:
  :func:`estimated_error`), and
* the energy: ``|du_k . R_k| <= etol * max(|dw . A dw|, floor^2 * E)`` (or ``<= eatol``),

where ``A`` is the matrix of the factorization in use (the kept one with modified Newton: the
energy norm of the step's increment), and ``S``, ``E`` are the largest ``||dw||`` and
``|dw . A dw|`` of any converged step so far (the problem's scale of a step). The floor (default
``1e-3``) is for a step that barely moves (a structure at rest under a steady load): its
corrections are measured against a thousandth of the largest step instead of its own motion,
which may be at the level of the round-off of the residual. Without a predictor ``||dw||`` after
the first correction is ``||du_0||``, so the increment test is the classical one; either test
may be met at the first correction (the predictor was already right to within the tolerance).

The energy ``dw . A dw`` costs one matrix-vector product, made only once the increment test
holds.
"""

from __future__ import annotations

import math

from petsc4py import PETSc

__all__ = ["StepReference", "estimated_error"]


def estimated_error(increments: list[float], previous_rate: float | None = None) -> float:
    """The error left after the last of ``increments`` (norms of the applied corrections, in order).

    For iterations contracting at a rate ``theta`` the corrections still to come sum to at most
    ``theta / (1 - theta)`` times the last one. ``theta`` is the larger of the last two measured
    rates ``||du_k|| / ||du_k-1||``: the first rate alone says little (a modified-Newton step's
    first correction removes the linear part of the error at once, and the next ones contract
    much more slowly). After two corrections the missing rate is ``previous_rate``, the slow rate
    the last converged solve measured (None: not known, no estimate). ``inf`` when there is no
    estimate or the iterations do not contract.
    """
    n = len(increments)
    if n >= 3 and increments[-2] > 0 and increments[-3] > 0:
        theta = max(increments[-1] / increments[-2], increments[-2] / increments[-3])
    elif n == 2 and previous_rate is not None and increments[-2] > 0:
        theta = max(increments[-1] / increments[-2], previous_rate)
    else:
        return math.inf
    return theta / (1.0 - theta) * increments[-1] if theta < 1.0 else math.inf


class StepReference:
    """The step's increment ``w - w_n`` and the largest ones so far (work vectors made once).

    Args:
        x: the unknown's PETSc vector.
        A: the matrix of the factorization (for the energy of the step's increment).
        floor: the fraction of the largest step below which a step is measured against it.
    """

    def __init__(self, x: PETSc.Vec, A: PETSc.Mat, floor: float) -> None:
        self.x, self.A, self.floor = x, A, float(floor)
        self.dw = x.duplicate()
        self.Adw = x.duplicate()
        self.scale = 0.0  # S: the largest ||dw|| of a converged step
        self.energy_scale = 0.0  # E: the largest |dw . A dw| of a converged step
        self.last_norm = self.last_energy = 0.0  # ||dw|| and |dw . A dw| of the last evaluation
        #: the slow contraction rate of the last converged solve that measured one (None: none yet)
        self.rate: float | None = None

    def norm(self, start: PETSc.Vec) -> float:
        """``max(||w - w_n||, floor * S)`` for the iterate now (after the correction)."""
        self.dw.waxpy(-1.0, start, self.x)
        self.last_norm = self.dw.norm()
        return max(self.last_norm, self.floor * self.scale)

    def energy(self) -> float:
        """``max(|dw . A dw|, floor^2 * E)`` for the ``dw`` of the last :meth:`norm`."""
        self.A.mult(self.dw, self.Adw)
        self.last_energy = abs(self.dw.dot(self.Adw))
        return max(self.last_energy, self.floor**2 * self.energy_scale)

    def converged(self, increments: list[float]) -> None:
        """Book the converged step's ``||dw||``, energy and slow rate (of its ``increments``)."""
        if len(increments) >= 3 and min(increments[-3:-1]) > 0:
            self.rate = max(increments[-1] / increments[-2], increments[-2] / increments[-3])
        self.scale = max(self.scale, self.last_norm)
        self.energy_scale = max(self.energy_scale, self.last_energy)

    def destroy(self) -> None:
        """Free the work vectors."""
        self.dw.destroy()
        self.Adw.destroy()
