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

**Learned contraction rates.** The kept factorization's corrections do not contract at one
rate: on case 6.2's chute the rates of the corrections of a step are, in order, about 1e-5, 1e-2
and 1e-4 (a transient of the stale factorization: the first correction removes the linear part
of the error, the second meets the part the kept matrix gets wrong, the third is at the floor
of round-off). An estimate from the last measured rates (1e-2) after the third correction then
asks for a fourth, which only confirms that the third was enough. So the rates are also learned
across steps: after ``n`` corrections the rate of the next one is predicted as the largest rate
measured at that position in the last :attr:`StepReference.window` converged solves with the same
factorization (modified Newton only: full Newton factors at every iteration), scaled up by how
much slower this solve's last rate is than the largest one learned at its position (a step that
contracts worse than the recent ones is assumed to go on so). With
no rate learned at that position in the window (a new factorization, or none of the recent solves
went that far), :func:`estimated_error` is used, so at least one solve in ``window`` measures the
rate again. What is learned is not part of a snapshot: a restored modified-Newton shell (which
factorizes again: its factorization is not saved either) learns anew.
"""

from __future__ import annotations

import math
from collections import deque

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
        #: position j -> (solve, rate of correction j over correction j-1) of recent solves
        self.profile: dict[int, deque] = {}
        self.solves = 0  # converged solves so far

    #: converged solves in which a rate learned at a position is used (0: never learned)
    window: int = 20

    def _learned(self, j: int) -> float | None:
        """The largest rate learned at position ``j`` in the last :attr:`window` solves, or None."""
        rates = self.profile.get(j)
        if not rates:
            return None
        while rates and rates[0][0] <= self.solves - self.window:
            rates.popleft()
        return max(r for _, r in rates) if rates else None

    def estimate(self, increments: list[float]) -> float:
        """The error left after the last of ``increments``: learned rates, else :func:`estimated_error`."""
        n = len(increments)
        if n >= 2 and self.window > 0 and min(increments[:-1]) > 0:
            ahead, last = self._learned(n), self._learned(n - 1)
            if ahead is not None and last is not None and last > 0:
                theta = ahead * max(1.0, (increments[-1] / increments[-2]) / last)
                return theta / (1.0 - theta) * increments[-1] if theta < 1.0 else math.inf
        return estimated_error(increments, self.rate)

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

    def converged(self, increments: list[float], refactored: bool = False) -> None:
        """Book the converged step's ``||dw||``, energy and rates (of its ``increments``).

        ``refactored``: the solve made a new factorization (the rates learned before are dropped).
        """
        if len(increments) >= 3 and min(increments[-3:-1]) > 0:
            self.rate = max(increments[-1] / increments[-2], increments[-2] / increments[-3])
        if refactored:
            self.profile.clear()
        self.solves += 1
        for j in range(1, len(increments)):
            if increments[j - 1] > 0:
                self.profile.setdefault(j, deque()).append((self.solves, increments[j] / increments[j - 1]))
        self.scale = max(self.scale, self.last_norm)
        self.energy_scale = max(self.energy_scale, self.last_energy)

    def destroy(self) -> None:
        """Free the work vectors."""
        self.dw.destroy()
        self.Adw.destroy()
