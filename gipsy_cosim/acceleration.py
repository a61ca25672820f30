# SPDX-License-Identifier: GPL-3.0-or-later
"""Relaxation of the iterated coupling's fixed point: none, constant, Aitken (after preCICE).

Within one coupling step the manager iterates the map ``x -> F(x)`` on the interface load x (the
structure solves under x, the DEM answers with F(x)). With the residual ``r_k = F(x_k) - x_k`` the
next input is ``x_k+1 = x_k + w_k r_k``. The factor w_k comes from one object per run with one
interface (:class:`Relaxation`): :meth:`~Relaxation.start` at the start of each coupling step,
:meth:`~Relaxation.next_input` after each unconverged iteration.

- **none**: w = 1 (plain fixed-point iteration);
- **constant**: w = ``factor``;
- **Aitken** (dynamic, Irons-Tuck): w_0 = ``factor``, then
  ``w_k = -w_k-1 (r_k-1 . (r_k - r_k-1)) / |r_k - r_k-1|^2``, clipped to ``[-max_factor, max_factor]``;
  an unchanged residual keeps the last factor.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Relaxation", "NoRelaxation", "ConstantRelaxation", "AitkenRelaxation", "make_relaxation"]


class Relaxation:
    """The interface of every relaxation; this base class is the plain iteration (w = 1)."""

    factor: float = 1.0  # the factor of the latest update

    def start(self) -> None:
        """Forget the previous step's iterations (called at the start of each coupling step)."""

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


def make_relaxation(method: str, factor: float, max_factor: float) -> Relaxation:
    """The relaxation named by ``coupling.relaxation.method``: none, constant or aitken."""
    if method == "constant":
        return ConstantRelaxation(factor)
    if method == "aitken":
        return AitkenRelaxation(factor, max_factor)
    if method == "none":
        return Relaxation()
    raise ValueError(f"given relaxation {method!r}, expected none, constant or aitken")
