# SPDX-License-Identifier: GPL-3.0-or-later
"""A membrane as a coupling :class:`gipsy_cosim.protocol.Participant` (mesh name = its name).

The protocol is the shell's with ``contact_side: mid`` (:mod:`.shell_structure`): the coupling
points are the nodes of the input mesh in input order; ``surface_position`` [m] and
``surface_velocity`` [m/s] are read there, ``contact_force`` [N] is written there as consistent
nodal forces (:meth:`MembraneStructure.nodal_loads` turns forces at points of the surface into
them), and LIGGGHTS sees the 4 linear sub-triangles of each 6-node triangle. A membrane has no
rotations: it reads no angular velocity and takes no moment.

Forms, matrices and factorizations are built once, at the first ``advance``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from mpi4py import MPI

from dolfinx import fem
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.protocol import StructureNodes
from gipsy_dolfinx.integrators import GeneralizedAlpha, Newmark, Rayleigh
from gipsy_dolfinx.load_control import make_static, reported_load_factor
from gipsy_dolfinx.mean_loads import InterfaceLoads, impulse_weight, to_end_load
from gipsy_dolfinx.membrane_model import MembraneModel
from gipsy_dolfinx.membrane_spec import MembraneSpec
from gipsy_dolfinx.newton import NewtonOptions
from gipsy_dolfinx.shell_surface import CouplingSurface
from gipsy_dolfinx.work_books import booked_work

__all__ = ["MembraneStructure"]


class MembraneStructure:
    """A membrane as a coupling :class:`~gipsy_cosim.protocol.Participant` (see the module docstring)."""

    kind = "membrane"
    switch_time: float | None = None

    def __init__(
        self, spec: MembraneSpec, comm=MPI.COMM_WORLD, surface=None, interface_loads: InterfaceLoads = "end"
    ) -> None:
        if not isinstance(spec, MembraneSpec):
            raise ConfigError(f"given {type(spec).__name__}, expected a MembraneSpec")
        if interface_loads not in ("mean", "end"):
            raise ConfigError(f"given interface_loads={interface_loads!r}, expected 'mean' or 'end'")
        self.interface_loads = interface_loads
        self._mean: np.ndarray | None = None  # the written step means (owned nodes)
        self.spec = spec
        self.name = spec.name
        self.comm = comm
        self.model: MembraneModel | None = None
        self.integrator = None
        self._surface = surface
        self._initial_velocity: np.ndarray | None = None

    # ------------------------------------------------------------------ lifecycle
    def initialize(self) -> None:
        """Build the mesh, the space, the forms, the supports and the loads (collective)."""
        self.model = MembraneModel(self.spec, self.comm, surface=self._surface)
        self.coupling = CouplingSurface(self.model.nodes.input_ids, self.model.surface, self.comm)
        self._reference = self.coupling.reference_points.copy()

    def _ensure(self) -> MembraneModel:
        if self.model is None:
            raise ConfigError(
                f"membrane {self.name!r}: given a call before initialize(), expected initialize() first"
            )
        return self.model

    def _make_integrator(self, dt: float):
        spec, model = self.spec, self._ensure()
        n = spec.newton
        options = NewtonOptions(rtol=n.tolerance, etol=n.tolerance, max_it=n.max_iterations)
        kind = "linear" if spec.model == "linear" else ("modified" if n.modified else "newton")
        integ = spec.integrator
        if integ.scheme == "quasi_static":
            return make_static(model, dt, kind, options, integ.control)
        ray = Rayleigh(spec.damping.mass, spec.damping.stiffness)
        if integ.scheme == "generalized_alpha":
            return GeneralizedAlpha(
                model, dt, rho_inf=integ.rho_inf, rayleigh=ray, solver=kind, options=options
            )
        return Newmark(
            model, dt, beta=integ.beta, gamma=integ.gamma, rayleigh=ray, solver=kind, options=options
        )

    def advance(self, dt: float) -> None:
        """One step of ``dt`` (a load step of ``dt`` for the quasi-static scheme)."""
        if self.integrator is None:
            self.integrator = self._make_integrator(dt)
            if self._initial_velocity is not None and hasattr(self.integrator, "v_n"):
                self._ensure().set_nodal(self.integrator.v_n, self.coupling.scatter(self._initial_velocity))
        elif dt != self.integrator.dt:
            self.integrator.set_dt(dt)
        if self._mean is not None:
            to_end_load(self._mean, self._ensure().contact, impulse_weight(self.integrator))
        self.last_result = self.integrator.step()

    @property
    def time(self) -> float:
        """Current time (load parameter for the quasi-static scheme)."""
        return 0.0 if self.integrator is None else self.integrator.t

    # ------------------------------------------------------------------ coupling fields
    def _owned(self, f: fem.Function) -> np.ndarray:
        return f.x.array[self._ensure().nodes.owned_dofs]

    def node_values(self) -> np.ndarray:
        """(n_nodes, 3) displacement at every input node (global order, collective)."""
        return self.coupling.gather(self._owned(self._ensure().w))

    def node_velocities(self) -> np.ndarray:
        """(n_nodes, 3) velocities (zero for the quasi-static scheme or before the first step)."""
        v = getattr(self.integrator, "v_n", None)
        if v is None:
            return np.zeros((self.coupling.n_nodes, 3))
        return self.coupling.gather(self._owned(v))

    def set_initial(self, values: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Set the initial (n_nodes, 3) displacement (and velocity), before the first :meth:`advance`."""
        model = self._ensure()
        if self.integrator is not None:
            raise ConfigError("given set_initial after the first advance, expected it before")
        for name, arr in (("values", values), ("velocities", velocities)):
            if arr is not None and np.shape(arr) != (self.coupling.n_nodes, 3):
                raise ConfigError(
                    f"given {name} of shape {np.shape(arr)}, expected ({self.coupling.n_nodes}, 3)"
                )
        model.set_nodal(model.w, self.coupling.scatter(np.asarray(values, float)))
        self._initial_velocity = None if velocities is None else np.asarray(velocities, float)

    @property
    def n_points(self) -> int:
        """Number of coupling points: the nodes."""
        return self.coupling.n_nodes

    def mid_positions(self) -> np.ndarray:
        """(n_nodes, 3) current node positions [m] (collective)."""
        return self.coupling.reference_points + self.node_values()

    def read(self, mesh: str, field: str) -> np.ndarray:
        """``surface_position`` [m], ``surface_velocity`` [m/s] or ``contact_force`` [N] at the nodes."""
        self._check_mesh(mesh)
        if field == "surface_position":
            return self.mid_positions()
        if field == "surface_velocity":
            return self.node_velocities()
        if field == "contact_force":
            src = self._ensure().contact if self._mean is None else self._mean
            return self.coupling.gather(src)
        raise ConfigError(
            f"given field {field!r}, expected surface_position, surface_velocity or contact_force "
            "(a membrane has no rotations)"
        )

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Write ``contact_force`` [N], (n_nodes, 3) consistent nodal forces."""
        self._check_mesh(mesh)
        if field != "contact_force":
            raise ConfigError(
                f"given field {field!r} to write, expected contact_force (a membrane takes no moment)"
            )
        model = self._ensure()
        vals = np.asarray(values, dtype=np.float64)
        n = self.n_points
        if vals.shape != (n, 3) or not np.all(np.isfinite(vals)):
            raise ConfigError(f"given {field} of shape {vals.shape}, expected finite ({n}, 3)")
        if self.interface_loads == "mean" and self._mean is None:
            self._mean = np.zeros_like(model.contact)
        target = model.contact if self._mean is None else self._mean
        target[:] = self.coupling.scatter(vals)

    def _check_mesh(self, mesh: str) -> None:
        if mesh != self.name:
            raise ConfigError(f"given mesh {mesh!r}, expected this membrane's name {self.name!r}")

    def nodal_loads(self, points: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Consistent P2 nodal forces (n_nodes, 3) of forces at points of the current surface."""
        return self.coupling.nodal_loads(self.mid_positions(), points, forces)

    @property
    def triangles(self) -> np.ndarray:
        """(4 m, 3) linear sub-triangles of the surface (global node indices)."""
        return self.coupling.triangles

    # ------------------------------------------------------------------ energies and state
    def strain_energy(self) -> float:
        """Elastic energy relative to the prestressed reference [J]."""
        return self._ensure().strain_energy()

    def kinetic_energy(self) -> float:
        """Kinetic energy [J] (0 before the first dynamic step)."""
        v = getattr(self.integrator, "v_n", None)
        return 0.0 if v is None else self._ensure().kinetic_energy(v)

    def energy(self) -> dict[str, float]:
        """``kinetic`` and ``strain`` energy, ``external_work`` and ``dissipated`` [J] (collective).

        The work of the applied loads and of the Rayleigh damping is booked by the integrator
        (:mod:`~gipsy_dolfinx.work_books`); NaN for an integrator that does not book them.
        """
        return {"kinetic": float(self.kinetic_energy()), "strain": float(self.strain_energy()),
                **booked_work(self.integrator)}

    def nodes(self) -> StructureNodes:
        """The nodes now (collective); the reference is the undeformed mesh."""
        self._ensure()
        x = self.mid_positions()
        v = self.node_velocities()
        lam = reported_load_factor(self.integrator, self.spec.integrator.control)
        return StructureNodes(
            self._reference, x - self._reference, v, None, ("triangle", self.triangles), load_factor=lam
        )

    def partition_key(self) -> str:
        """The fingerprint, on this rank, of the structure's partition (:mod:`.partition_key`)."""
        from gipsy_dolfinx.partition_key import partition_key

        return partition_key(self._ensure().w.function_space)

    def global_state(self, state: Any) -> Any | None:
        """The partition-free form of a :meth:`save_state` snapshot (collective)."""
        from gipsy_dolfinx import shell_checkpoint

        return shell_checkpoint.to_global(self, state, self.comm)

    def local_state(self, global_state: Any) -> Any:
        """A snapshot for this partition from :meth:`global_state`'s form."""
        from gipsy_dolfinx import shell_checkpoint

        return shell_checkpoint.from_global(self, global_state)

    def save_state(self) -> Any:
        """Snapshot: the integrator's history and the written contact loads."""
        model = self._ensure()
        integ = None if self.integrator is None else self.integrator.save_state()
        return {"integrator": integ, "contact": model.contact.copy(), "w": model.w.x.array.copy()}

    def restore_state(self, state: Any) -> None:
        """Return to a :meth:`save_state` snapshot (a fresh membrane builds its integrator for it)."""
        model = self._ensure()
        model.contact[:] = state["contact"]
        snap = state["integrator"]
        if snap is not None:
            if self.integrator is None:
                self.integrator = self._make_integrator(snap.get("dt", 1.0))
            self.integrator.restore_state(snap)
        model.w.x.array[:] = state["w"]

    def finalize(self) -> None:
        """Release the PETSc objects (collective)."""
        if self.integrator is not None:
            self.integrator.solver.destroy()
            self.integrator = None
