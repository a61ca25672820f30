# SPDX-License-Identifier: GPL-3.0-or-later
"""Prescribed support motion: ``structures[i].supports[j].motion``, a time function per fixed dof.

A support that fixes a dof clamps it to zero; with ``motion`` the dof follows a function of time
instead (displacement [m] for ux uy uz, rotation angle [rad] for rx ry rz)::

    motion:
      uy: {sine: {amplitude: 0.01, frequency: 5, phase: 0, offset: 0}}   # offset + A sin(2 pi f t + phase)
      rz: {table: [[0, 0], [1, 0.5]]}                                    # linear interpolation

Rules (checked here, with the YAML path of the offending value):

- a dof with a motion must be fixed by the support (``fix``);
- the value at t = 0 is 0 (the structure starts in its reference configuration; a sine that does
  not start at 0 is shifted with ``offset``);
- a table has at least two points, strictly increasing times >= 0, finite values; before its first
  time the value is the first value, after its last time the LAST VALUE IS HELD (zero velocity);
- rotations: at most one rotation dof of a support has a motion, and the support fixes the two
  other rotation dofs. The structures update rotations multiplicatively (an incremental rotation
  vector per step): a rotation about one fixed axis with the others clamped is then exact for any
  angle (the step's increment is ``theta(t_{n+1}) - theta(t_n)`` about that axis); a combination
  of axes would depend on the order of the increments and is refused.

:class:`DofMotion` gives ``value(t)``, ``rate(t)`` and ``acceleration(t)`` (plain floats); the
structure adapters read only these.
"""

from __future__ import annotations

import bisect
import math
from typing import Any, Literal

from pydantic import model_validator

from gipsy_cosim.errors import quote
from gipsy_cosim.scene.base import Strict as _Strict  # the scene models' base (did-you-mean)
from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.types import Positive, Real

__all__ = ["Sine", "DofMotion", "MotionDof", "motion_problem", "moving_until", "ROTATIONS"]

MotionDof = Literal["ux", "uy", "uz", "rx", "ry", "rz"]
ROTATIONS = ("rx", "ry", "rz")


class Sine(_Strict):
    """``offset + amplitude sin(2 pi frequency t + phase)``: [m or rad], frequency [Hz], phase [rad]."""

    amplitude: Real
    frequency: Positive
    phase: Real = 0.0
    offset: Real = 0.0

    @model_validator(mode="after")
    def _starts_at_zero(self) -> Sine:
        v0 = self.offset + self.amplitude * math.sin(self.phase)
        if abs(v0) > 1e-12 * (abs(self.amplitude) + abs(self.offset)):
            raise SceneError(
                "offset",
                f"given offset {self.offset:g} with amplitude {self.amplitude:g} and phase {self.phase:g}: "
                f"a value {v0:g} at t = 0, expected 0 (the structure starts in its reference "
                f"configuration): offset: {-self.amplitude * math.sin(self.phase):.17g}",
            )
        return self


def _table_points(v: Any) -> list[tuple[float, float]]:
    if not isinstance(v, list | tuple) or len(v) < 2:
        raise SceneError("table", f"given {quote(v)}, expected at least two points [[t0, v0], [t1, v1], ...]")
    out = []
    for k, p in enumerate(v):
        if not isinstance(p, list | tuple) or len(p) != 2:
            raise SceneError(f"table[{k}]", f"given {quote(p)}, expected a point [t, value]")
        for c, x in zip(("time", "value"), p, strict=True):
            if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
                raise SceneError(f"table[{k}]", f"given {c} {quote(x)}, expected a finite number")
        out.append((float(p[0]), float(p[1])))
    if out[0][0] < 0:
        raise SceneError("table[0]", f"given time {out[0][0]:g}, expected a time >= 0")
    for k in range(1, len(out)):
        if not out[k][0] > out[k - 1][0]:
            raise SceneError(
                f"table[{k}]",
                f"given time {out[k][0]:g} after {out[k - 1][0]:g}, expected strictly increasing times",
            )
    return out


class DofMotion(_Strict):
    """One dof's motion: ``sine`` or ``table`` (exactly one)."""

    sine: Sine | None = None
    table: list[tuple[float, float]] | None = None

    @model_validator(mode="before")
    @classmethod
    def _check_table(cls, data: Any) -> Any:
        if isinstance(data, dict) and "table" in data:
            data = {**data, "table": _table_points(data["table"])}
        return data

    @model_validator(mode="after")
    def _one(self) -> DofMotion:
        if (self.sine is None) == (self.table is None):
            raise ValueError("given " + ("both sine and table" if self.sine else "neither sine nor table")
                             + ", expected exactly one of sine, table")
        if self.table is not None and abs(self.value(0.0)) > 0.0:
            raise SceneError(
                "table",
                f"given a value {self.value(0.0):g} at t = 0, expected 0 (the structure starts in its "
                "reference configuration)",
            )
        return self

    # -- evaluation (plain floats) --------------------------------------------------------------
    def _segment(self, t: float) -> tuple[int, float]:
        """Index k of the table segment [t_k, t_k+1] holding ``t`` (-1 before, n-1 after) and its slope."""
        tab = self.table
        assert tab is not None
        times = [p[0] for p in tab]
        k = bisect.bisect_right(times, t) - 1
        if k < 0 or k >= len(tab) - 1:
            return k, 0.0
        (t0, v0), (t1, v1) = tab[k], tab[k + 1]
        return k, (v1 - v0) / (t1 - t0)

    def value(self, t: float) -> float:
        """The prescribed displacement [m] or rotation angle [rad] at ``t`` [s]."""
        if self.sine is not None:
            s = self.sine
            return s.offset + s.amplitude * math.sin(2 * math.pi * s.frequency * t + s.phase)
        tab = self.table
        assert tab is not None
        k, slope = self._segment(t)
        if k < 0:
            return tab[0][1]
        if k >= len(tab) - 1:
            return tab[-1][1]
        return tab[k][1] + slope * (t - tab[k][0])

    def rate(self, t: float) -> float:
        """The time derivative at ``t`` (a table: the slope of the segment that starts at or before ``t``)."""
        if self.sine is not None:
            s = self.sine
            w = 2 * math.pi * s.frequency
            return s.amplitude * w * math.cos(w * t + s.phase)
        return self._segment(t)[1]

    def acceleration(self, t: float) -> float:
        """The second time derivative at ``t`` (a table: 0 between its points)."""
        if self.sine is not None:
            s = self.sine
            w = 2 * math.pi * s.frequency
            return -s.amplitude * w * w * math.sin(w * t + s.phase)
        return 0.0


def motion_problem(moving: tuple[str, ...], fixed: tuple[str, ...], fix_text: str) -> tuple[str, str] | None:
    """``(path, message)`` of the first rule a support's motion breaks (None: none).

    ``moving`` are the dofs with a motion, ``fixed`` the dofs the support fixes (``fix_text`` as
    given, for the message).
    """
    for d in moving:
        if d not in fixed:
            return (f"motion.{d}", f"given a motion of {d}, which the support does not fix "
                    f"(fix: {fix_text}), "
                    f"expected a dof among {', '.join(fixed)} (add {d} to fix)")
    rot = [d for d in moving if d in ROTATIONS]
    if len(rot) > 1:
        return ("motion", f"given motions of {', '.join(rot)}, expected at most one prescribed rotation per "
                "support (rotations update multiplicatively; a rotation about one fixed axis is exact, "
                "a combination of axes is not supported)")
    if rot:
        others = [d for d in ROTATIONS if d != rot[0] and d not in fixed]
        if others:
            return (f"motion.{rot[0]}", f"given a motion of {rot[0]} with {', '.join(others)} free (fix: "
                    f"{fix_text}), expected the support to fix the other rotations too (a prescribed "
                    "rotation "
                    "is about a fixed axis)")
    return None


def moving_until(supports: Any) -> float:
    """Until when [s] the motions of ``supports`` change (0: none; a sine: inf; a table: its last time)."""
    end = 0.0
    for s in supports:
        for m in (getattr(s, "motion", None) or {}).values():
            end = max(end, math.inf if m.sine is not None else m.table[-1][0])
    return end
