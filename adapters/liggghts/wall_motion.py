# SPDX-License-Identifier: GPL-3.0-or-later
"""Rotating and wiggling walls: LIGGGHTS' ``fix move/mesh`` from validated numbers.

LIGGGHTS 3.8 moves a mesh incrementally each DEM step (``mesh_mover_*.cpp``):

- ``rotate origin P axis A period T``: by ``2 pi dt / T`` about the axis, node velocities
  ``omega x (x - P)``;
- a wiggle ``A sin(omega t)`` is written as ``viblin axis a order 1 amplitude |A| phase -pi/2
  period T``: velocity ``|A| omega cos(omega t)`` along ``a = A/|A|``, position advanced by
  ``v dt`` each step (so the position is the time integral of that velocity to O(omega dt)).
  ``viblin`` (not ``wiggle``) because its phase lets a restart continue the motion.

The clock of a move fix starts when the fix is made; a restart at ``t0`` writes the mesh at its pose
at ``t0`` and the phase shifted by ``omega t0``. :func:`pose` is the closed-form pose at ``t`` (for
the output and the domain checks), :func:`swept_bounds` the box a wall sweeps until ``t_end``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = [
    "RotateSpec",
    "WiggleSpec",
    "moves",
    "move_command",
    "engine_pose",
    "pose",
    "swept_bounds",
    "wall_motion_specs",
    "check_swept",
]


def _g(x: float) -> str:
    return repr(float(x))


def _vec(name: str, v: object) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name}: given {v!r}, expected three finite numbers")
    return (float(a[0]), float(a[1]), float(a[2]))


def _period(v: object) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0):
        raise ConfigError(f"period: given {v!r}, expected a positive finite number [s]")
    return float(v)


@dataclass(frozen=True)
class RotateSpec:
    """Rotation about ``axis`` (unit after checking) through ``point`` [m], one turn per ``period`` [s]."""

    axis: tuple[float, float, float]
    point: tuple[float, float, float]
    period: float

    def __post_init__(self) -> None:
        a = np.array(_vec("axis", self.axis))
        n = float(np.linalg.norm(a))
        if n == 0.0:
            raise ConfigError("axis: given [0, 0, 0], expected a non-zero vector")
        object.__setattr__(self, "axis", tuple(float(x) for x in a / n))
        object.__setattr__(self, "point", _vec("point", self.point))
        object.__setattr__(self, "period", _period(self.period))

    @property
    def omega(self) -> float:
        """Angular speed [rad/s]."""
        return 2 * math.pi / self.period


@dataclass(frozen=True)
class WiggleSpec:
    """Translation ``amplitude sin(2 pi t / period)`` [m]."""

    amplitude: tuple[float, float, float]
    period: float

    def __post_init__(self) -> None:
        a = _vec("amplitude", self.amplitude)
        if not any(a):
            raise ConfigError("amplitude: given [0, 0, 0], expected a non-zero vector")
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "period", _period(self.period))

    @property
    def omega(self) -> float:
        """Angular frequency [rad/s]."""
        return 2 * math.pi / self.period


def moves(w: object) -> bool:
    """Whether a wall moves (a velocity, a rotation or a wiggle)."""
    return (
        bool(any(getattr(w, "velocity", (0.0, 0.0, 0.0))))
        or getattr(w, "rotate", None) is not None
        or (getattr(w, "wiggle", None) is not None)
    )


def move_command(fix_id: str, mesh_id: str, w: object, t0: float = 0.0) -> str | None:
    """The ``fix move/mesh`` line of wall ``w`` whose motion runs from time ``t0`` [s] (None: fixed)."""
    vel = getattr(w, "velocity", (0.0, 0.0, 0.0))
    rot: RotateSpec | None = getattr(w, "rotate", None)
    wig: WiggleSpec | None = getattr(w, "wiggle", None)
    head = f"fix {fix_id} all move/mesh mesh {mesh_id}"
    if rot is not None:
        return "{} rotate origin {} {} {} axis {} {} {} period {}".format(
            head, *(_g(x) for x in rot.point), *(_g(x) for x in rot.axis), _g(rot.period)
        )
    if wig is not None:
        a = np.array(wig.amplitude)
        amp = float(np.linalg.norm(a))
        phase = -0.5 * math.pi + wig.omega * t0
        return "{} viblin axis {} {} {} order 1 amplitude {} phase {} period {}".format(
            head, *(_g(x) for x in a / amp), _g(amp), _g(phase), _g(wig.period)
        )
    if any(vel):
        return "{} linear {} {} {}".format(head, *(_g(x) for x in vel))
    return None


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def pose(tris: np.ndarray, w: object, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form ``(positions, velocities)`` at ``t`` of the points ``tris`` (..., 3) of ``w`` at t = 0."""
    x = np.asarray(tris, dtype=float)
    rot: RotateSpec | None = getattr(w, "rotate", None)
    wig: WiggleSpec | None = getattr(w, "wiggle", None)
    if rot is not None:
        a, p = np.array(rot.axis), np.array(rot.point)
        y = (x - p) @ _rotation(a, rot.omega * t).T + p
        return y, np.cross(rot.omega * a, y - p)
    if wig is not None:
        a = np.array(wig.amplitude)
        return x + a * math.sin(wig.omega * t), np.broadcast_to(
            a * wig.omega * math.cos(wig.omega * t), x.shape
        )
    v = np.array(getattr(w, "velocity", (0.0, 0.0, 0.0)), dtype=float)
    return x + v * t, np.broadcast_to(v, x.shape)


def swept_bounds(tris: np.ndarray, w: object, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` of the box every point of ``tris`` stays in over [0, t_end] (a rotation: its circles)."""
    x = np.asarray(tris, dtype=float).reshape(-1, 3)
    rot: RotateSpec | None = getattr(w, "rotate", None)
    wig: WiggleSpec | None = getattr(w, "wiggle", None)
    if rot is not None:  # each point's circle about the axis, bounded per coordinate
        a, p = np.array(rot.axis), np.array(rot.point)
        r = x - p
        c = p + np.outer(r @ a, a)  # the circles' centres
        radius = np.linalg.norm(r - np.outer(r @ a, a), axis=1)
        reach = radius[:, None] * np.sqrt(np.clip(1 - a * a, 0.0, 1.0))[None, :]
        return (c - reach).min(axis=0), (c + reach).max(axis=0)
    if wig is not None:
        a = np.abs(np.array(wig.amplitude))
        return x.min(axis=0) - a, x.max(axis=0) + a
    v = np.array(getattr(w, "velocity", (0.0, 0.0, 0.0)), dtype=float)
    ends = np.concatenate([x, x + v * t_end])
    return ends.min(axis=0), ends.max(axis=0)


def wall_motion_specs(w: object) -> dict:
    """The ``rotate``/``wiggle`` keyword arguments of a spec wall from a validated scene wall."""
    out: dict = {}
    rot, wig = getattr(w, "rotate", None), getattr(w, "wiggle", None)
    if rot is not None:
        out["rotate"] = RotateSpec(tuple(rot.axis), tuple(rot.point), rot.period)
    if wig is not None:
        out["wiggle"] = WiggleSpec(tuple(wig.amplitude), wig.period)
    return out


def check_swept(spec: object, w: object, tris: np.ndarray) -> None:
    """Refuse a rotating or wiggling mesh wall whose swept box leaves the domain (any time: a full turn)."""
    if getattr(w, "rotate", None) is None and getattr(w, "wiggle", None) is None:
        return
    lo, hi = swept_bounds(tris, w, 0.0)
    dlo, dhi = np.array(spec.domain.lo), np.array(spec.domain.hi)  # type: ignore[attr-defined]
    if np.any(lo < dlo) or np.any(hi > dhi):
        key = "rotate" if getattr(w, "rotate", None) is not None else "wiggle"
        name = getattr(w, "name", "?")
        raise ConfigError(
            f"walls.{name}.{key}: given a motion that sweeps {lo.tolist()}..{hi.tolist()}, expected a wall "
            f"that stays in the domain {dlo.tolist()}..{dhi.tolist()} (LIGGGHTS would stop: lost mesh "
            "elements)"
        )


def engine_pose(tris: np.ndarray, w: object, steps: int, dt: float) -> np.ndarray:
    """Where LIGGGHTS' move fix has put the points ``tris`` (..., 3) of wall ``w`` after ``steps`` DEM steps.

    The start pose of a restart at ``steps * dt``: a translation and a rotation in closed form (the
    engine's ``steps`` equal increments, to round-off); a wiggle as the engine's own sum of its
    velocity at the end of each step times ``dt`` (:func:`move_command`'s viblin), which differs from
    ``A sin(w t)`` by O(w dt).
    """
    x = np.asarray(tris, dtype=float)
    wig: WiggleSpec | None = getattr(w, "wiggle", None)
    if wig is None or steps == 0:
        return pose(x, w, steps * dt)[0] if steps else x.copy()
    a = np.array(wig.amplitude)
    amp = float(np.linalg.norm(a))
    total, chunk = 0.0, 1 << 20
    for k0 in range(1, steps + 1, chunk):
        k = np.arange(k0, min(k0 + chunk, steps + 1), dtype=float)
        total += float(np.sum(-amp * wig.omega * np.sin(wig.omega * (k * dt) - 0.5 * math.pi))) * dt
    return x + (a / amp) * total
