# SPDX-License-Identifier: GPL-3.0-or-later
"""A shell's saved state in a partition-independent form, for restarts on another rank count.

:meth:`ShellStructure.save_state` holds each rank's local arrays: the integrator's snapshot
(unknowns, history, velocity, acceleration on the shell's space; the shell model keeps no state of
its own), the unknown again, and the written contact loads on the rank's owned nodes.
:func:`to_global` maps the space arrays with the beam's keys (original cell index and local dof,
:mod:`.beam_checkpoint`) and the nodal contact loads onto the global node order of the coupling
surface (input node index); :func:`from_global` fills a shell built on any number of ranks.
"""

from __future__ import annotations

from typing import Any

from gipsy_dolfinx import beam_checkpoint as bc

__all__ = ["to_global", "from_global"]


def to_global(shell: Any, state: dict[str, Any], comm: Any) -> dict[str, Any]:
    """The partition-free form of :meth:`ShellStructure.save_state` (collective)."""
    model = shell.model
    integ = state["integrator"]
    return {
        "integrator": None if integ is None else bc.to_global(model, integ, comm),
        "w": bc.gather_dofs(model.V, state["w"], comm),
        "contact": shell.coupling.gather(state["contact"]),
    }


def from_global(shell: Any, g: dict[str, Any]) -> dict[str, Any]:
    """A :meth:`ShellStructure.restore_state` snapshot for this partition from :func:`to_global`'s form."""
    model = shell.model
    return {
        "integrator": None if g["integrator"] is None else bc.from_global(model, g["integrator"]),
        "w": bc.scatter_dofs(model.V, g["w"], model.w.x.array.shape),
        "contact": shell.coupling.scatter(g["contact"]).copy(),
    }
