# SPDX-License-Identifier: GPL-3.0-or-later
"""The structure stage of a coupling step through arrays the manager owns: one call per structure.

A structure participant that can bind its coupling surface to caller-owned arrays (``bind``,
``advance_bound``: the beam, :mod:`gipsy_dolfinx.beam_bound`) gets, once, a load array the manager
keeps here, the buffer's moment array (what the manager writes as ``contact_moment``) and the
buffer's end-of-step arrays ``x1``, ``v1``, ``w1``, into which the structure puts its new surface
state. Each coupling step is then one call per structure instead of ``write`` x 1-2, ``advance``
and ``read`` x 2-3 (each a validated copy), with the same arithmetic.

Timing: the call is charged to the ``structure`` stage, less the seconds the structure reports for
putting its state into the arrays, which go to ``exchange`` (the structure alone, in ``gipsy
bench``, is timed on its ``advance`` with the loads written before, so the stages still compare).
"""

from __future__ import annotations

from typing import Any

import numpy as np

StaggeredCoupling = Any  # gipsy_cosim.coupling.StaggeredCoupling, which imports this module
StructureLink = Any

__all__ = ["BoundStructures", "can_bind_structure"]


def can_bind_structure(p: Any) -> bool:
    """Whether the structure participant ``p`` offers the bound exchange."""
    return callable(getattr(p, "bind", None)) and callable(getattr(p, "advance_bound", None))


class BoundStructures:
    """The manager's arrays bound to the structures that can bind, by link name."""

    def __init__(self, coupling: StaggeredCoupling) -> None:
        self.buffers = dict(coupling.buffers)  # the buffers bound (new buffers: a new binding)
        self.participants = {lk.name: lk.participant for lk in coupling.links}
        self.force: dict[str, np.ndarray] = {}
        for link in coupling.links:
            p = link.participant
            if not can_bind_structure(p):
                continue
            buf = coupling.buffers[link.name]
            f = self.force[link.name] = np.zeros((buf.n, 3))
            rot = link.rotations
            p.bind(link.name, f, buf.moment if rot else None, buf.x1, buf.v1, buf.w1 if rot else None)

    def current(self, coupling: StaggeredCoupling) -> bool:
        """Whether the binding is of this coupling's buffers and participants."""
        theirs = coupling.buffers
        if len(self.buffers) != len(theirs):
            return False
        mine, parts = self.buffers, self.participants
        for lk in coupling.links:
            name = lk.name
            if theirs[name] is not mine.get(name) or lk.participant is not parts.get(name):
                return False
        return True

    def solve(self, coupling: StaggeredCoupling, link: StructureLink, force: np.ndarray, dt: float) -> bool:
        """Solve ``link``'s structure under ``force`` through its bound arrays; False if it has none."""
        f = self.force.get(link.name)
        if f is None:
            return False
        np.copyto(f, force)
        t = coupling.timers
        with t("structure"):
            spent = link.participant.advance_bound(dt)
        t.move("structure", "exchange", float(spent))
        return True
