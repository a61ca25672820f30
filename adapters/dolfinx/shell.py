# SPDX-License-Identifier: GPL-3.0-or-later
"""The large-rotation shell in dolfinx: the model for the shared integrators, and its Participant.

:class:`ShellModel` implements the shared :class:`~.integrators.StructuralModel` protocol (forms of
the internal, inertial and external virtual work, supports, point loads, load ramps) on top of the
energy of :mod:`.shell_forms`; the integrators, the Newton loop and the linear solver are the shared
ones (:mod:`.integrators`, :mod:`.newton`, :mod:`.linear`).

:class:`ShellStructure` implements :class:`gipsy_cosim.protocol.Participant` with ``mesh`` = the
shell's name: ``surface_position``, ``surface_velocity`` and ``surface_angular_velocity`` are read at
the nodes of the input mesh in input order, ``contact_force`` / ``contact_moment`` are written as
nodal values (consistent nodal forces; use :meth:`ShellStructure.nodal_loads` for forces at points).
The rotation unknown is the total rotation vector; contact moments work on it, which is exact for
small rotations.

Everything the time loop needs (forms, matrices, factorizations) is built once, at the first
``advance`` (the integrator needs ``dt``); later steps only assemble and solve.
"""

from __future__ import annotations

from typing import Any

import basix.ufl
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc
from ufl.algorithms import expand_derivatives

from dolfinx import fem
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.protocol import StructureNodes
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.integrators import GeneralizedAlpha, Newmark, QuasiStatic, Rayleigh
from gipsy_dolfinx.newton import NewtonOptions
from gipsy_dolfinx.shell_forms import cell_size, local_frame, reference_director, shell_forms
from gipsy_dolfinx.shell_spec import ShellLoad, ShellSpec
from gipsy_dolfinx.shell_surface import CouplingSurface

__all__ = ["ShellModel", "ShellStructure"]


def _broadcast_surface(spec: ShellSpec, comm):
    """Read or generate the surface on rank 0 and share it; a ConfigError is raised on every rank."""
    surface, err = None, None
    if comm.rank == 0:
        try:
            surface = spec.surface_mesh()
        except ConfigError as exc:
            err = str(exc)
    surface, err = comm.bcast((surface, err), root=0)
    if err is not None:
        raise ConfigError(err)
    return surface


class _Selection:
    """Nodes (and boundary edges, cells) of a place: a box or a group of the surface mesh."""

    def __init__(self, surface: sm.SurfaceMesh, place, tol: float) -> None:
        self.tol = tol
        if place.box is not None:
            lo, hi = (np.asarray(c, float) for c in place.box)
            self.lo, self.hi, self.points, self.cells = lo - tol, hi + tol, None, None
        else:
            self.points = surface.group_points(place.group)
            self.cells = surface.cell_groups.get(place.group)
        self.kind = "box" if place.box is not None else "group"

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Marker on coordinates (3, n) -> bool (n,)."""
        if self.kind == "box":
            return np.all((x.T >= self.lo) & (x.T <= self.hi), axis=1)
        out = np.zeros(x.shape[1], bool)
        P = self.points
        chunk = max(1, int(2_000_000 // max(len(P), 1)))  # bounded memory: chunk x len(P) distances
        for s in range(0, x.shape[1], chunk):
            d2 = ((x.T[s : s + chunk, None, :] - P[None]) ** 2).sum(-1)
            out[s : s + chunk] = d2.min(axis=1) <= self.tol**2
        return out


class NodeDofs:
    """Where the six unknowns (u, theta) of each mesh node live in the mixed space.

    ``table[node, k]`` is the local dof index (into ``Function.x.array``) of component ``k`` of
    local geometry node ``node`` (owned and ghost); ``owned`` lists the nodes this rank owns and
    ``owned_dofs`` their (n_owned, 6) dofs; ``input_ids`` their input (global) node indices.
    """

    def __init__(self, V, mesh) -> None:
        geom = np.asarray(mesh.geometry.dofmap)[:, :6]
        table = np.full((mesh.geometry.x.shape[0], 6), -1, dtype=np.int64)
        for sub in (0, 1):
            for comp in range(3):
                S = V.sub(sub).sub(comp)
                Sc, parent = S.collapse()
                parent = np.asarray(parent, dtype=np.int64)
                cell_dofs = np.asarray(Sc.dofmap.list)[:, :6]  # the P2 (nodal) dofs come first
                table[geom.ravel(), 3 * sub + comp] = parent[cell_dofs.ravel()]
        if np.any(table < 0):
            raise RuntimeError("some mesh nodes have no shell dofs")
        n_owned_dofs = V.dofmap.index_map.size_local * V.dofmap.index_map_bs
        self.table = table
        self.owned = np.flatnonzero(table[:, 0] < n_owned_dofs)
        self.owned_dofs = table[self.owned]
        self.x = mesh.geometry.x
        self.input_ids = np.asarray(mesh.geometry.input_global_indices, dtype=np.int64)[self.owned]


class ShellModel:
    """The shell as a :class:`~.integrators.StructuralModel` (see the module docstring).

    Args:
        spec: the validated :class:`~.shell_spec.ShellSpec`.
        comm: the MPI communicator (collective).
    """

    form_compiler_options: dict | None = None
    jit_options: dict | None = None
    newton_update = None

    def __init__(
        self, spec: ShellSpec, comm=MPI.COMM_WORLD, mesh_of: ShellModel | None = None, surface=None
    ) -> None:
        self.spec = spec
        self.comm = comm
        # mesh_of: share another model's surface and dolfinx mesh (same dofs: the auto model's switch);
        # surface: the surface mesh already read on every rank (the scene's plan), else read here
        if mesh_of is not None:
            self.surface = mesh_of.surface
        else:
            self.surface = _broadcast_surface(spec, comm) if surface is None else surface
        self.mesh = sm.to_dolfinx(self.surface, comm) if mesh_of is None else mesh_of.mesh
        mesh = self.mesh
        extent = np.ptp(self.surface.points, axis=0).max()
        self.tol = 1e-7 * max(extent, 1e-300)
        P2 = basix.ufl.element("Lagrange", "triangle", 2)
        Pu = (
            basix.ufl.enriched_element([P2, basix.ufl.element("Bubble", "triangle", 3)])
            if spec.bubble
            else P2
        )
        self.V = fem.functionspace(
            mesh,
            basix.ufl.mixed_element(
                [basix.ufl.blocked_element(Pu, shape=(3,)), basix.ufl.blocked_element(P2, shape=(3,))]
            ),
        )
        V = self.V
        self.nodes = NodeDofs(V, mesh)
        self.w = fem.Function(V, name="q")
        self.v = ufl.TestFunction(V)
        self.director = reference_director(mesh)
        self.h = cell_size(mesh)
        m = spec.material
        c = {
            k: fem.Constant(mesh, float(v))
            for k, v in (
                ("thickness", spec.thickness),
                ("young", m.young),
                ("poisson", m.poisson),
                ("density", m.density),
                ("drill", spec.drilling),
            )
        }
        self.constants = c
        # the energy at a placeholder state z; forms at any state come by replacement
        self._z = fem.Function(V, name="z")
        self.forms = shell_forms(
            mesh,
            self._z,
            self.director,
            self.h,
            c["thickness"],
            c["young"],
            c["poisson"],
            c["density"],
            drill=c["drill"],
            linear=spec.model != "nonlinear",  # auto: starts linear
        )
        R = expand_derivatives(ufl.derivative(self.forms.strain_energy, self._z, self.v))
        self._R = R
        self.frame = local_frame(mesh)
        self.bcs = self._supports()
        self._loads()

    # ------------------------------------------------------------------ supports and loads
    def _supports(self) -> list:
        V, nodes = self.V, self.nodes
        bcs = []
        for i, sup in enumerate(self.spec.supports):
            marker = _Selection(self.surface, sup, self.tol)
            picked = np.flatnonzero(marker(nodes.x.T))
            if self.comm.allreduce(len(picked), op=MPI.SUM) == 0:
                where = sup.group if sup.group is not None else f"box {sup.box}"
                raise ConfigError(f"support {i}: given {where}, expected a place holding at least one node")
            for k in sup.dofs():
                dofs = np.sort(nodes.table[picked, k]).astype(np.int32)
                bcs.append(fem.dirichletbc(PETSc.ScalarType(0.0), dofs, V.sub(k // 3).sub(k % 3)))
        return bcs

    def _loads(self) -> None:
        """Build the distributed-load forms and the nodal point loads (with their ramps)."""
        mesh, v = self.mesh, self.v
        vu = ufl.as_vector([v[0], v[1], v[2]])
        vt = ufl.as_vector([v[3], v[4], v[5]])
        c = self.constants
        self._ramps: list[tuple[ShellLoad, fem.Constant]] = []
        self._nodal: list[tuple[ShellLoad, np.ndarray, np.ndarray, np.ndarray]] = []
        self._vectors: list[tuple[ShellLoad, np.ndarray, fem.Constant]] = []
        ext = []
        if self.spec.gravity is not None:
            g = fem.Constant(mesh, np.asarray(self.spec.gravity, float))
            ext.append(c["density"] * c["thickness"] * ufl.dot(g, vu) * ufl.dx(domain=mesh))
        tdim = mesh.topology.dim
        mesh.topology.create_connectivity(tdim - 1, tdim)
        from dolfinx.mesh import exterior_facet_indices, locate_entities, meshtags

        bfacets = exterior_facet_indices(mesh.topology)
        n_owned_cells = mesh.topology.index_map(tdim).size_local
        for i, ld in enumerate(self.spec.loads):
            sel = _Selection(self.surface, ld, self.tol)
            ramp = fem.Constant(mesh, ld.factor(0.0))
            self._ramps.append((ld, ramp))
            if ld.pressure is not None:
                if sel.kind == "group" and sel.cells is not None:
                    orig = np.asarray(mesh.topology.original_cell_index)
                    cells = np.flatnonzero(np.isin(orig, sel.cells)).astype(np.int32)
                else:
                    cells = locate_entities(mesh, tdim, sel)
                n_here = int(np.count_nonzero(cells < n_owned_cells))
                if self.comm.allreduce(n_here, op=MPI.SUM) == 0:
                    raise ConfigError(f"load {i}: given a pressure on a place with no cell, expected cells")
                chi = fem.Function(fem.functionspace(mesh, ("DG", 0)), name=f"pressure_region_{i}")
                chi.x.array[chi.function_space.dofmap.list[cells, 0]] = 1.0
                p = fem.Constant(mesh, float(ld.pressure))
                dx4 = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
                ext.append(ramp * p * chi * ufl.dot(self._pressure_normal(), vu) * dx4)
            if ld.force is None and ld.moment is None:
                continue
            facets = locate_entities(mesh, tdim - 1, sel)
            facets = np.intersect1d(facets, bfacets).astype(np.int32)
            n_facets = self.comm.allreduce(len(facets), op=MPI.SUM)
            if n_facets > 0:
                tags = meshtags(mesh, tdim - 1, facets, np.full(len(facets), 1, np.int32))
                ds = ufl.Measure("ds", domain=mesh, subdomain_data=tags, metadata={"quadrature_degree": 4})
                length = self.comm.allreduce(fem.assemble_scalar(fem.form(1.0 * ds(1))), op=MPI.SUM)
                for vec, test in ((ld.force, vu), (ld.moment, vt)):
                    if vec is not None:
                        f = fem.Constant(mesh, np.asarray(vec, float) / length)
                        self._vectors.append((ld, self._assemble_once(ufl.dot(f, test) * ds(1)), ramp))
                continue
            owned = self.surface_rows(sel)
            count = self.comm.allreduce(len(owned), op=MPI.SUM)
            if count == 0:
                raise ConfigError(f"load {i}: given a place with no node, expected at least one node")
            f = np.zeros(6)
            if ld.force is not None:
                f[:3] = np.asarray(ld.force, float) / count
            if ld.moment is not None:
                f[3:] = np.asarray(ld.moment, float) / count
            self._nodal.append((ld, owned, f, ramp))
        self._ext = sum(ext[1:], ext[0]) if ext else None
        self.contact = np.zeros((len(self.nodes.owned), 6))

    def _assemble_once(self, form) -> np.ndarray:
        """The owned entries of an assembled load vector (a fixed line load, assembled once)."""
        from dolfinx.fem import petsc as fem_petsc

        vec = fem_petsc.assemble_vector(fem.form(form))
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        out = vec.array.copy()
        vec.destroy()
        return out

    def _pressure_normal(self):
        """The (unnormalised, area-weighted) normal: deformed in the nonlinear model."""
        e1, e2, e3 = self.frame
        if self.spec.model != "nonlinear":
            return e3
        u = ufl.as_vector([self.w[0], self.w[1], self.w[2]])
        gu = ufl.grad(u)
        return ufl.cross(e1 + gu * e1, e2 + gu * e2)

    def surface_rows(self, marker) -> np.ndarray:
        """Rows (into the owned nodes) of the nodes that satisfy ``marker`` (coordinates (3, n) -> bool)."""
        return np.flatnonzero(marker(self.nodes.x[self.nodes.owned].T))

    def set_nodal(self, f: fem.Function, owned_values: np.ndarray) -> None:
        """Set a Function of the shell space from (n_owned, 6) values at the owned nodes.

        The field is the P2 interpolant of the nodal values: it is built in a plain P2 space and
        interpolated, since the bubble-enriched basis is not nodal (its interior dof is a moment).
        """
        if not hasattr(self, "_p2"):
            Vp = fem.functionspace(self.mesh, ("Lagrange", 2, (3,)))
            blocks = np.empty(self.nodes.x.shape[0], dtype=np.int64)
            blocks[np.asarray(self.mesh.geometry.dofmap)[:, :6].ravel()] = np.asarray(Vp.dofmap.list).ravel()
            self._p2 = (fem.Function(Vp), fem.Function(Vp), blocks[self.nodes.owned])
        pu, pt, rows = self._p2
        for func, cols in ((pu, slice(0, 3)), (pt, slice(3, 6))):
            func.x.array.reshape(-1, 3)[rows] = owned_values[:, cols]
            func.x.scatter_forward()
        f.sub(0).interpolate(pu)
        f.sub(1).interpolate(pt)
        f.x.scatter_forward()

    # ------------------------------------------------------------------ StructuralModel
    def internal_form(self, w):
        """Virtual work of the internal forces at the state ``w`` (linear model: ``K w``)."""
        return ufl.replace(self._R, {self._z: w})

    def mass_form(self, w, a):
        """Translational and rotary inertia ``rho t a_u.v_u + rho t^3/12 a_theta.v_theta``."""
        return self.forms.mass_form(a, self.v)

    def gyroscopic_form(self, w, v):
        """None: the rotary inertia is taken constant (small-rotation inertia)."""
        return None

    def external_form(self):
        """Gravity, line loads and pressures (with their ramps), or None."""
        return self._ext

    def add_point_loads(self, rhs: PETSc.Vec) -> None:
        """Nodal loads and the written contact forces/moments, on the owned entries of ``rhs``."""
        arr = rhs.array
        dofs = self.nodes.owned_dofs
        arr[dofs] += self.contact
        for _, rows, f, ramp in self._nodal:
            arr[dofs[rows]] += float(ramp.value) * f
        for _, vec, ramp in self._vectors:
            arr += float(ramp.value) * vec

    def set_time(self, t: float, load_time: float) -> None:
        """Ramps to ``load_time`` (supports are fixed)."""
        for ld, ramp in self._ramps:
            ramp.value = ld.factor(load_time)

    def accept_step(self) -> None:
        """Nothing: the unknown is the total rotation vector, updated additively."""

    def save_state(self) -> Any:
        """No history beyond the unknown."""
        return None

    def restore_state(self, state: Any) -> None:
        """No history beyond the unknown."""

    # ------------------------------------------------------------------ energies
    def strain_energy(self) -> float:
        """Elastic energy of the current state [J] (of the linearised energy for the linear model)."""
        if not hasattr(self, "_energy_form"):
            self._energy_form = fem.form(ufl.replace(self.forms.strain_energy, {self._z: self.w}))
        return self.comm.allreduce(fem.assemble_scalar(self._energy_form), op=MPI.SUM)

    def kinetic_energy(self, velocity: fem.Function) -> float:
        """Kinetic energy of a velocity field [J]."""
        if not hasattr(self, "_vel"):
            self._vel = fem.Function(self.V)
            self._kin_form = fem.form(self.forms.kinetic_density(self._vel))
        self._vel.x.array[:] = velocity.x.array
        return self.comm.allreduce(fem.assemble_scalar(self._kin_form), op=MPI.SUM)


class ShellStructure:
    """A shell as a coupling :class:`~gipsy_cosim.protocol.Participant` (see the module docstring)."""

    kind = "shell"
    switch_time: float | None = None

    def __init__(self, spec: ShellSpec, comm=MPI.COMM_WORLD, surface=None) -> None:
        if not isinstance(spec, ShellSpec):
            raise ConfigError(f"given {type(spec).__name__}, expected a ShellSpec")
        self.spec = spec
        self.name = spec.name
        self.comm = comm
        self.model: ShellModel | None = None
        self.integrator = None
        self._surface = surface  # the surface mesh, when the caller has read it already
        self._reference: np.ndarray | None = None

    # ------------------------------------------------------------------ lifecycle
    def initialize(self) -> None:
        """Build the mesh, the space, the forms, the supports and the loads (collective)."""
        self.model = ShellModel(self.spec, self.comm, surface=self._surface)
        self.coupling = CouplingSurface(self.model.nodes.input_ids, self.model.surface, self.comm)
        self._reference = self.coupling.reference_points.copy()

    def _ensure(self) -> ShellModel:
        if self.model is None:
            raise ConfigError(
                f"shell {self.name!r}: given a call before initialize(), expected initialize() first"
            )
        return self.model

    def _make_integrator(self, dt: float):
        spec, model = self.spec, self._ensure()
        n = spec.newton
        options = NewtonOptions(rtol=n.tolerance, etol=n.tolerance, max_it=n.max_iterations)
        kind = "linear" if spec.model != "nonlinear" else ("modified" if n.modified else "newton")
        integ = spec.integrator
        if integ.scheme == "quasi_static":
            return QuasiStatic(model, dt, solver=kind, options=options)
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
            v0 = getattr(self, "_initial_velocity", None)
            if v0 is not None and hasattr(self.integrator, "v_n"):
                self._ensure().set_nodal(self.integrator.v_n, self.coupling.scatter(v0))
        elif dt != self.integrator.dt:
            if isinstance(self.integrator, QuasiStatic):
                self.integrator.dt = float(dt)
            else:
                self.integrator.set_dt(dt)
        self.last_result = self.integrator.step()

    @property
    def time(self) -> float:
        """Current time (load parameter for the quasi-static scheme)."""
        return 0.0 if self.integrator is None else self.integrator.t

    # ------------------------------------------------------------------ coupling fields
    def _owned(self, f: fem.Function) -> np.ndarray:
        return f.x.array[self._ensure().nodes.owned_dofs]

    def node_values(self) -> np.ndarray:
        """(n_nodes, 6) displacement and rotation vector at every input node (global order)."""
        return self.coupling.gather(self._owned(self._ensure().w))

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
        model.set_nodal(model.w, self.coupling.scatter(values))
        self._initial_velocity = None if velocities is None else np.asarray(velocities, float)

    def read(self, mesh: str, field: str) -> np.ndarray:
        """``surface_position`` [m], ``surface_velocity`` [m/s], ``surface_angular_velocity`` [rad/s]."""
        self._check_mesh(mesh)
        if field == "surface_position":
            return self.coupling.reference_points + self.node_values()[:, :3]
        if field == "surface_velocity":
            return self.node_velocities()[:, :3]
        if field == "surface_angular_velocity":
            return self.node_velocities()[:, 3:]
        if field in ("contact_force", "contact_moment"):
            k = 0 if field == "contact_force" else 3
            return self.coupling.gather(self._ensure().contact[:, k : k + 3])
        raise ConfigError(
            f"given field {field!r}, expected surface_position, surface_velocity, "
            "surface_angular_velocity, contact_force or contact_moment"
        )

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """``contact_force`` [N] / ``contact_moment`` [N m]: (n_nodes, 3) nodal values on the shell."""
        self._check_mesh(mesh)
        model = self._ensure()
        vals = np.asarray(values, dtype=np.float64)
        if vals.shape != (self.coupling.n_nodes, 3) or not np.all(np.isfinite(vals)):
            raise ConfigError(
                f"given {field} of shape {vals.shape}, expected finite ({self.coupling.n_nodes}, 3)"
            )
        if field == "contact_force":
            model.contact[:, :3] = self.coupling.scatter(vals)
        elif field == "contact_moment":
            model.contact[:, 3:] = self.coupling.scatter(vals)
        else:
            raise ConfigError(f"given field {field!r} to write, expected contact_force or contact_moment")

    def _check_mesh(self, mesh: str) -> None:
        if mesh != self.name:
            raise ConfigError(f"given mesh {mesh!r}, expected this shell's name {self.name!r}")

    def nodal_loads(self, points: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Consistent P2 nodal forces (n_nodes, 3) of forces at points of the current surface."""
        return self.coupling.nodal_loads(self.read(self.name, "surface_position"), points, forces)

    @property
    def triangles(self) -> np.ndarray:
        """(4 m, 3) linear sub-triangles of the coupling surface (global node indices)."""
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
        """``kinetic`` and ``strain`` energy [J] (collective)."""
        return {"kinetic": float(self.kinetic_energy()), "strain": float(self.strain_energy())}

    def nodes(self) -> StructureNodes:
        """The coupling surface's nodes now (collective); the reference is the undeformed mesh."""
        self._ensure()
        x = self.read(self.name, "surface_position")
        v = self.read(self.name, "surface_velocity")
        assert self._reference is not None
        return StructureNodes(self._reference, x - self._reference, v, None, ("triangle", self.triangles))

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
        """Return to a :meth:`save_state` snapshot (a fresh shell builds its integrator for it)."""
        model = self._ensure()
        model.contact[:] = state["contact"]
        snap = state["integrator"]
        if snap is not None:
            if self.integrator is None:  # a restart: the snapshot's dt (quasi-static: advance sets it)
                self.integrator = self._make_integrator(snap.get("dt", 1.0))
            self.integrator.restore_state(snap)
        model.w.x.array[:] = state["w"]

    def finalize(self) -> None:
        """Release the PETSc objects (collective)."""
        if self.integrator is not None:
            self.integrator.solver.destroy()
            self.integrator = None
