# SPDX-License-Identifier: GPL-3.0-or-later
"""Acceleration of the iterated coupling's fixed point: none, constant, Aitken, IQN-ILS (after preCICE).

Within one coupling step the manager iterates the map ``x -> F(x)`` on the interface load x (the
structure solves under x, the DEM answers with F(x)). With the residual ``r_k = F(x_k) - x_k`` the
next input is ``x_k+1 = x_k + w_k r_k``. The factor w_k comes from one object per run with one
interface (:class:`Relaxation`): :meth:`~Relaxation.start` at the start of each coupling step,
:meth:`~Relaxation.next_input` after each unconverged iteration.

- **none**: w = 1 (plain fixed-point iteration);
- **constant**: w = ``factor``;
- **Aitken** (dynamic, Irons-Tuck): w_0 = ``factor``, then
  ``w_k = -w_k-1 (r_k-1 . (r_k - r_k-1)) / |r_k - r_k-1|^2``, clipped to ``[-max_factor, max_factor]``;
  an unchanged residual keeps the last factor;
- **IQN-ILS** (interface quasi-Newton with an inverse Jacobian from a least-squares model;
  Degroote et al. 2009, preCICE's ``IQN-ILS``): from the iterates' differences
  ``V = [r_k - r_k-1, ...]`` and ``W = [F(x_k) - F(x_k-1), ...]`` of this step and of the last
  ``reuse`` steps, ``x_k+1 = F(x_k) + W c`` with ``c`` the least-squares solution of ``V c = -r_k``.
  Columns that are nearly linearly dependent on newer ones are dropped before solving (``QR2``: a
  column whose part orthogonal to the newer columns is below ``epsilon`` of its norm, by
  modified Gram-Schmidt, newest first; ``QR1``: a column whose diagonal entry of R is below
  ``epsilon`` times the largest). Without any column (the first iteration of a run, or after
  :meth:`IQNILS.reset`) the update is a constant relaxation with ``factor``. A scalar factor
  (Aitken) can only damp all the interface's modes by one number; IQN-ILS learns the interface's
  response mode by mode, which is what large added-mass ratios need.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "Relaxation",
    "NoRelaxation",
    "ConstantRelaxation",
    "AitkenRelaxation",
    "IQNILS",
    "make_relaxation",
]


class Relaxation:
    """The interface of every relaxation; this base class is the plain iteration (w = 1)."""

    factor: float = 1.0  # the factor of the latest update

    resets = 0  # how often the history was dropped (quasi-Newton methods only)

    def start(self) -> None:
        """Forget the previous step's iterations (called at the start of each coupling step)."""

    def reset(self) -> None:
        """Drop everything learned (the interface map changed its nature, e.g. a contact opened)."""

    def forget_past(self) -> bool:
        """Drop what past coupling steps taught (their interface map is not this one any more).

        Returns whether anything was dropped.
        """
        return False

    def next_input(self, x: np.ndarray, r: np.ndarray) -> np.ndarray:
        """The next interface load from the current one ``x`` and its residual ``r`` (flat arrays)."""
        self.factor = self._factor(r)
        return x + self.factor * r

    def _factor(self, r: np.ndarray) -> float:
        return 1.0


NoRelaxation = Relaxation


class ConstantRelaxation(Relaxation):
    """w = ``factor`` at every iteration."""

    def __init__(self, factor: float) -> None:
        self.initial = float(factor)
        self.factor = self.initial

    def _factor(self, r: np.ndarray) -> float:
        return self.initial


class AitkenRelaxation(Relaxation):
    """Aitken's dynamic factor (see the module docstring); the first factor of a step is ``factor``."""

    def __init__(self, factor: float, max_factor: float) -> None:
        self.initial = float(factor)
        self.max_factor = float(max_factor)
        self.factor = self.initial
        self._r_prev: np.ndarray | None = None

    def start(self) -> None:
        """The next factor is ``factor`` again; the previous step's residual is forgotten."""
        self.factor = self.initial
        self._r_prev = None

    def _factor(self, r: np.ndarray) -> float:
        prev, self._r_prev = self._r_prev, r
        if prev is None:
            return self.initial
        dr = r - prev
        den = float(dr @ dr)
        if den == 0.0:
            return self.factor
        w = -self.factor * float(prev @ dr) / den
        return float(np.clip(w, -self.max_factor, self.max_factor))


class IQNILS(Relaxation):
    """Interface quasi-Newton, inverse least squares (see the module docstring)."""

    def __init__(self, factor: float, reuse: int = 8, filter: str = "QR2", epsilon: float = 1e-2) -> None:
        if filter not in ("QR1", "QR2", "none"):
            raise ValueError(f"given filter {filter!r}, expected QR1, QR2 or none")
        self.initial = float(factor)
        self.factor = self.initial
        self.reuse = int(reuse)
        self.filter = filter
        self.epsilon = float(epsilon)
        self.resets = 0
        self.columns = 0  # columns used by the last update (after filtering)
        self._v: list[np.ndarray] = []  # this step's residual differences, oldest first
        self._w: list[np.ndarray] = []  # this step's F(x) differences
        self._old: list[tuple[list[np.ndarray], list[np.ndarray]]] = []  # past steps, newest first
        self._r: np.ndarray | None = None
        self._f: np.ndarray | None = None

    def start(self) -> None:
        """Keep this step's columns for the next ``reuse`` steps; the next residual starts a new step."""
        if self._v and self.reuse > 0:
            self._old.insert(0, (self._v, self._w))
            del self._old[self.reuse :]
        self._v, self._w = [], []
        self._r = self._f = None

    def reset(self) -> None:
        """Drop every column, of this step and of the past ones."""
        self.resets += 1
        self._v, self._w, self._old = [], [], []
        self._r = self._f = None

    def forget_past(self) -> bool:
        """Drop the past steps' columns; this step's secants stay (they sample this step's map)."""
        if not self._old:
            return False
        self.resets += 1
        self._old = []
        return True

    def next_input(self, x: np.ndarray, r: np.ndarray) -> np.ndarray:
        """``F(x) + W c``, ``V c = -r`` in the least-squares sense (constant relaxation without columns)."""
        f = x + r
        if self._r is not None and self._r.shape == r.shape:
            self._v.append(r - self._r)
            self._w.append(f - self._f)
        self._r, self._f = r.copy(), f.copy()
        v = [*reversed(self._v), *(c for vs, _ in self._old for c in reversed(vs))]  # newest first
        w = [*reversed(self._w), *(c for _, ws in self._old for c in reversed(ws))]
        if v:
            q, rr, kept = self._qr(np.column_stack(v))
        if not v or not kept:
            self.columns = 0
            self.factor = self.initial
            return x + self.initial * r
        self.columns = len(kept)
        c = np.linalg.solve(rr, -(q.T @ r))  # R c = -Q^T r: least squares on the kept columns
        self.factor = 1.0
        return f + np.column_stack([w[i] for i in kept]) @ c

    def _qr(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[int]]:
        """Thin QR of the columns of ``v`` (newest first), dropping the filtered ones."""
        qs: list[np.ndarray] = []
        kept: list[int] = []
        rows: list[np.ndarray] = []
        for j in range(v.shape[1]):
            col = v[:, j].copy()
            norm0 = float(np.linalg.norm(col))
            if norm0 == 0.0:
                continue
            coef = np.zeros(len(qs))
            for i, qi in enumerate(qs):  # modified Gram-Schmidt
                coef[i] = float(qi @ col)
                col -= coef[i] * qi
            norm = float(np.linalg.norm(col))
            if norm <= 1e-14 * norm0:  # dependent to rounding: never solvable, whatever the filter
                continue
            if self.filter == "QR2" and norm < self.epsilon * norm0:
                continue
            if self.filter == "QR1" and rows and norm < self.epsilon * max(rw[-1] for rw in rows):
                continue
            qs.append(col / norm)
            rows.append(np.append(coef, norm))
            kept.append(j)
        n = len(kept)
        rr = np.zeros((n, n))
        for i, rw in enumerate(rows):
            rr[: len(rw), i] = rw
        q = np.column_stack(qs) if qs else np.zeros((v.shape[0], 0))
        return q, rr, kept


def make_relaxation(
    method: str,
    factor: float,
    max_factor: float,
    reuse: int = 8,
    filter: str = "QR2",
    epsilon: float = 1e-2,
) -> Relaxation:
    """The relaxation named by ``coupling.relaxation.method``: none, constant, aitken or iqn-ils."""
    if method == "iqn-ils":
        return IQNILS(factor, reuse, filter, epsilon)
    if method == "constant":
        return ConstantRelaxation(factor)
    if method == "aitken":
        return AitkenRelaxation(factor, max_factor)
    if method == "none":
        return Relaxation()
    raise ValueError(f"given relaxation {method!r}, expected none, constant, aitken or iqn-ils")
