# SPDX-License-Identifier: GPL-3.0-or-later
"""The large-rotation shell in dolfinx as a model for the shared integrators.

:class:`ShellModel` implements the shared :class:`~.integrators.StructuralModel` protocol (forms of
the internal, inertial and external virtual work, supports, point loads, load ramps) on top of the
energy of :mod:`.shell_forms`; the integrators, the Newton loop and the linear solver are the shared
ones (:mod:`.integrators`, :mod:`.newton`, :mod:`.linear`). It builds the dolfinx objects the forms
are made of: the mixed space of ``(u, theta)``, the reference director and cell size
(:func:`reference_director`, :func:`cell_size`), the material constants, the supports and loads.
The rotation unknown of the nonlinear model is the incremental (spatial) rotation vector of the
step, relative to the nodal rotations of the last converged step, which :meth:`ShellModel.accept_step`
updates multiplicatively (:class:`~.shell_rotations.NodalRotations`: no singularity at 2 pi);
contact moments are its work-conjugates. The linear model's is the (small) total rotation. The
coupling Participant around it is :class:`~.shell_structure.ShellStructure`.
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
from gipsy_dolfinx import rotations as rot
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.native_kernels import residual_jit_options
from gipsy_dolfinx.prescribed import MovingDof, PrescribedMotion
from gipsy_dolfinx.shell_forms import local_frame, shell_forms
from gipsy_dolfinx.shell_places import Place
from gipsy_dolfinx.shell_rotations import NodalRotations
from gipsy_dolfinx.shell_spec import DOF_NAMES, ShellLoad, ShellSpec
from gipsy_dolfinx.shell_stored_points import StoredRotationPoints
from gipsy_dolfinx.symmetric_factor import symmetric_factor_class

__all__ = ["ShellModel", "NodeDofs", "cell_size", "reference_director"]


def cell_size(mesh):
    """The longest vertex-to-vertex edge of each cell, as a DG0 Function (ghosts included).

    UFL's CellDiameter is not available on quadratic geometry in dolfinx 0.9.
    """
    V0 = fem.functionspace(mesh, ("DG", 0))
    x = mesh.geometry.x
    dm = mesh.geometry.dofmap
    p = x[dm[:, :3]]
    edges = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 1], p[:, 0] - p[:, 2]], axis=1)
    h = np.linalg.norm(edges, axis=2).max(axis=1)
    f = fem.Function(V0, name="cell_size")
    cells = np.arange(len(h), dtype=np.int32)
    f.x.array[V0.dofmap.list[cells, 0]] = h
    return f


def reference_director(mesh):
    """The cell normal interpolated into discontinuous P2: the reference director D."""
    VD = fem.functionspace(mesh, ("DG", 2, (3,)))
    D = fem.Function(VD, name="reference_director")
    D.interpolate(fem.Expression(local_frame(mesh)[2], VD.element.interpolation_points()))
    return D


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
    #: evaluate the stored rotation's part of the director once per step at the quadrature
    #: points (:mod:`.shell_stored_points`: the same forms, a cheaper kernel); False: the kernel
    #: evaluates the stored field at every assembly (the code before session 9, for comparisons)
    stored_at_points: bool = True
    #: the solver classes' subclass that keeps LDL^T when the Jacobian is symmetric
    #: (:mod:`.symmetric_factor`; ``None``: MUMPS' LU always)
    solver_class = staticmethod(symmetric_factor_class)

    def __init__(
        self, spec: ShellSpec, comm=MPI.COMM_WORLD, mesh_of: ShellModel | None = None, surface=None
    ) -> None:
        self.spec = spec
        self.comm = comm
        #: the nonlinear residual, assembled at every Newton iteration, is compiled for this
        #: machine's processor (:mod:`.native_kernels`); the other forms keep dolfinx's flags
        self.residual_jit_options = (residual_jit_options(self.jit_options) if spec.model == "nonlinear"
                                     else None)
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
        #: the nonlinear model's nodal rotations of the last converged step (None: linear model)
        self.rotations = NodalRotations(mesh, self.nodes.table[:, 3:]) if spec.model == "nonlinear" else None
        # the energy at a placeholder state z; forms at any state come by replacement
        self._z = fem.Function(V, name="z")
        #: the stored rotation's quantities at the quadrature points (nonlinear model; None:
        #: the kernel evaluates the stored field itself, as before session 9)
        self.stored_points = None
        if self.rotations is not None and self.stored_at_points and spec.locking != "mitc":
            self.stored_points = StoredRotationPoints(mesh, self.rotations, self.director,
                                                      local_frame(mesh)[:2], self.residual_jit_options)
            self.rotations.on_refresh = self.stored_points.refresh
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
            locking=spec.locking,
            bubble=spec.bubble,
            linear=spec.model != "nonlinear",  # auto: starts linear
            rotation_n=None if self.rotations is None else self.rotations.field(),
            stored_points=self.stored_points,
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
        motion: list[MovingDof] = []
        for i, sup in enumerate(self.spec.supports):
            picked = Place(self.surface, self.mesh, sup, self.tol).nodes()
            if self.comm.allreduce(len(picked), op=MPI.SUM) == 0:
                where = sup.group if sup.group is not None else f"box {sup.box}"
                raise ConfigError(f"support {i}: given {where}, expected a place holding at least one node")
            moving = dict(sup.motion)
            for k in sup.dofs():
                dofs = np.sort(nodes.table[picked, k]).astype(np.int32)
                f = moving.get(DOF_NAMES[k])
                value = PETSc.ScalarType(0.0) if f is None else fem.Constant(self.mesh, 0.0)
                bcs.append(fem.dirichletbc(value, dofs, V.sub(k // 3).sub(k % 3)))
                if f is not None:
                    motion.append(MovingDof(value, dofs.astype(np.int64), f, k >= 3))
        self.motion = PrescribedMotion(motion, incremental=self.rotations is not None)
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
        self._gravity = None
        if self.spec.gravity is not None:
            g = self._gravity = fem.Constant(mesh, np.asarray(self.spec.gravity, float))
            ext.append(c["density"] * c["thickness"] * ufl.dot(g, vu) * ufl.dx(domain=mesh))
        tdim = mesh.topology.dim
        mesh.topology.create_connectivity(tdim - 1, tdim)
        from dolfinx.mesh import exterior_facet_indices, meshtags

        bfacets = exterior_facet_indices(mesh.topology)
        n_owned_cells = mesh.topology.index_map(tdim).size_local
        dx4 = ufl.Measure("dx", domain=mesh, metadata={"quadrature_degree": 4})
        for i, ld in enumerate(self.spec.loads):
            sel = Place(self.surface, mesh, ld, self.tol)
            ramp = fem.Constant(mesh, ld.factor(0.0))
            self._ramps.append((ld, ramp))
            if ld.pressure is not None or ld.traction is not None:
                cells = sel.cells()
                n_here = int(np.count_nonzero(cells < n_owned_cells))
                if self.comm.allreduce(n_here, op=MPI.SUM) == 0:
                    raise ConfigError(f"load {i}: given a pressure or traction on a place with no cell, "
                                      "expected cells")
                chi = fem.Function(fem.functionspace(mesh, ("DG", 0)), name=f"load_region_{i}")
                chi.x.array[chi.function_space.dofmap.list[cells, 0]] = 1.0
                if ld.pressure is not None:
                    p = fem.Constant(mesh, float(ld.pressure))
                    ext.append(ramp * p * chi * ufl.dot(self._pressure_normal(), vu) * dx4)
                if ld.traction is not None:  # per unit reference area, fixed direction
                    tr = fem.Constant(mesh, np.asarray(ld.traction, float))
                    ext.append(ramp * chi * ufl.dot(tr, vu) * dx4)
            if ld.force is None and ld.moment is None:
                continue
            facets = sel.facets(bfacets)
            n_facets = self.comm.allreduce(len(facets), op=MPI.SUM)
            if n_facets > 0:
                tags = meshtags(mesh, tdim - 1, facets, np.full(len(facets), 1, np.int32))
                ds = ufl.Measure("ds", domain=mesh, subdomain_data=tags, metadata={"quadrature_degree": 4})
                length = self.comm.allreduce(fem.assemble_scalar(fem.form(1.0 * ds(1))), op=MPI.SUM)
                for vec, test in ((ld.force, vu), (ld.moment, vt)):
                    if vec is None:
                        continue
                    f = fem.Constant(mesh, np.asarray(vec, float) / length)
                    if test is vt and self.rotations is not None:
                        # a moment fixed in space works on the spatial virtual rotation
                        # tangent(psi) dpsi of the incremental rotation: a form of the state
                        ext.append(ramp * ufl.dot(f, rot.tangent(self._psi()) * vt) * ds(1))
                    else:
                        self._vectors.append((ld, self._assemble_once(ufl.dot(f, test) * ds(1)), ramp))
                continue
            owned = np.flatnonzero(sel.node_mask[self.nodes.owned])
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

    def _psi(self):
        """The rotation part of the unknown (UFL): the step's incremental rotation (nonlinear)."""
        return ufl.as_vector([self.w[3], self.w[4], self.w[5]])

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
        if self.rotations is None:
            arr[dofs] += self.contact
            for _, rows, f, ramp in self._nodal:
                arr[dofs[rows]] += float(ramp.value) * f
        else:
            loads = self.nodal_loads()
            if loads is not None:  # moments fixed in space: tangent(psi)^T m (add_point_stiffness)
                live = np.flatnonzero(np.any(loads[:, 3:] != 0.0, axis=1))  # nodes with a moment
                if live.size:
                    psi = self.w.x.array[dofs[live, 3:]]
                    loads[live, 3:] = np.einsum("nji,nj->ni", rot.np_tangent(psi), loads[live, 3:])
                arr[dofs] += loads
        for _, vec, ramp in self._vectors:
            arr += float(ramp.value) * vec

    def has_applied_loads(self) -> bool:
        """Gravity, pressures, tractions, nodal or edge loads (contact loads excepted)."""
        return self._ext is not None or bool(self._nodal) or bool(self._vectors)

    def add_applied_loads(self, rhs: PETSc.Vec) -> None:
        """The nodal and edge loads of :meth:`add_point_loads` alone (owned entries)."""
        arr = rhs.array
        dofs = self.nodes.owned_dofs
        for _, rows, f, ramp in self._nodal:
            arr[dofs[rows]] += float(ramp.value) * f
        for _, vec, ramp in self._vectors:
            arr += float(ramp.value) * vec

    def nodal_loads(self) -> np.ndarray | None:
        """(n_owned, 6) the nodal forces and moments now (contact and point loads), or None."""
        if not self._nodal and not self.contact.any():
            return None
        out = self.contact.copy()
        for _, rows, f, ramp in self._nodal:
            out[rows] += float(ramp.value) * f
        return out

    def add_point_stiffness(self, A: PETSc.Mat, h: float = 1e-6) -> None:
        """The load stiffness of nodal moments in the nonlinear model (a Jacobian hook).

        A moment ``m`` fixed in space works on the spatial virtual rotation ``tangent(psi) dpsi``:
        its generalized force is ``tangent(psi)^T m``, whose derivative (central differences,
        error ~h^2, far below Newton's tolerance) is subtracted from the rotation block of each
        node carrying a moment; one ``setValuesLocal`` per such node.
        """
        loads = None if self.rotations is None else self.nodal_loads()
        if loads is None:
            return
        live = np.flatnonzero(np.any(loads[:, 3:] != 0.0, axis=1))
        if live.size == 0:
            return
        m = loads[live, 3:]
        dofs = self.nodes.owned_dofs[live, 3:]
        psi = self.w.x.array[dofs]
        K = np.empty((live.size, 3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            plus = np.einsum("nji,nj->ni", rot.np_tangent(psi + e), m)
            minus = np.einsum("nji,nj->ni", rot.np_tangent(psi - e), m)
            K[:, :, j] = (plus - minus) / (2 * h)
        for rows, block in zip(dofs.astype(np.int32), -K, strict=True):
            A.setValuesLocal(rows, rows, block, addv=PETSc.InsertMode.ADD_VALUES)

    def set_time(self, t: float, load_time: float) -> None:
        """Support motion at ``t`` (:mod:`.prescribed`); ramps to ``load_time``, times the load scale."""
        self._load_time = load_time
        if self.motion:
            self._motion_t = t
            t_n = None if self.clock is None else self.clock()
            self.motion.set(t, self._motion_t_n if t_n is None else t_n)
        for ld, ramp in self._ramps:
            ramp.value = ld.factor(load_time) * self.load_scale

    #: the factor on every load and gravity (the load factor of arc-length path following)
    load_scale: float = 1.0
    _load_time: float = 0.0
    #: the time of the last set_time and of the last accepted step (the motion's t_n)
    _motion_t: float = 0.0
    _motion_t_n: float = 0.0
    #: the integrator's time t_n, or None before it exists (set by the structure; restored with it)
    clock: Any = None

    def set_load_scale(self, scale: float) -> None:
        """Scale every load and gravity by ``scale`` (contact loads excepted), at the same load time."""
        self.load_scale = float(scale)
        if self._gravity is not None:
            self._gravity.value = np.asarray(self.spec.gravity, float) * self.load_scale
        self.set_time(self._motion_t, self._load_time)

    def transport_rates(self, v: fem.Function, a: fem.Function) -> None:
        """After a converged step: the rates of ``psi`` become spatial angular rates (nonlinear).

        Called by the dynamic integrators before :meth:`accept_step`; see :mod:`.shell_rotations`.
        """
        if self.rotations is not None:
            self.rotations.transport(self.w.x.array, [v.x.array, a.x.array])

    def accept_step(self) -> None:
        """Nonlinear: ``R_n <- expm(psi) R_n`` at the nodes and ``psi = 0``; linear: nothing."""
        self._motion_t_n = self._motion_t
        if self.rotations is not None:
            self.rotations.accept(self.w.x.array)

    def total_rotations(self, nodes: np.ndarray) -> np.ndarray:
        """(len(nodes), 3) total rotation vectors at local ``nodes`` (linear: the unknown itself)."""
        arr = self.w.x.array
        if self.rotations is None:
            return arr[self.nodes.table[nodes, 3:]]
        return self.rotations.total(arr, nodes)

    def save_state(self) -> Any:
        """The nodal rotations (nonlinear; None for the linear model, which has no history)."""
        return None if self.rotations is None else self.rotations.save()

    def restore_state(self, state: Any) -> None:
        """Return to :meth:`save_state`."""
        if self.rotations is not None and state is not None:
            self.rotations.restore(state)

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
