"""The coupling lifecycle every engine adapter implements (after preCICE's ``Participant``).

The coupling manager only talks to engines through this protocol. Coupling data are numpy arrays
exchanged through named fields; arrays are always copies in a fixed, global order (the same on
every MPI rank), never views into engine memory, which LIGGGHTS reorders at each neighbour rebuild.

Data are addressed as (mesh, field), as in preCICE: the mesh is the name of a structure.
Field names and units (SI):

- ``surface_position`` (n, 3): coupling points of a structure's contact surface [m];
- ``surface_velocity`` (n, 3): their velocities [m/s];
- ``surface_angular_velocity`` (n, 3): their spins (beams) [rad/s];
- ``contact_force`` (n, 3): force *on the structure* at each coupling point [N];
- ``contact_moment`` (n, 3): moment on the structure at each coupling point [N m].

Forces read from a DEM engine after ``advance(dt)`` are averaged over that interval
(impulse / dt), so that momentum passes the interface exactly. For a beam the coupling points
are the centres of its contact spheres (points on the axis); for
a shell they are the nodes of its contact triangulation, and the forces are consistent nodal
forces. All calls are collective: every rank calls them in the same order.
"""
from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Participant", "FIELDS"]

FIELDS = (
    "surface_position",
    "surface_velocity",
    "surface_angular_velocity",
    "contact_force",
    "contact_moment",
)


@runtime_checkable
class Participant(Protocol):
    """One engine in the co-simulation."""

    name: str

    def initialize(self) -> None:
        """Build everything that lives for the whole run (forms, solvers, LIGGGHTS setup)."""

    def advance(self, dt: float) -> None:
        """Advance the engine's state by ``dt`` seconds (a DEM engine sub-cycles inside)."""

    def read(self, mesh: str, field: str) -> np.ndarray:
        """Return a copy of a coupling field on a coupling mesh (see the module docstring).

        ``mesh`` is the structure's name: a DEM engine holds one contact surface per structure,
        a structure engine holds its own surface under its own name.
        """

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Set a coupling field on a coupling mesh for the next :meth:`advance`."""

    def save_state(self) -> Any:
        """Return an in-memory snapshot of the complete state (for iterated coupling)."""

    def restore_state(self, state: Any) -> None:
        """Return to a snapshot taken by :meth:`save_state`."""

    def finalize(self) -> None:
        """Release engine resources. Collective."""
