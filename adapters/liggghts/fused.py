# SPDX-License-Identifier: GPL-3.0-or-later
"""The bound coupled advance handed to the manager's chunked step (:mod:`gipsy_cosim.fused`).

:func:`fused_dem` describes what :meth:`LiggghtsEngine.advance_bound
<gipsy_liggghts.engine.LiggghtsEngine.advance_bound>` does per coupling step when nothing but the
helper call is due: the helper's ``gh_coupled_advance`` (its address), its arguments, and the log
state that decides each step's quiet run. The manager's C loop calls it once per coupling step and
hands back, at the chunk's end, the new step count, time and works (:meth:`finish`), which the
Python advance would have set step by step (the same sums in the same order).

Not offered (the Python advance then runs the step) on several ranks, with inlets or outlets,
moving walls, or a surface written through ``write`` since the last advance.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np

from gipsy_cosim.fused_parts import FusedDem

__all__ = ["fused_dem"]


def fused_dem(engine: Any, dt: float) -> FusedDem | None:
    """The engine's coupled advance for a chunk of coupling steps of ``dt``, or None (see the module).

    Made once per binding and step size and kept on the engine; each call brings its state (step
    count, time, log, works) up to date.
    """
    b = engine._bound
    lmp = engine.lmp
    if (
        lmp is None
        or b is None
        or engine.comm.Get_size() != 1
        or engine.flows.active
        or engine._moving
        or len(b.names) != len(engine.surfaces)
        or any(s.dirty for s in engine.surfaces.values())
    ):
        return None
    plan = getattr(engine, "_fused_plan", None)
    if plan is None or plan.keep[0] is not b or plan.keep[1] != dt or plan.works is not b.works:
        plan = engine._fused_plan = _plan(engine, b, lmp, dt)
    plan.logging = bool(engine._logging)
    plan.quiet_ok = lmp.may_run_quietly()
    plan.count = int(engine.steps)
    plan.time = float(engine.time)
    for i, slot in enumerate(b.slots):
        plan.work[i] = slot[0].work
    return plan


def _plan(engine: Any, b: Any, lmp: Any, dt: float) -> FusedDem:
    from gipsy_liggghts.spec import LoadAverage

    def finish(count: int, time: float, works: np.ndarray, flags: np.ndarray) -> None:
        engine.steps = count
        engine.time = time
        pairs = zip(b.slots, flags.tolist(), works.tolist(), strict=True)
        for (s, x, v, w, force, moment), flag, work in pairs:
            if flag:
                s.x, s.v = x, v
                if w is not None:
                    s.omega = w
                s.dirty = False
            s.force = force
            if moment is not None:
                s.moment = moment
            s.work = work

    return FusedDem(
        function=int(ctypes.cast(lmp.helper.gh_coupled_advance, ctypes.c_void_p).value),
        fix=int(lmp.fix),
        steps=engine._advance_steps(dt),
        interpolate=bool(engine.spec.interpolate),
        end_of_step=engine.spec.load_average is LoadAverage.END_OF_STEP,
        box=b.box,
        bad=b.bad,
        works=b.works,
        work=np.zeros(len(b.slots)),
        slot={name: i for i, name in enumerate(b.names)},
        log_every=int(engine.spec.log_every),
        logging=bool(engine._logging),
        quiet_ok=False,
        count=0,
        time=0.0,
        dt=float(engine.spec.dt),
        finish=finish,
        refused=b.refused,
        keep=(b, dt),
    )
