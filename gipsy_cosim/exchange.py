# SPDX-License-Identifier: GPL-3.0-or-later
"""In-memory exchange buffers between a structure and the DEM, owned by the coupling manager.

One :class:`InterfaceBuffer` per structure holds, in the structure's fixed global point order:

- the surface state at the start of the step (``x0``, ``v0``, ``w0``) and at its end (``x1``, ...),
  from which the DEM sub-steps get linearly interpolated positions and velocities;
- the interface load *on the structure* (``force``, ``moment``): the time average over the last
  DEM interval, which is what the structure gets at its next solve;
- the accumulator of a sub-cycled DEM interval.

All arrays are preallocated once; the hot path only copies into them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["InterfaceBuffer"]

_any, _sum = np.logical_or.reduce, np.add.reduce


@dataclass
class InterfaceBuffer:
    """Coupling data of one structure (``n`` coupling points)."""

    name: str
    n: int
    rotations: bool = False
    x0: np.ndarray = field(init=False)
    x1: np.ndarray = field(init=False)
    v0: np.ndarray = field(init=False)
    v1: np.ndarray = field(init=False)
    w0: np.ndarray = field(init=False)
    w1: np.ndarray = field(init=False)
    force: np.ndarray = field(init=False)
    moment: np.ndarray = field(init=False)
    acc_force: np.ndarray = field(init=False)
    acc_moment: np.ndarray = field(init=False)
    applied_prev: np.ndarray = field(init=False)
    work: float = 0.0

    def __post_init__(self) -> None:
        z = lambda: np.zeros((self.n, 3))  # noqa: E731
        self.x0, self.x1, self.v0, self.v1, self.w0, self.w1 = z(), z(), z(), z(), z(), z()
        self.force, self.moment, self.acc_force, self.acc_moment = z(), z(), z(), z()
        self.applied_prev = z()

    def set_start(self, x: np.ndarray, v: np.ndarray, w: np.ndarray | None = None) -> None:
        """Set the start-of-step state (also the end state, as a structure at rest)."""
        self.x0[...] = x
        self.v0[...] = v
        self.x1[...] = x
        self.v1[...] = v
        if w is not None:
            self.w0[...] = w
            self.w1[...] = w

    def set_end(self, x: np.ndarray, v: np.ndarray, w: np.ndarray | None = None) -> None:
        """Set the end-of-step state from the structure's solve."""
        self.x1[...] = x
        self.v1[...] = v
        if w is not None:
            self.w1[...] = w

    def at(self, alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and spins at the fraction ``alpha`` of the step (linear)."""
        if alpha >= 1.0:
            return self.x1, self.v1, self.w1
        b = 1.0 - alpha
        return b * self.x0 + alpha * self.x1, b * self.v0 + alpha * self.v1, b * self.w0 + alpha * self.w1

    def chord_velocity(self, dt: float) -> np.ndarray:
        """The velocity of the straight motion from x0 to x1 in ``dt`` [m/s]."""
        return (self.x1 - self.x0) / dt

    def clear_accumulator(self) -> None:
        """Start a new DEM interval."""
        self.acc_force.fill(0.0)
        self.acc_moment.fill(0.0)

    def accumulate(self, force: np.ndarray, moment: np.ndarray | None, weight: float) -> None:
        """Add a sub-step's averaged load with its weight (fraction of the step)."""
        if weight == 1.0:  # one sub-step: the load itself (1.0 * force is exact)
            self.acc_force += force
            if moment is not None:
                self.acc_moment += moment
            return
        self.acc_force += weight * force
        if moment is not None:
            self.acc_moment += weight * moment

    def commit_step(self, applied_force: np.ndarray, mean: bool = False) -> float:
        """End a step: add the work of the applied load on the surface motion, move x1 to x0.

        The work is that of the load the structure actually received: ``F . (x1 - x0)`` when it
        takes ``F`` as the mean over its step (``mean``), else with the trapezoidal rule of the
        implicit integrators (the load ramps from last step's value to this step's):
        ``(F_prev + F) / 2 . (x1 - x0)``. Moments times spins are left out (spins come only from
        friction). This is the structure side of the interface energy audit. Returns the step's work.
        """
        # ndarray.any / sum are these reductions; called as they are, without their Python wrappers
        if mean:
            dw = float(_sum(applied_force * (self.x1 - self.x0), None)) if _any(applied_force, None) else 0.0
        elif _any(self.applied_prev, None) or _any(applied_force, None):
            dw = float(_sum(0.5 * (self.applied_prev + applied_force) * (self.x1 - self.x0), None))
        else:  # no load before or now (a structure between impacts): no work, exactly
            dw = 0.0
        copy = np.copyto
        copy(self.applied_prev, applied_force)
        self.work += dw
        copy(self.x0, self.x1)
        copy(self.v0, self.v1)
        copy(self.w0, self.w1)
        return dw

    @property
    def total_force(self) -> np.ndarray:
        """Resultant of the current interface force on the structure [N]."""
        return self.force.sum(axis=0)
