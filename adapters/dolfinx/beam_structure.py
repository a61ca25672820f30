# SPDX-License-Identifier: GPL-3.0-or-later
"""A beam as a coupling :class:`gipsy_cosim.protocol.Participant` (mesh name = the beam's name).

Coupling points are the contact-sphere centres at the spec's ``coupling_points`` (arc lengths;
default: every FE node in axis order). Fields read: ``surface_position`` [m], ``surface_velocity``
[m/s], ``surface_angular_velocity`` [rad/s]; fields written: ``contact_force`` [N] and
``contact_moment`` [N m] on the structure, (n_points, 3), applied with the element shape functions
at the points over the next :meth:`BeamStructure.advance`: as the mean over that step
(``interface_loads="mean"``, what the coupling manager writes; see :mod:`~.mean_loads`) or as the
load at its end (``"end"``, the default for direct use). Arrays are copies, in the fixed global
order, identical on every rank. ``save_state`` / ``restore_state`` snapshot everything in memory
(displacement, rotation increment, nodal and quadrature-point rotations and curvatures, velocity,
acceleration, integrator time, the written contact loads).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from mpi4py import MPI

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.protocol import NodeValues, StructureNodes
from gipsy_dolfinx.beam_bound import BoundSurface, SurfaceReader
from gipsy_dolfinx.beam_model import BeamModel
from gipsy_dolfinx.beam_output import output_rotations_and_vectors
from gipsy_dolfinx.beam_spec import BeamSpec
from gipsy_dolfinx.mean_loads import InterfaceLoads, impulse_weight, to_end_load
from gipsy_dolfinx.rotations import np_logm
from gipsy_dolfinx.work_books import booked_work

__all__ = ["BeamStructure"]

_READ = ("surface_position", "surface_velocity", "surface_angular_velocity")
_WRITE = ("contact_force", "contact_moment")


class BeamStructure:
    """The :class:`~gipsy_cosim.protocol.Structure` of one beam (see the module docstring)."""

    kind = "beam"
    switch_time: float | None = None

    def __init__(
        self,
        spec: BeamSpec,
        comm: MPI.Comm = MPI.COMM_WORLD,
        dt: float | None = None,
        interface_loads: InterfaceLoads = "end",
    ) -> None:
        if not isinstance(spec, BeamSpec):
            raise ConfigError(f"given {type(spec).__name__}, expected a BeamSpec")
        if interface_loads not in ("mean", "end"):
            raise ConfigError(f"given interface_loads={interface_loads!r}, expected 'mean' or 'end'")
        self.interface_loads = interface_loads
        self._mean: dict[str, np.ndarray] = {}  # the written step means (interface_loads "mean")
        self.spec = spec
        self.name = spec.name
        self.comm = comm
        self._dt = dt
        self.model: BeamModel | None = None
        self._reference: np.ndarray | None = None
        self._chain: np.ndarray | None = None  # the segments of nodes() (built once)
        self._probes: dict[tuple[int, ...], Any] = {}  # AxisPoints of probed nodes, built once
        self._bound: BoundSurface | None = None  # the manager's arrays (bind)
        self._reader: SurfaceReader | bool | None = None  # reads without a gather (one rank; False: several)

    def initialize(self) -> None:
        """Build the mesh, forms and integrator (collective, once).

        With a time step given, the forms are compiled and the integrator built here (engine
        set-up), not at the first read of energies or the first step.
        """
        if self.model is None:
            self.model = BeamModel(self.spec, self.comm)
            if self._dt is not None:
                self.model.set_dt(self._dt)
                self.model.initialize()
            self._reference = self.model.positions_at(self.model.contact)

    def _ensure(self) -> BeamModel:
        if self.model is None:
            raise ConfigError(
                f"beam {self.name!r}: given a call before initialize(), expected initialize() first"
            )
        return self.model

    def advance(self, dt: float) -> None:
        """Advance by ``dt`` [s] with the contact loads last written."""
        m = self._ensure()
        m.set_dt(dt)
        self._take_loads(m)
        m.step()

    def split_advance(self, dt: float) -> tuple[Callable[[], None], Callable[[], None]]:
        """:meth:`advance` as two calls, the loads taken in and the solve (``gipsy bench``'s structure alone).

        ``prepare(); solve()`` is ``advance(dt)``; the bench times only ``solve``, the call the
        chunked step (:mod:`gipsy_cosim.fused`) makes per step, so that the engine alone is the
        engine's own work and not its Python wrapper.
        """
        if type(self).advance is not BeamStructure.advance:  # a subclass's advance does more: whole
            return lambda: None, lambda: self.advance(dt)
        m = self._ensure()

        def prepare() -> None:
            m.set_dt(dt)
            self._take_loads(m)

        return prepare, m.step

    def bind(
        self,
        mesh: str,
        force: np.ndarray,
        moment: np.ndarray | None,
        x: np.ndarray,
        v: np.ndarray,
        w: np.ndarray | None,
    ) -> None:
        """Bind the coupling surface to arrays the caller owns and keeps (:mod:`~gipsy_dolfinx.beam_bound`).

        :meth:`advance_bound` takes the loads from ``force`` / ``moment`` (None: none) as
        :meth:`write` does, and puts the surface state into ``x``, ``v`` and ``w`` (None: not
        wanted) as :meth:`read` gives it; all (n_points, 3), contiguous float64.
        """
        self._check_mesh(mesh)
        self._bound = BoundSurface(self, force, moment, x, v, w)

    def advance_bound(self, dt: float) -> float:
        """:meth:`advance` with the bound loads, the surface state then in the bound arrays.

        Returns the seconds spent putting the state into the arrays (the exchange's share of the call).
        """
        b = self._bound
        if b is None:
            raise ConfigError(
                f"beam {self.name!r}: given advance_bound() before bind(), expected bind() first"
            )
        m = self._ensure()
        m.set_dt(dt)
        m.initialize()
        b.take_loads(m, self.interface_loads == "mean")
        m.step()
        return b.put_state(m)

    def fused_surface(self) -> Any:
        """The bound step split for the manager's chunked step (:mod:`~gipsy_dolfinx.beam_fused`), or None."""
        from gipsy_dolfinx.beam_fused import fused_surface

        return fused_surface(self, type(self).advance is BeamStructure.advance)

    def _take_loads(self, m: BeamModel) -> None:
        """Turn the written step means into the step's end loads (``interface_loads="mean"``)."""
        if self._mean:
            m.initialize()
            g = impulse_weight(m.integrator)
            to_end_load(self._mean["contact_force"], m.contact.force, g)
            to_end_load(self._mean["contact_moment"], m.contact.moment, g)

    def _check_mesh(self, mesh_name: str) -> None:
        if mesh_name != self.name:
            raise ConfigError(f"given mesh {mesh_name!r}, expected {self.name!r}")

    def read(self, mesh: str, field: str) -> np.ndarray:
        """A coupling field at the coupling points (n_points, 3), global order."""
        self._check_mesh(mesh)
        m = self._ensure()
        c = m.contact
        r = self._reader
        if r is None:
            r = self._reader = SurfaceReader(m) if c._serial else False
        if r and field in _READ:
            out = np.empty((c.n, 3))
            {"surface_position": r.position, "surface_velocity": r.velocity,
             "surface_angular_velocity": r.angular_velocity}[field](m, out)
            return out
        if field == "surface_position":
            return m.positions_at(c)
        if field == "surface_velocity":
            return m.velocities_at(c)
        if field == "surface_angular_velocity":
            return c.interpolate(m.velocity_function.x.array.reshape(-1, 6), slice(3, 6))
        raise ConfigError(f"given field {field!r}, expected one of {', '.join(_READ)}")

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Set ``contact_force`` [N] or ``contact_moment`` [N m], (n_points, 3), on the structure."""
        self._check_mesh(mesh)
        m = self._ensure()
        if field not in _WRITE:
            raise ConfigError(f"given field {field!r}, expected one of {', '.join(_WRITE)}")
        arr = np.asarray(values, dtype=float)
        if arr.shape != (m.contact.n, 3) or not np.all(np.isfinite(arr)):
            raise ConfigError(
                f"given {field} of shape {arr.shape}, expected finite values of shape ({m.contact.n}, 3)"
            )
        if self.interface_loads == "mean":
            if not self._mean:
                self._mean = {k: np.zeros((m.contact.n, 3)) for k in _WRITE}
            self._mean[field][:] = arr
        else:
            target = m.contact.force if field == "contact_force" else m.contact.moment
            target[:] = arr

    def energy(self) -> dict[str, float]:
        """``kinetic`` and ``strain`` energy, ``external_work`` and ``dissipated`` [J] (collective).

        The work of the applied loads and of the Rayleigh damping is booked by the integrator
        (:mod:`~gipsy_dolfinx.work_books`); NaN for an integrator that does not book them.
        """
        m = self._ensure()
        k, e = m.energies()
        return {"kinetic": float(k), "strain": float(e), **booked_work(m.integrator)}

    def nodes(self) -> StructureNodes:
        """Coupling points now (collective): reference (at initialize); displacement, velocity, rotation."""
        m = self._ensure()
        x = self.read(self.name, "surface_position")
        v = self.read(self.name, "surface_velocity")
        assert self._reference is not None
        n = len(x)
        cells = self._chain
        if cells is None or len(cells) != max(n - 1, 0):
            cells = self._chain = np.column_stack([np.arange(n - 1), np.arange(1, n)])
        rot, psi = output_rotations_and_vectors(m, m.contact)
        return StructureNodes(self._reference, x - self._reference, v, rot, ("line", cells),
                              rotation_vector=psi,
                              load_factor=None if m.integrator is None else m.integrator.load_factor)

    def probe(self, index: np.ndarray) -> NodeValues:
        """Displacement, velocity and rotation vector at the output nodes ``index`` only (collective)."""
        m = self._ensure()
        key = tuple(int(i) for i in np.asarray(index).ravel())
        pts = self._probes.get(key)
        if pts is None:
            pts = self._probes[key] = m.points(m.contact.s[list(key)])
        assert self._reference is not None
        x = m.positions_at(pts)
        return NodeValues(x - self._reference[list(key)], m.velocities_at(pts), np_logm(m.rotations_at(pts)))

    def partition_key(self) -> str:
        """The fingerprint, on this rank, of the structure's partition (:mod:`.partition_key`)."""
        from gipsy_dolfinx.partition_key import partition_key

        return partition_key(self._ensure().w.function_space)

    def global_state(self, state: Any) -> Any | None:
        """The partition-free form of a :meth:`save_state` snapshot (collective)."""
        from gipsy_dolfinx import beam_checkpoint

        return beam_checkpoint.to_global(self._ensure(), state, self.comm)

    def local_state(self, global_state: Any) -> Any:
        """A snapshot for this partition from :meth:`global_state`'s form."""
        from gipsy_dolfinx import beam_checkpoint

        return beam_checkpoint.from_global(self._ensure(), global_state)

    def save_state(self) -> Any:
        """The complete state, in memory."""
        m = self._ensure()
        m.initialize()
        return m.integrator.save_state()

    def restore_state(self, state: Any) -> None:
        """Return to :meth:`save_state`."""
        m = self._ensure()
        m.initialize()
        m.integrator.restore_state(state)

    def finalize(self) -> None:
        """Free the solver's PETSc objects (collective)."""
        if self.model is not None:
            self.model.finalize()
