# SPDX-License-Identifier: GPL-3.0-or-later
"""The DEM stage of a coupling step through arrays the manager owns (no per-step Python copies).

A DEM participant that can bind its coupling surfaces to caller-owned arrays (``bind``,
``advance_bound``: LIGGGHTS' adapter, :mod:`gipsy_liggghts.bound`) gets, once, the addresses of
each structure's end-of-step positions and spins (the exchange buffer's ``x1``, ``w1``), of a
chord-velocity array and of two load arrays the manager keeps here. Each coupling step is then one
engine call: the engine reads the targets from those arrays, runs its steps and writes the mean
loads into them; the manager adds them into the buffers' accumulators as before. This replaces
three ``write`` and two ``read`` calls per structure and step (each a validated copy) with one call
for all structures, with the same arithmetic: results are bitwise those of the separate calls.

It is used when the DEM step is one advance per coupling step (a DEM that interpolates surfaces
itself, or one sub-step) and the participant offers it; otherwise the manager writes and reads.

Measured (``gipsy bench cases/rod_impact/case.yaml``, 5000 steps, medians of 3 alternating with the
write/read code, load 3.4-6.7 on 2 cores): DEM stage 0.316 -> 0.194 ms per step, exchange stage
0.326 -> 0.180 (what remains is the structure's own reads and writes), (exchange + manager) /
engines 20.8 % -> 17.0 %; benchmarks/bench_bound_exchange.py: the DEM side of a coupling step
costs 2.6-2.7x the DEM alone in CPU with write/read, 0.62x with the one bound call.
"""

from __future__ import annotations

from typing import Any

import numpy as np

# the coupling (gipsy_cosim.coupling.StaggeredCoupling) and its links are typed Any here: that
# module imports this one
StaggeredCoupling = Any
StructureLink = Any

__all__ = ["BoundDem", "can_bind"]


def can_bind(dem: Any) -> bool:
    """Whether ``dem`` offers the bound exchange."""
    return callable(getattr(dem, "bind", None)) and callable(getattr(dem, "advance_bound", None))


class BoundDem:
    """The manager's arrays bound to one DEM participant, in link order."""

    def __init__(self, coupling: StaggeredCoupling) -> None:
        dem = coupling.dem
        self.dem = dem
        self.buffers = dict(coupling.buffers)  # the buffers bound (a new set means a new binding)
        self.vel: dict[str, np.ndarray] = {}
        self.force: dict[str, np.ndarray] = {}
        self.moment: dict[str, np.ndarray | None] = {}
        self.write = np.zeros(len(coupling.links), dtype=np.intc)
        self.slot = {link.name: i for i, link in enumerate(coupling.links)}
        if callable(getattr(dem, "unbind", None)):
            dem.unbind()  # an earlier binding (other buffers) is dropped first
        for link in coupling.links:
            buf = coupling.buffers[link.name]
            n = buf.n
            self.vel[link.name] = np.zeros((n, 3))
            self.force[link.name] = np.zeros((n, 3))
            self.moment[link.name] = np.zeros((n, 3)) if link.rotations else None
            dem.bind(
                link.name,
                buf.x1,
                self.vel[link.name],
                buf.w1 if link.rotations else None,
                self.force[link.name],
                self.moment[link.name],
            )
        # per link, looked up once: (x1, x0, chord velocity, slot) by name, (buffer, force, moment) in order
        self._chord = {
            lk.name: (coupling.buffers[lk.name].x1, coupling.buffers[lk.name].x0, self.vel[lk.name],
                      self.slot[lk.name])
            for lk in coupling.links
        }
        self._loads = [
            (coupling.buffers[lk.name], self.force[lk.name], self.moment[lk.name] if lk.rotations else None)
            for lk in coupling.links
        ]

    def current(self, coupling: StaggeredCoupling) -> bool:
        """Whether the binding is of this coupling's DEM and buffers."""
        if self.dem is not coupling.dem or len(self.buffers) != len(coupling.buffers):
            return False
        theirs = coupling.buffers
        for name, buf in self.buffers.items():
            if theirs.get(name) is not buf:
                return False
        return True

    def advance(self, coupling: StaggeredCoupling, active: list[StructureLink], h: float, k: int) -> None:
        """The DEM stage of one coupling step (or of a multirate macro-step of k steps).

        Called inside the step's ``coupling`` timer (the manager's share: the chord velocities,
        the loads into the accumulators); the engine call is a ``dem`` block inside it.
        """
        write = self.write
        write.fill(0)
        span = coupling.dt * k
        chord = self._chord
        for link in active:  # the chord velocity (x1 - x0) / (k H), as the separate writes give it
            x1, x0, vel, slot = chord[link.name]
            np.subtract(x1, x0, out=vel)
            np.divide(vel, span, out=vel)
            write[slot] = 1
        with coupling.timers("dem"):
            self.dem.advance_bound(h, write)
        if coupling.sign != 1.0:
            sign = coupling.sign
            for buf, f, mo in self._loads:
                buf.clear_accumulator()
                buf.accumulate(sign * f, None if mo is None else sign * mo, 1.0)
            return
        add = np.add
        for buf, f, mo in self._loads:
            # the accumulator cleared and the load added (1.0 * f is f): 0.0 + f, in one operation
            add(f, 0.0, out=buf.acc_force)
            if mo is not None:
                add(mo, 0.0, out=buf.acc_moment)
            else:
                buf.acc_moment.fill(0.0)
