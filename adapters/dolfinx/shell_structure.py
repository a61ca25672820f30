# SPDX-License-Identifier: GPL-3.0-or-later
"""A shell as a coupling :class:`gipsy_cosim.protocol.Participant` (mesh name = the shell's name).

:class:`ShellStructure` implements :class:`gipsy_cosim.protocol.Participant` with ``mesh`` = the
shell's name: ``surface_position``, ``surface_velocity`` and ``surface_angular_velocity`` are read at
the nodes of the input mesh in input order, ``contact_force`` / ``contact_moment`` are written as
nodal values (consistent nodal forces; use :meth:`ShellStructure.nodal_loads` for forces at points).
With ``spec.contact_side`` top, bottom or both, the coupling points are instead the nodes of the
shell's faces (:class:`~.shell_faces.ShellFaces`: face after face, each in input node order), moved
with the nodes' rotations, and a ``contact_force`` written at them passes to the nodes as a force and
a moment. The model underneath is :class:`~.shell_model.ShellModel`.

Everything the time loop needs (forms, matrices, factorizations) is built once, at the first
``advance`` (the integrator needs ``dt``); later steps only assemble and solve.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from mpi4py import MPI

from dolfinx import fem
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.protocol import NodeValues, StructureNodes
from gipsy_dolfinx.integrators import GeneralizedAlpha, Newmark, Rayleigh
from gipsy_dolfinx.load_control import make_static, reported_load_factor
from gipsy_dolfinx.mean_loads import InterfaceLoads, impulse_weight, to_end_load
from gipsy_dolfinx.newton import NewtonOptions
from gipsy_dolfinx.predictors import Predictor
from gipsy_dolfinx.shell_faces import ShellFaces
from gipsy_dolfinx.shell_model import ShellModel
from gipsy_dolfinx.shell_spec import ShellSpec
from gipsy_dolfinx.shell_surface import CouplingSurface
from gipsy_dolfinx.work_books import booked_work

__all__ = ["ShellStructure"]


def principal_rotation(theta: np.ndarray) -> np.ndarray:
    """The principal value (angle <= pi) of rotation vectors (n, 3): the same rotations.

    The shell's total rotation vector (:meth:`ShellStructure.node_values`) may pass pi; its angle
    is taken modulo 2 pi into (-pi, pi] along the same axis (a negative angle flips the axis).
    """
    theta = np.asarray(theta, dtype=float)
    angle = np.linalg.norm(theta, axis=1)
    big = angle > np.pi
    if not np.any(big):
        return theta.copy()
    out = theta.copy()
    a = angle[big]
    wrapped = np.mod(a + np.pi, 2 * np.pi) - np.pi  # in [-pi, pi)
    wrapped[wrapped == -np.pi] = np.pi
    out[big] = theta[big] * (wrapped / a)[:, None]
    return out


class ShellStructure:
    """A shell as a coupling :class:`~gipsy_cosim.protocol.Participant` (see the module docstring)."""

    kind = "shell"
    switch_time: float | None = None
    #: the first Newton iterate of a dynamic step (:mod:`.predictors`; none: the predictors
    #: extrapolate the shell's unresolved stiff modes, measured there), and what Newton's
    #: tolerance is relative to (:mod:`.step_test`: the step's own increment); class-level
    #: defaults, which benchmarks and tests change on an instance
    predictor: Predictor = "none"
    newton_reference: Literal["first", "step"] = "step"

    def __init__(
        self, spec: ShellSpec, comm=MPI.COMM_WORLD, surface=None, interface_loads: InterfaceLoads = "end"
    ) -> None:
        if not isinstance(spec, ShellSpec):
            raise ConfigError(f"given {type(spec).__name__}, expected a ShellSpec")
        if interface_loads not in ("mean", "end"):
            raise ConfigError(f"given interface_loads={interface_loads!r}, expected 'mean' or 'end'")
        #: the written contact loads are the mean over the coming step ("mean", what the coupling
        #: manager writes; see :mod:`~.mean_loads`) or the load at its end ("end")
        self.interface_loads = interface_loads
        self._mean: np.ndarray | None = None  # the written step means (owned nodes, 6 columns)
        self.spec = spec
        self.name = spec.name
        self.comm = comm
        self._probe_rows: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}  # probed nodes' dofs
        self.model: ShellModel | None = None
        self.integrator = None
        self._surface = surface  # the surface mesh, when the caller has read it already
        self._reference: np.ndarray | None = None
        self.faces: ShellFaces | None = None

    # ------------------------------------------------------------------ lifecycle
    def initialize(self) -> None:
        """Build the mesh, the space, the forms, the supports and the loads (collective)."""
        self.model = ShellModel(self.spec, self.comm, surface=self._surface)
        self.coupling = CouplingSurface(self.model.nodes.input_ids, self.model.surface, self.comm)
        self._reference = self.coupling.reference_points.copy()
        if self.spec.contact_side != "mid":
            c, spec = self.coupling, self.spec
            self.faces = ShellFaces(c.reference_points, c.cells, spec.thickness, spec.contact_side)

    def _ensure(self) -> ShellModel:
        if self.model is None:
            raise ConfigError(
                f"shell {self.name!r}: given a call before initialize(), expected initialize() first"
            )
        return self.model

    def _make_integrator(self, dt: float):
        spec, model = self.spec, self._ensure()
        n = spec.newton
        options = NewtonOptions(rtol=n.tolerance, etol=n.tolerance, max_it=n.max_iterations,
                                reference=self.newton_reference)
        kind = "linear" if spec.model != "nonlinear" else ("modified" if n.modified else "newton")
        integ = spec.integrator
        model.clock = lambda: None if self.integrator is None else self.integrator.t  # a motion's t_n
        if integ.scheme == "quasi_static":
            return make_static(model, dt, kind, options, integ.control)
        ray = Rayleigh(spec.damping.mass, spec.damping.stiffness)
        if integ.scheme == "generalized_alpha":
            return GeneralizedAlpha(
                model, dt, rho_inf=integ.rho_inf, rayleigh=ray, solver=kind, options=options,
                predictor=self.predictor,
            )
        return Newmark(
            model, dt, beta=integ.beta, gamma=integ.gamma, rayleigh=ray, solver=kind, options=options,
            predictor=self.predictor,
        )

    def advance(self, dt: float) -> None:
        """One step of ``dt`` (a load step of ``dt`` for the quasi-static scheme)."""
        if self.integrator is None:
            self.integrator = self._make_integrator(dt)
            v0 = getattr(self, "_initial_velocity", None)
            if v0 is not None and hasattr(self.integrator, "v_n"):
                self._ensure().set_nodal(self.integrator.v_n, self.coupling.scatter(v0))
            if self._ensure().motion and hasattr(self.integrator, "v_n"):  # support motion: rates at t0
                self._ensure().motion.start(self.integrator.v_n, self.integrator.a_n, self.integrator.t)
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
        """(n_nodes, 6) displacement and total rotation vector at every input node (global order).

        The nonlinear shell's rotation vector is that of its stored nodal rotation and the step's
        increment, continued along its axis past pi and 2 pi (:mod:`.shell_rotations`).
        """
        model = self._ensure()
        q = self._owned(model.w)
        if model.rotations is not None:
            q[:, 3:] = model.total_rotations(model.nodes.owned)
        return self.coupling.gather(q)

    def node_velocities(self) -> np.ndarray:
        """(n_nodes, 6) velocities (zero for the quasi-static scheme or before the first step)."""
        v = getattr(self.integrator, "v_n", None)
        if v is None:
            return np.zeros((self.coupling.n_nodes, 6))
        return self.coupling.gather(self._owned(v))

    def set_initial(self, values: np.ndarray, velocities: np.ndarray | None = None) -> None:
        """Set the initial (n_nodes, 6) displacement/rotation (and velocity) at the nodes.

        Only before the first :meth:`advance` (the integrator takes its history from it then);
        the bubble dofs start at zero.
        """
        model = self._ensure()
        if self.integrator is not None:
            raise ConfigError("given set_initial after the first advance, expected it before")
        for name, arr in (("values", values), ("velocities", velocities)):
            if arr is not None and np.shape(arr) != (self.coupling.n_nodes, 6):
                raise ConfigError(
                    f"given {name} of shape {np.shape(arr)}, expected ({self.coupling.n_nodes}, 6)"
                )
        owned = self.coupling.scatter(values)
        if model.rotations is not None:  # the rotation is stored; the step's increment starts at 0
            model.rotations.set_total(model.nodes.owned, owned[:, 3:])
            owned = owned.copy()
            owned[:, 3:] = 0.0
        model.set_nodal(model.w, owned)
        self._initial_velocity = None if velocities is None else np.asarray(velocities, float)

    @property
    def n_points(self) -> int:
        """Number of coupling points: the nodes, or the face points (``contact_side`` not mid)."""
        return self.coupling.n_nodes if self.faces is None else self.faces.n_points

    def _linear(self) -> bool:
        """Whether the model now has linear kinematics (the faces follow it)."""
        model = self.spec.model
        return model == "linear" or (model == "auto" and not getattr(self, "switched", True))

    def mid_positions(self) -> np.ndarray:
        """(n_nodes, 3) current positions of the mid-surface nodes [m] (collective)."""
        return self.coupling.reference_points + self.node_values()[:, :3]

    def read(self, mesh: str, field: str) -> np.ndarray:
        """A coupling field (collective).

        ``surface_position`` [m] and ``surface_velocity`` [m/s] at the coupling points;
        ``surface_angular_velocity`` [rad/s] (rotation rates), ``contact_force`` [N] and
        ``contact_moment`` [N m] (the loads the model has) at the nodes.
        """
        self._check_mesh(mesh)
        if field == "surface_position":
            q = self.node_values()
            x = self.coupling.reference_points + q[:, :3]
            return x if self.faces is None else self.faces.positions(x, q[:, 3:], self._linear())
        if field == "surface_velocity":
            v = self.node_velocities()
            if self.faces is None:
                return v[:, :3]
            spatial = self._ensure().rotations is not None  # the rates are angular velocities already
            return self.faces.velocities(v[:, :3], self.node_values()[:, 3:], v[:, 3:], self._linear(),
                                         spatial=spatial)
        if field == "surface_angular_velocity":
            return self.node_velocities()[:, 3:]
        if field in ("contact_force", "contact_moment"):
            k = 0 if field == "contact_force" else 3
            src = self._ensure().contact if self._mean is None else self._mean
            return self.coupling.gather(src[:, k : k + 3])
        raise ConfigError(
            f"given field {field!r}, expected surface_position, surface_velocity, "
            "surface_angular_velocity, contact_force or contact_moment"
        )

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Write a load: ``contact_force`` [N] or ``contact_moment`` [N m].

        ``contact_force`` is (n_points, 3) at the coupling points (at the faces it sets the nodal
        forces and moments); ``contact_moment`` is (n_nodes, 3), nodal moments on the shell.
        """
        self._check_mesh(mesh)
        model = self._ensure()
        vals = np.asarray(values, dtype=np.float64)
        n = self.n_points if field == "contact_force" else self.coupling.n_nodes
        if vals.shape != (n, 3) or not np.all(np.isfinite(vals)):
            raise ConfigError(f"given {field} of shape {vals.shape}, expected finite ({n}, 3)")
        if self.interface_loads == "mean" and self._mean is None:
            self._mean = np.zeros_like(model.contact)
        target = model.contact if self._mean is None else self._mean
        if field == "contact_force" and self.faces is not None:
            f, m = self.faces.loads(vals, self.node_values()[:, 3:], self._linear())
            target[:, :3] = self.coupling.scatter(f)
            target[:, 3:] = self.coupling.scatter(m)
        elif field == "contact_force":
            target[:, :3] = self.coupling.scatter(vals)
        elif field == "contact_moment":
            target[:, 3:] = self.coupling.scatter(vals)
        else:
            raise ConfigError(f"given field {field!r} to write, expected contact_force or contact_moment")

    def _check_mesh(self, mesh: str) -> None:
        if mesh != self.name:
            raise ConfigError(f"given mesh {mesh!r}, expected this shell's name {self.name!r}")

    def nodal_loads(self, points: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Consistent P2 nodal forces (n_nodes, 3) of forces at points of the current surface."""
        return self.coupling.nodal_loads(self.mid_positions(), points, forces)

    @property
    def triangles(self) -> np.ndarray:
        """(4 m, 3) linear sub-triangles of the mid-surface (global node indices)."""
        return self.coupling.triangles

    # ------------------------------------------------------------------ energies and state
    def strain_energy(self) -> float:
        """Elastic energy [J]."""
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
        """The mid-surface nodes now (collective); the reference is the undeformed mesh."""
        self._ensure()
        q = self.node_values()
        x = self.coupling.reference_points + q[:, :3]  # the mid-surface (mid_positions, one gather)
        v = self.node_velocities()[:, :3]
        assert self._reference is not None
        lam = reported_load_factor(self.integrator, self.spec.integrator.control)
        return StructureNodes(self._reference, x - self._reference, v, None, ("triangle", self.triangles),
                              rotation_vector=principal_rotation(q[:, 3:]), load_factor=lam)

    def probe(self, index: np.ndarray) -> NodeValues:
        """Displacement, velocity and rotation vector of the mid-surface nodes ``index`` only (collective).

        Each rank puts in the rows of the nodes it owns; one small sum over the ranks.
        """
        model = self._ensure()
        idx = np.asarray(index, dtype=np.int64).ravel()
        key = tuple(idx.tolist())
        sel = self._probe_rows.get(key)
        if sel is None:
            owned = self.coupling.owned_ids
            order = np.argsort(owned)
            pos = np.searchsorted(owned, idx, sorter=order).clip(0, max(len(owned) - 1, 0))
            rows = order[pos] if len(owned) else np.zeros(0, np.int64)
            mine = np.nonzero(owned[rows] == idx)[0] if len(owned) else np.zeros(0, np.int64)
            sel = (mine, model.nodes.owned_dofs[rows[mine]])
            self._probe_rows[key] = sel
        mine, dofs = sel
        out = np.zeros((idx.size, 12))
        out[mine, :6] = model.w.x.array[dofs]
        v = getattr(self.integrator, "v_n", None)
        if v is not None:
            out[mine, 6:] = v.x.array[dofs]
        self.comm.Allreduce(MPI.IN_PLACE, out, op=MPI.SUM)
        return NodeValues(out[:, :3], out[:, 6:9], principal_rotation(out[:, 3:6]))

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
        return {"integrator": integ, "contact": model.contact.copy(), "w": model.w.x.array.copy(),
                "rotations": model.save_state()}

    def restore_state(self, state: Any) -> None:
        """Return to a :meth:`save_state` snapshot (a fresh shell builds its integrator for it)."""
        model = self._ensure()
        model.contact[:] = state["contact"]
        snap = state["integrator"]
        if snap is not None:
            if self.integrator is None:  # a restart: the snapshot's dt (quasi-static: advance sets it)
                self.integrator = self._make_integrator(snap.get("dt", 1.0))
            self.integrator.restore_state(snap)
        model.w.x.array[:] = state["w"]
        model.restore_state(state.get("rotations"))

    def finalize(self) -> None:
        """Release the PETSc objects (collective)."""
        if self.integrator is not None:
            self.integrator.solver.destroy()
            self.integrator = None
