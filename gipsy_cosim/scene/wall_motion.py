# SPDX-License-Identifier: GPL-3.0-or-later
"""Moving walls besides a constant ``velocity``: ``rotate`` and ``wiggle`` (``dem.walls[i]``).

- ``rotate: {axis: [ax, ay, az], point: [px, py, pz], period: T}``: a rigid rotation about the
  line through ``point`` along ``axis`` (right-handed), one turn per ``T`` [s]: angular velocity
  ``2 pi / T`` [rad/s]. STL mesh walls only: a plane is LIGGGHTS' patch spanning the domain's
  cross-section, which a rotation would carry out of the domain (refused; mesh the plane instead).
- ``wiggle: {amplitude: [Ax, Ay, Az], period: T}``: a rigid translation ``A sin(2 pi t / T)`` [m]
  (velocity ``A (2 pi / T) cos(2 pi t / T)``). On a plane, ``A`` must be along its normal (the patch
  spans the domain's cross-section: sideways it would leave it).

A wall has at most one motion (``velocity``, ``rotate`` or ``wiggle``). The engine makes them
LIGGGHTS' own ``fix move/mesh`` (:mod:`gipsy_liggghts.wall_motion`) from the validated numbers.
"""

from __future__ import annotations

import math

from pydantic import field_validator

from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.motion import _Strict
from gipsy_cosim.scene.types import Duration, Vec3

__all__ = ["Rotate", "Wiggle", "wall_motions", "check_one_motion", "check_plane_motion"]


def _nonzero(v: Vec3, what: str) -> Vec3:
    if not any(v):
        raise ValueError(f"given {what} [0, 0, 0], expected a non-zero vector")
    return v


class Rotate(_Strict):
    """A rigid rotation about ``axis`` through ``point`` [m], one turn per ``period`` [s]."""

    axis: Vec3
    point: Vec3
    period: Duration

    @field_validator("axis")
    @classmethod
    def _axis(cls, v: Vec3) -> Vec3:
        v = _nonzero(v, "axis")
        n = math.sqrt(sum(c * c for c in v))
        return tuple(c / n for c in v)  # type: ignore[return-value]

    @property
    def omega(self) -> float:
        """Angular speed [rad/s]."""
        return 2 * math.pi / self.period


class Wiggle(_Strict):
    """A rigid translation ``amplitude sin(2 pi t / period)`` [m]."""

    amplitude: Vec3
    period: Duration

    @field_validator("amplitude")
    @classmethod
    def _amplitude(cls, v: Vec3) -> Vec3:
        return _nonzero(v, "amplitude")


def wall_motions(w: object) -> list[str]:
    """The motion keys a wall entry sets (``velocity`` when non-zero, ``rotate``, ``wiggle``)."""
    out = ["velocity"] if any(getattr(w, "velocity", (0.0, 0.0, 0.0))) else []
    return out + [k for k in ("rotate", "wiggle") if getattr(w, k, None) is not None]


def check_one_motion(w: object) -> None:
    """At most one motion per wall (a SceneError under the second key)."""
    keys = wall_motions(w)
    if len(keys) > 1:
        raise SceneError(keys[1], f"given {' and '.join(keys)}, expected at most one motion per wall")


def check_plane_motion(w: object) -> None:
    """A plane: one motion, no rotation, a wiggle along its normal."""
    check_one_motion(w)
    if getattr(w, "rotate", None) is not None:
        raise SceneError(
            "rotate",
            "given rotate on a plane wall, expected none: a plane spans the domain's "
            "cross-section, which a rotation would carry out of the domain (use an STL mesh wall)",
        )
    wig = getattr(w, "wiggle", None)
    if wig is not None:
        n = w.normal
        a = wig.amplitude
        along = sum(x * y for x, y in zip(a, n, strict=True))
        side = math.sqrt(max(sum(x * x for x in a) - along * along, 0.0))
        if side > 1e-12 * math.sqrt(sum(x * x for x in a)):
            raise SceneError(
                "wiggle.amplitude",
                f"given {list(a)}, expected an amplitude along the plane's normal "
                f"{list(n)} (the plane spans the domain's cross-section: sideways it would leave it)",
            )
