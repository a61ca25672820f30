# SPDX-License-Identifier: GPL-3.0-or-later
"""LIGGGHTS as a coupling participant (implements :class:`gipsy_cosim.protocol.Participant`).

Work in progress: the public interface below is the contract; see the module's tests.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gipsy_cosim.adapters.liggghts.spec import LiggghtsSpec

__all__ = ["LiggghtsEngine", "ParticleState", "EngineState"]


class ParticleState:
    """Per-particle arrays in id order (copies): ids, position, velocity, spin, radius, mass."""


class EngineState:
    """An in-memory snapshot returned by :meth:`LiggghtsEngine.save_state`."""


class LiggghtsEngine:
    """The DEM engine of a co-simulation.

    Args:
        spec: the validated run description.
        comm: an mpi4py communicator (default ``MPI.COMM_WORLD``); every call is collective on it.

    Coupling meshes are surface names: for a beam, ``surface_position`` (count, 3) [m],
    ``surface_velocity`` (count, 3) [m/s] and ``surface_angular_velocity`` (count, 3) [rad/s] of
    the sphere centres are written; for a shell, ``surface_position``/``surface_velocity`` of the
    nodes (n, 3). ``contact_force``/``contact_moment`` (n, 3) [N, N m] read after ``advance(dt)``
    are the time averages over that advance of the loads ON THE STRUCTURE (impulse / dt). Shell
    loads are consistent nodal forces (linear shape functions of each contact's triangle at the
    contact point); shell contact moments are zero (forces act on the surface).
    """

    name = "liggghts"

    def __init__(self, spec: LiggghtsSpec, comm: Any = None) -> None:
        self.spec = spec
        self.comm = comm

    def initialize(self) -> None:
        """Open LIGGGHTS, build the box, materials, particles, walls and surfaces; check dt."""
        raise NotImplementedError

    def advance(self, dt: float) -> None:
        """Run round(dt / spec.dt) DEM steps (dt must be an integer multiple of spec.dt)."""
        raise NotImplementedError

    def read(self, mesh: str, field: str) -> np.ndarray:
        """Return a copy of a coupling field (see the class docstring)."""
        raise NotImplementedError

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Set a coupling field for the next :meth:`advance`."""
        raise NotImplementedError

    def particles(self) -> ParticleState:
        """Return the particles' state in id order (collective; copies on every rank)."""
        raise NotImplementedError

    def energy(self) -> dict[str, float]:
        """Return kinetic energies and the work of contact forces on each structure [J]."""
        raise NotImplementedError

    def save_state(self) -> EngineState:
        """Return an in-memory snapshot."""
        raise NotImplementedError

    def restore_state(self, state: EngineState) -> None:
        """Return to a snapshot."""
        raise NotImplementedError

    def finalize(self) -> None:
        """Close LIGGGHTS. Collective."""
        raise NotImplementedError
