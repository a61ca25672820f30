# SPDX-License-Identifier: GPL-3.0-or-later
"""What a participant hands the chunked plain staggered step (:mod:`gipsy_cosim.fused`).

A structure that can take part offers ``fused_surface()`` (after ``bind``): a :class:`FusedSurface`,
or None where it cannot (several ranks, no compiled point maps). A DEM offers ``fused_dem(dt)``: a
:class:`FusedDem` for the coming chunk, or None where the coming step needs its Python advance
(a surface written by hand, inlets or outlets, moving walls, several ranks). Both describe arrays
the participant owns and keeps while bound; the manager's C loop reads and writes them directly.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["FusedSurface", "FusedDem"]


@dataclass
class FusedSurface:
    """A bound structure's step split for the C loop.

    ``prepare(dt)`` once per chunk (the step size set, the model built), then per step: the C loop
    writes the load into ``load_force`` / ``load_moment`` (``mean``: the end load of a step mean,
    ``dst = keep dst + src / gamma``, as the structure's ``take_loads``; else a copy), Python calls
    ``step()`` (the structure's own solve), and the C loop reads the state through the sparse maps:
    positions ``reference + D disp``, velocities ``D vel``, spins ``S vel`` (``D``, ``S``: CSR
    matrices of 3 n rows, each row summed from +0 in its stored order). ``arrays()`` gives the
    current ``(disp, vel)`` flat arrays (looked up again at each chunk); ``current()`` whether the
    split is still the structure's (a new binding or model makes a new one).
    """

    prepare: Callable[[float], None]
    step: Callable[[], Any]
    current: Callable[[], bool]  # whether this split is still the structure's (its binding, its model)
    arrays: Callable[[], tuple[np.ndarray, np.ndarray]]
    load_force: np.ndarray
    load_moment: np.ndarray | None
    mean: bool
    keep: float
    gamma: float
    d_ptr: np.ndarray
    d_col: np.ndarray
    d_val: np.ndarray
    s_ptr: np.ndarray
    s_col: np.ndarray
    s_val: np.ndarray
    reference: np.ndarray


@dataclass
class FusedDem:
    """A bound DEM's advance as one C function and its arguments, for the coming chunk.

    ``function(fix, steps, interpolate, end_of_step, write, box, bad, works, quiet)`` is the
    engine's one coupled advance (``int`` return, < 0: a refused target, ``bad[0]`` its slot);
    ``slot`` gives each bound surface's slot. The log state: a step of ``count`` DEM steps so far
    runs quietly when no log frame falls in it (``log_every``; ``logging``: the log is open now;
    ``quiet_ok``: a quiet run is possible); a step that would open or close the log is left to the
    engine's Python advance. ``finish(count, time, works, flags)`` gives the engine its new step
    count, time, each slot's cumulative work and the slots whose targets were taken;
    ``refused(slot)`` raises the error of a refused target. The engine may give the same object
    again, its state brought up to date (then its other fields are as they were).
    """

    function: int
    fix: int
    steps: int
    interpolate: bool
    end_of_step: bool
    box: np.ndarray
    bad: np.ndarray
    works: np.ndarray
    work: np.ndarray  # each slot's cumulative work now [J]
    slot: dict[str, int]
    log_every: int
    logging: bool
    quiet_ok: bool
    count: int
    time: float
    dt: float
    finish: Callable[[int, float, np.ndarray, np.ndarray], None]
    refused: Callable[[int], None]
    keep: tuple[Any, ...] = ()
