# SPDX-License-Identifier: GPL-3.0-or-later
"""Prescribed support motion in the structural models: Dirichlet values that follow time functions.

The Dirichlet conditions and their value Constants are built once (by the model); each time step
:meth:`PrescribedMotion.set` writes one float per moving dof of a support into its Constant
before the Newton solve (no per-node work). What is prescribed is the unknown at ``t_{n+1}``:

- translations: the total displacement ``u(t_{n+1})``;
- rotations of the linear models: the total (small) rotation ``theta(t_{n+1})``;
- rotations of the nonlinear models, whose unknown is the incremental rotation vector of the step
  (``Q_{n+1} = exp(psi) Q_n``): the increment ``theta(t_{n+1}) - theta(t_n)`` about the support's
  one moving axis. The scene allows one moving rotation per support with the two others fixed
  (:func:`gipsy_cosim.scene.motion.motion_problem`), so ``Q_n = exp(theta(t_n) e)`` at the support
  and the update is exact for any angle.

Velocity and acceleration of the constrained dofs follow from the integrator's Newmark update of
the prescribed values (``a_{n+1} = (u_{n+1} - u_n)/(beta dt^2) - v_n/(beta dt) - (1/(2 beta) - 1) a_n``),
as for every other dof. :meth:`PrescribedMotion.start` sets their initial velocity and
acceleration to the exact derivatives at the start time: a wrong initial velocity would persist
(average acceleration: the error changes sign each step, it does not decay). The rest of the
structure starts from the state given (at rest).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene.motion import motion_problem

__all__ = ["TimeFunction", "MovingDof", "PrescribedMotion", "check_motion", "refuse_auto_motion"]

_DOFS = ("ux", "uy", "uz", "rx", "ry", "rz")


class TimeFunction(Protocol):
    """A scalar function of time and its first two derivatives (a scene's ``DofMotion``)."""

    def value(self, t: float) -> float:
        """The value at ``t``."""

    def rate(self, t: float) -> float:
        """The first derivative at ``t``."""

    def acceleration(self, t: float) -> float:
        """The second derivative at ``t``."""


@dataclass
class MovingDof:
    """One moving component of one support: its value Constant, its local dofs, its function."""

    constant: Any  # a dolfinx fem.Constant (scalar), the value of the support's DirichletBC
    dofs: np.ndarray  # local indices (ghosts included) into the model's unknown array
    function: TimeFunction
    rotation: bool


class PrescribedMotion:
    """The moving dofs of a model's supports (see the module docstring).

    Args:
        moving: the :class:`MovingDof` entries (may be empty).
        incremental: the model's rotation unknown is a per-step increment (nonlinear models).
    """

    def __init__(self, moving: list[MovingDof], incremental: bool) -> None:
        self.moving = list(moving)
        self.incremental = bool(incremental)

    def __bool__(self) -> bool:
        return bool(self.moving)

    def set(self, t: float, t_n: float) -> None:
        """Write the values of step ``t_n -> t`` (the increment of a nonlinear rotation since ``t_n``)."""
        for m in self.moving:
            f = m.function
            value = f.value(t)
            if m.rotation and self.incremental:
                value -= f.value(t_n)
            m.constant.value = value

    def extrapolates(self, t: float, h: float, h_prev: float) -> bool:
        """Whether every motion's step ``t -> t + h`` is within 25 % of the last one scaled by ``h/h_prev``.

        A static integrator predicts a step by extrapolating the last one; where a motion stops or
        turns sharply (a table's corner, its end) that prediction is wrong at the supports, and a
        large prescribed rotation then fails Newton: it starts from the last state instead. A
        smooth motion (a sine in steps well below its period) keeps the prediction.
        """
        for m in self.moving:
            f = m.function
            new, old = f.value(t + h) - f.value(t), (f.value(t) - f.value(t - h_prev)) * (h / h_prev)
            if abs(new - old) > 0.25 * max(abs(new), abs(old)):
                return False
        return True

    def start(self, v: Any, a: Any, t0: float) -> None:
        """The exact velocity and acceleration at ``t0`` into the moving entries of ``v``, ``a``."""
        for m in self.moving:
            v.x.array[m.dofs] = m.function.rate(t0)
            a.x.array[m.dofs] = m.function.acceleration(t0)


def refuse_auto_motion(structure: Any, support: Any, where: str) -> None:
    """Refuse a support motion on a ``model: auto`` structure.

    Its switch from the linear to the nonlinear model does not carry a motion's rotation increments.
    """
    if support.motion and structure.model == "auto":
        raise ConfigError("given a prescribed motion with model: auto, expected model: nonlinear or linear "
                          "(the switch between the models does not carry a prescribed motion)",
                          f"{where}.motion")


def check_motion(
    motion: Any, fix: tuple[str, ...], values: tuple[float, ...], p: str
) -> tuple[tuple[str, Any], ...]:
    """A support's ``motion`` pairs, checked: known dofs, fixed, one rotation axis, no other value."""
    pairs = tuple((str(d), f) for d, f in (motion.items() if isinstance(motion, dict) else motion))
    for d, f in pairs:
        methods = ("value", "rate", "acceleration")
        if d not in _DOFS or not all(callable(getattr(f, k, None)) for k in methods):
            raise ConfigError(f"given motion {d!r}: {f!r}, expected a dof name and a time function",
                              f"{p}.motion")
        if values[_DOFS.index(d)] != 0.0:
            raise ConfigError(f"given a motion and a displacement/rotation of {d}, expected one of them",
                              f"{p}.motion.{d}")
    bad = motion_problem(tuple(d for d, _ in pairs), tuple(fix), "[" + ", ".join(fix) + "]")
    if bad is not None:
        raise ConfigError(bad[1], f"{p}.{bad[0]}")
    return pairs
