# SPDX-License-Identifier: GPL-3.0-or-later
"""Nothing to couple: the DEM advances in long runs between the run's events.

A scene without structures (and without structure contact) has nothing to exchange at a coupling
step; stepping it one coupling step at a time only adds a ``run`` call and the manager's per-step
work to every step (1.5x a plain LIGGGHTS script of the same input for 4000 grains). Nor has a
stretch in which every structure sleeps and no particle can reach one for k steps (the multirate
reach test, :meth:`~gipsy_cosim.coupling.StaggeredCoupling.asleep_for`): it is one macro-step that
solves no structure. So :class:`~gipsy_cosim.run.Simulation` then advances the DEM by one ``run``
of many steps, ending at every event of the run:

* output frames (and the last step), checkpoints, the step of an injected fault (a test hook);
* the run monitor's particle checks: each long run ends on a multiple of the monitor's interval,
  so the checks run at every long run's end (instead of every ``every`` steps: a blow-up is seen
  at most one long run late, and the frames written before it are all good);
* the stop flag: one call per long run; a long run is at most about :data:`WALL` seconds long
  (its length is set from rank 0's wall time per step, broadcast), so a signal is answered within
  about that time.

Per-step results: the per-step history then holds ``/history/time``, ``/history/step`` and the
sleeping structures' contact force, zero (nothing touched them), which need no engine data; their
rows for the steps inside a long run are written in bulk (the values of step-by-step stepping).
Probes need the particles at every step, which LIGGGHTS cannot give in bulk afterwards (no
per-step record of the atoms short of a dump file per step), so a scene with probes keeps per-step
stepping; so does a scene whose energy audit books a structure's load work per step, and one with
inlets or outlets (their batches and removals are per coupling step).

Results: the DEM takes the same steps; one ``run N pre no`` instead of N ``run 1 pre no``. In the
tests (the pile with friction, case 6.1's first 50 steps) every dataset of results.h5 is bit for
bit that of per-step stepping (tests/coupling/test_free_run.py).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["FreeRun", "WALL", "MAX_STEPS"]

WALL = 1.0  # [s] wall time of one long run, about (the stop flag's answer time)
MAX_STEPS = 100_000  # and at most this many coupling steps


class FreeRun:
    """Decides whether, and how far, a simulation may advance in one long run."""

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        self.per_step = 0.0  # rank 0's wall time per coupling step in long runs [s]
        self.runs = 0  # long runs taken
        self.steps = 0  # coupling steps they covered

    def possible(self) -> bool:
        """Nothing to couple and no per-step result that needs the engines (see the module docstring)."""
        sim = self.sim
        c = sim.coupling
        if c.links and c.opt.multirate > 1:
            return False  # multirate takes its own macro-steps (its counts stay its own)
        if sim.dem is not None and getattr(getattr(sim.dem, "flows", None), "active", False):
            return False  # inlets insert and outlets remove per coupling step (gipsy_liggghts.inlets)
        return sim.dem is not None and c.contact is None and not sim.probes and not sim.audit.load_work

    def limit(self, i: int, n: int, every: int, checkpoint_every: int, fault: Any) -> int:
        """Most coupling steps a long run from step i may take (1: step as usual)."""
        ends = [n, -(-i // every) * every]  # the end, the next frame
        if checkpoint_every > 0:
            ends.append(-(-i // checkpoint_every) * checkpoint_every)
        if fault is not None and i <= fault[1]:
            ends.append(max(i, fault[1] - 1))
        last = min(ends)
        cap = MAX_STEPS if self.per_step <= 0.0 else max(1, min(MAX_STEPS, int(WALL / self.per_step)))
        comm = self.sim.comm
        if comm is not None and comm.size > 1:
            cap = comm.bcast(cap, root=0)  # every rank runs the same steps
        if last - i + 1 > cap:  # cut by the wall time: end on one of the monitor's checks
            last = i + cap - 1
            mon = int(getattr(self.sim.monitor, "every", 1) or 1)
            last = max(i, last - last % mon)
        k = last - i + 1
        if k > 1 and self.sim.coupling.links:  # every structure asleep and out of reach for k steps?
            k = self.sim.coupling.asleep_for(k)
        return k

    def advance(self, k: int) -> None:
        """One long run of k coupling steps, and the per-step history rows inside it."""
        sim = self.sim
        c = sim.coupling
        first = c.step_index
        t0 = time.perf_counter()
        c.free_steps(k)
        self.per_step = (time.perf_counter() - t0) / k
        self.runs += 1
        self.steps += k
        zero = {f"history/{lk.name}/contact_force": np.zeros(3) for lk in c.links}  # nothing touched them
        with sim.timers("output"):
            for j in range(first + 1, first + k):  # the rows of the steps inside (the last: _record_step)
                sim.writer.step(j * c.dt, j, zero)
