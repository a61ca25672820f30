# SPDX-License-Identifier: GPL-3.0-or-later
"""Stage timers: wall time spent in each stage of a coupled run.

Stages: ``structure`` (structure solves), ``dem`` (DEM advances), ``exchange`` (reading and writing
coupling fields), ``output`` (results and ParaView files) and ``coupling`` (the manager's own work:
interpolation, relaxation, convergence checks, save/restore bookkeeping). ``setup`` covers engine
construction. Use as ``with timers("dem"): ...``; the timers nest: an inner stage's time is not
counted again in the outer one.
"""

from __future__ import annotations

import time

__all__ = ["StageTimers", "STAGES"]

STAGES = ("setup", "structure", "dem", "exchange", "output", "coupling")

_clock = time.perf_counter


class _Stage:
    """The context manager of one stage, made once per stage and reused (no per-use objects).

    Re-entrant: a stage nested in itself keeps one start per open use on the timers' stack.
    """

    __slots__ = ("name", "timers", "_stack", "_seconds", "_calls")

    def __init__(self, timers: StageTimers, name: str) -> None:
        self.timers = timers
        self.name = name
        # the timers' own containers, held here (they live as long as the timers)
        self._stack, self._seconds, self._calls = timers._stack, timers.seconds, timers.calls

    def __enter__(self) -> None:
        self._stack.append([_clock(), 0.0])

    def __exit__(self, *exc: object) -> None:
        stack = self._stack
        start, inner = stack.pop()
        total = _clock() - start
        name = self.name
        self._seconds[name] += total - inner
        self._calls[name] += 1
        if stack:
            stack[-1][1] += total


class StageTimers:
    """Accumulates exclusive wall time per stage."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        self.calls: dict[str, int] = dict.fromkeys(STAGES, 0)
        self._stack: list[list[float]] = []  # [start, time spent in children]
        self._stages: dict[str, _Stage] = {}

    def __call__(self, stage: str) -> _Stage:
        """Time a block as ``stage`` (exclusive of nested stages): ``with timers(stage): ...``."""
        ctx = self._stages.get(stage)
        if ctx is None:
            if stage not in self.seconds:
                self.seconds[stage] = 0.0
                self.calls[stage] = 0
            ctx = self._stages[stage] = _Stage(self, stage)
        return ctx

    def move(self, src: str, dst: str, seconds: float) -> None:
        """Charge ``seconds`` timed as ``src`` to ``dst`` instead (a call that did both's work)."""
        sec = self.seconds
        if dst not in sec:
            self(dst)  # a new stage
        sec[src] -= seconds
        sec[dst] += seconds
        self.calls[dst] += 1

    @property
    def total(self) -> float:
        """Sum of all stages [s]."""
        return sum(self.seconds.values())

    def summary(self, wall: float | None = None) -> str:
        """A table of the stages, their share and call counts."""
        wall = self.total if wall is None else wall
        lines = [f"{'stage':<12}{'time [s]':>12}{'share':>9}{'calls':>10}"]
        for stage, sec in self.seconds.items():
            share = 100.0 * sec / wall if wall > 0 else 0.0
            lines.append(f"{stage:<12}{sec:>12.4f}{share:>8.1f}%{self.calls[stage]:>10d}")
        other = wall - self.total
        if wall > self.total:
            lines.append(f"{'other':<12}{other:>12.4f}{100.0 * other / wall:>8.1f}%")
        lines.append(f"{'wall':<12}{wall:>12.4f}")
        engines = self.seconds["structure"] + self.seconds["dem"]
        if engines > 0:
            over = self.seconds["exchange"] + self.seconds["coupling"]
            share = 100.0 * over / engines
            lines.append(f"coupling overhead (exchange + coupling) = {share:.1f} % of engine time")
        return "\n".join(lines)

    def as_dict(self) -> dict[str, float]:
        """Seconds per stage."""
        return dict(self.seconds)
