# SPDX-License-Identifier: GPL-3.0-or-later
"""The geometrically exact (Simo-Reissner) beam in dolfinx, and its linear (Timoshenko) variant.

:class:`BeamModel` implements the shared :class:`~.integrators.StructuralModel` protocol on top of
the forms of :mod:`.beam_forms`. The mesh is an interval mesh embedded in 3D along a straight line or
a polyline; the unknown ``w`` is one Lagrange field of 6 components per node (P1 for 2-node, P2 for
3-node elements): ``w = (u, psi)``, ``u`` the total displacement and ``psi`` the *incremental*
rotation vector of the current step (nonlinear model) or the total small rotation (linear model).

Nonlinear model: the rotation ``Q_n`` and curvature ``kappa_n`` of the last converged step are
stored at the quadrature points (a quadrature space) and updated MULTIPLICATIVELY after each
converged step (:meth:`BeamModel.accept_step`), after which ``psi`` is set back to zero. The total
rotation is never a vector, so rotations beyond pi and 2 pi (an end moment that rolls the beam up)
work. The angular velocity and acceleration follow Simo & Vu-Quoc's Newmark update: the
integrator's generic relations give them in the frame of the last step (``Q_n A_{n+1}``), the forms
turn them by ``exp(psi)`` into the current frame, and :meth:`BeamModel.transport_rates` stores them
so after each step. Under generalized-alpha the frame of the mid-point state,
``exp((1 - alpha_f) psi) Q_n``, is used (an approximation of a Lie-group generalized-alpha; exact
for planar motion).

Linear model: constant mass: assembled and factorized once (:class:`~.linear.LinearSolver`), one
back-substitution per step.

Point loads and contact forces/moments at axis points enter the residual consistently with the
element shape functions (``f_i += N_i(xi) f``, ``m_i += N_i(xi) tangent(psi(xi))^T m``), through
index maps built once (:class:`~.beam_points.AxisPoints`). Every read of positions, velocities and
rotations returns numpy arrays in a fixed global axis order, the same on every rank.
"""

from __future__ import annotations

from typing import Any

import basix
import basix.ufl
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from dolfinx import fem, mesh
from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx import rotations as rot
from gipsy_dolfinx.beam_forms import BeamForms, quadrature_degrees
from gipsy_dolfinx.beam_native import solver_class
from gipsy_dolfinx.beam_points import AxisPoints, axis_mesh
from gipsy_dolfinx.beam_spec import DOF_NAMES, BeamSpec, ramp_factor
from gipsy_dolfinx.beam_step import BeamGeneralizedAlpha, BeamNewmark
from gipsy_dolfinx.integrators import Rayleigh
from gipsy_dolfinx.load_control import make_static
from gipsy_dolfinx.newton import NewtonOptions
from gipsy_dolfinx.prescribed import MovingDof, PrescribedMotion

__all__ = ["BeamModel"]


class BeamModel:
    """A beam built from a :class:`~.beam_spec.BeamSpec` (a :class:`~.integrators.StructuralModel`).

    Build it, call :meth:`initialize` (compiles forms, builds the integrator), then :meth:`advance`.
    Its forms are :attr:`forms` (a :class:`~.beam_forms.BeamForms`). The coupling Participant
    around it is :class:`~.beam_structure.BeamStructure`.
    """

    form_compiler_options: dict | None = None
    jit_options: dict | None = None
    #: carry the angular velocity/acceleration to the new frame each step (Simo & Vu-Quoc);
    #: False gives the untransported spatial update (exact for planar motion only)
    transport_angular_rates: bool = True
    #: the LU of a serial run: PETSc's own, which for a beam's few hundred unknowns factorizes
    #: and back-substitutes in a tenth of MUMPS' time (MUMPS on more ranks)
    serial_factor_solver: str = "petsc"
    #: the solver classes of the beam (:mod:`.beam_step`), picked by :func:`.integrators.make_solver`
    solver_class = staticmethod(solver_class)
    #: nonlinear model: the internal forces as UFL's derivative of the strain energy (the
    #: reference form) instead of its written-out variation (the same function, a kernel of half
    #: the cost; see :meth:`internal_form`)
    energy_derivative: bool = False

    def __init__(self, spec: BeamSpec, comm: MPI.Comm = MPI.COMM_WORLD) -> None:
        if not isinstance(spec, BeamSpec):
            raise ConfigError(f"given {type(spec).__name__}, expected a BeamSpec")
        self.spec = spec
        self.name = spec.name
        self.comm = comm
        self.nonlinear = spec.model == "nonlinear"
        self.degree = 1 if spec.elements.nodes == 2 else 2
        m = spec.material
        self.section = spec.section.properties(m.young, m.poisson, m.density)
        self.msh, self.axis = axis_mesh(comm, spec.geometry, spec.elements.count, self.degree)
        msh = self.msh
        self.V = fem.functionspace(msh, ("Lagrange", self.degree, (6,)))
        self.w = fem.Function(self.V, name="w")
        self.test = ufl.TestFunction(self.V)
        self.newton_update = None
        # quadrature data: reduced points (strains), full points (inertia)
        self.q_stiff, self.q_mass = quadrature_degrees(self.degree)
        cell = msh.basix_cell()
        QT = fem.functionspace(
            msh, basix.ufl.quadrature_element(cell, value_shape=(3, 3), degree=self.q_stiff)
        )
        QV = fem.functionspace(msh, basix.ufl.quadrature_element(cell, value_shape=(3,), degree=self.q_stiff))
        QM = fem.functionspace(
            msh, basix.ufl.quadrature_element(cell, value_shape=(3, 3), degree=self.q_mass)
        )
        self.Qn, self.kn, self.Qm = fem.Function(QT), fem.Function(QV), fem.Function(QM)
        for f in (self.Qn, self.Qm):
            f.x.array.reshape(-1, 9)[:] = np.eye(3).ravel()
        # the forms (pure UFL), in the section frame of the axis (a given orientation, or per element)
        o = None
        if spec.geometry.orientation is not None:
            o = fem.Constant(msh, np.asarray(spec.geometry.orientation, dtype=float))
        self.forms = BeamForms(
            msh, self.section, self.nonlinear, self.test, self.Qn, self.kn, self.Qm, self.q_stiff,
            self.q_mass, orientation=o,
        )
        # loads, supports, time
        self.t_target = 0.0
        self.t_prev = 0.0
        self.load_time = 0.0
        self._q = fem.Constant(msh, np.zeros(3))
        self._g = fem.Constant(msh, np.asarray(spec.gravity, dtype=float))
        self._make_supports()
        self._make_point_loads()
        self.Q_nodes = np.tile(np.eye(3), (self.w.x.array.size // 6, 1, 1))
        self._expm_cache: np.ndarray | None = None  # the psi of the step rotations in _R
        n_blocks = self.w.x.array.size // 6
        self._R = np.empty((n_blocks, 3, 3))  # exp(psi) at the nodes
        self._Q_spare = np.empty((n_blocks, 3, 3))  # the next Q_nodes is made here
        self._rate_buffer = np.empty((n_blocks, 3))
        self._rate_views: tuple | None = None  # (v, a, their rotation parts) of _transport
        self._psi = self.w.x.array.reshape(-1, 6)[:, 3:]  # a view
        self._end_on = self._end_moment_on = False  # end loads on (set with them in set_time)
        self.integrator: Any = None
        self._energy_forms: tuple | None = None
        self._energy_sums: Any = None  # gipsy_dolfinx.scalar_forms.ScalarForms of _energy_forms

    # -- StructuralModel -----------------------------------------------------------------------
    def internal_form(self, state) -> ufl.Form:
        """Virtual work of the internal forces at ``state``.

        Nonlinear model: :meth:`.BeamForms.internal_virtual_work` (the derivative of the strain
        energy written out), unless :attr:`energy_derivative`; linear: UFL's derivative of ``W``.
        """
        if self.nonlinear and not self.energy_derivative:
            return self.forms.internal_virtual_work(state)
        z = fem.Function(self.V, name="beam_state")
        return self.forms.internal_form(state, z)

    def mass_form(self, state, a) -> ufl.Form:
        """Inertia ``rhoA a_u . du + dtheta . J_s alpha`` (linear in ``a``)."""
        return self.forms.mass_form(state, a, self.transport_angular_rates)

    def gyroscopic_form(self, state, v) -> ufl.Form | None:
        """``dtheta . (omega x J_s omega)`` (nonlinear model only)."""
        return self.forms.gyroscopic_form(state, v, self.transport_angular_rates)

    def external_form(self) -> ufl.Form:
        """Distributed loads and gravity."""
        return self.forms.external_form(self._q, self._g)

    def set_time(self, t: float, load_time: float) -> None:
        """Prescribed motions at ``t``, loads at ``load_time``.

        Only values that change are written (a clamp's zeros and an unloaded beam's zero loads
        are set once, not every step); a component prescribed as zero is not even looked at.
        """
        self.t_target, self.load_time = float(t), float(load_time)
        self.motion.set(t, self.t_prev)  # prescribed support motion (:mod:`.prescribed`)
        for i in self._bc_moving:
            spec, comp, const = self._bc_values[i]
            r = ramp_factor(spec.ramp, t)
            if comp < 3:
                value = spec.displacement[comp] * r
            elif self.nonlinear:  # the increment of a fixed-axis rotation over the step
                value = spec.rotation[comp - 3] * (r - ramp_factor(spec.ramp, self.t_prev))
            else:
                value = spec.rotation[comp - 3] * r
            if value != self._bc_set[i]:
                const.value = value
                self._bc_set[i] = value
        if self._distributed:
            q = np.zeros(3)
            for ld in self._distributed:
                q += np.array(ld.distributed) * ramp_factor(ld.ramp, load_time)
            self._q.value = q * self.load_scale
        if self._end_loads:
            self._end_force[:], self._end_moment[:] = self._end_force_of(load_time)
            self._end_force *= self.load_scale
            self._end_moment *= self.load_scale
            self._end_moment_on = bool(self._end_moment.any())
            self._end_on = self._end_moment_on or bool(self._end_force.any())

    #: the factor on every load and gravity (the load factor of arc-length path following)
    load_scale: float = 1.0

    def set_load_scale(self, scale: float) -> None:
        """Scale every load and gravity by ``scale`` (contact loads excepted), at the same load time."""
        if scale == self.load_scale:
            return
        self.load_scale = float(scale)
        self._g.value = np.asarray(self.spec.gravity, dtype=float) * self.load_scale
        self.set_time(self.t_target, self.load_time)

    def transport_rates(self, v: fem.Function, a: fem.Function) -> None:
        """After a converged step: ``omega, alpha <- exp(psi) omega, exp(psi) alpha`` at the nodes.

        The integrator's Newmark relations give the new angular velocity and acceleration in the
        frame of the last step (Simo & Vu-Quoc's material update, written spatially); this carries
        them to the new frame. Called by the integrators before :meth:`accept_step`.
        """
        if not (self.nonlinear and self.transport_angular_rates):
            return
        self._transport(self._step_rotations(), v, a)

    def _transport(self, R: np.ndarray, v: fem.Function, a: fem.Function) -> None:
        views = self._rate_views
        if views is None or views[0] is not v or views[1] is not a:  # the rotation parts, kept
            rv, ra = (f.x.array.reshape(-1, 6)[:, 3:] for f in (v, a))
            views = self._rate_views = (v, a, rv, ra)
        out = self._rate_buffer
        for r in views[2:]:
            np.einsum("nij,nj->ni", R, r, out=out)
            r[...] = out

    def _step_rotations(self) -> np.ndarray:
        """``exp(psi)`` at the nodes for the current ``psi``, computed once per step.

        :meth:`transport_rates` and :meth:`accept_step` both need it; it is kept with the ``psi``
        it was made from and used again only for that same ``psi``. It is evaluated by a compiled
        expression of :func:`.rotations.expm` at the element nodes (a few microseconds, where the
        numpy twin's two dozen small-array operations took tens), into an array made once.
        """
        psi = self._psi
        cached = self._expm_cache
        if cached is not None and np.array_equal(cached, psi):
            return self._R
        self._eval_step_rotations()
        self._expm_cache = psi.copy()
        return self._R

    def _eval_step_rotations(self) -> None:
        expr, source, values = self._node_expm
        expr.eval(self._msh_cpp, self._all_cells, values)
        # every node's value from the last cell that has it (as R[nodes] = values would leave it)
        values.reshape(-1, 9).take(source, axis=0, out=self._R.reshape(-1, 9))

    #: the compiled scatter of the point forces (:class:`.beam_native.NativePointForces`), or False
    _native_forces: Any = None
    #: the compiled end of step (:mod:`.beam_native_finish`) for the rates it was made for, or False
    _native_finish: Any = None

    def finish_step(self, v: fem.Function, a: fem.Function) -> None:
        """After a converged step: :meth:`transport_rates`, then :meth:`accept_step` (one ``exp(psi)``).

        Serial nonlinear runs do it in one compiled call (:mod:`.beam_native_finish`) where it applies.
        """
        native = self._native_finish
        if native is None:
            from gipsy_dolfinx.beam_native_finish import native_end_of_step

            native = self._native_finish = native_end_of_step(self, v, a) or False
        if native and native.v is v and native.a is a:
            native(self.Q_nodes)  # exp(psi) into _R, rates turned, history updated, psi = 0, Q_nodes turned
            self.t_prev = self.t_target
            self._expm_cache = None
            return
        self._eval_step_rotations()
        if self.nonlinear and self.transport_angular_rates:
            self._transport(self._R, v, a)
        self._accept(self._R)

    def accept_step(self) -> None:
        """Multiplicative update of the rotations and curvatures; reset ``psi`` to zero."""
        self._accept(self._step_rotations())

    def _accept(self, R: np.ndarray) -> None:
        self.t_prev = self.t_target
        self._expm_cache = None
        if not self.nonlinear:
            self.Q_nodes = R.copy()
            return
        # every update is evaluated (from the old Q_n, kappa_n) before any is written
        for expr, _, values in self._updates:
            expr.eval(self._msh_cpp, self._all_cells, values)
        for dst, src in self._update_copies:  # views: (cell, point, component) of both
            np.copyto(dst, src)
        for _, parts, values in self._updates:
            flat = values.reshape(-1)
            for dst, dst_idx, src_idx, buf in parts:
                flat.take(src_idx, out=buf)
                dst[dst_idx] = buf
        np.matmul(R, self.Q_nodes, out=self._Q_spare)
        self.Q_nodes, self._Q_spare = self._Q_spare, self.Q_nodes
        self._psi[:] = 0.0

    def save_state(self) -> dict:
        """Copies of the quadrature rotations/curvatures, nodal rotations, times, contact loads.

        With modified Newton also the matrix of the kept factorization (``factorization``; see
        :meth:`~.newton.NewtonSolver.save_factorization`), so that a restored run repeats the
        original bit for bit.
        """
        solver = getattr(self.integrator, "solver", None)
        return {
            "Qn": self.Qn.x.array.copy(),
            "kn": self.kn.x.array.copy(),
            "Qm": self.Qm.x.array.copy(),
            "Q_nodes": self.Q_nodes.copy(),
            "t_prev": self.t_prev,
            "t_target": self.t_target,
            "contact_force": self.contact.force.copy(),
            "contact_moment": self.contact.moment.copy(),
            "factorization": None if solver is None else solver.save_factorization(),
        }

    def restore_state(self, state: dict) -> None:
        """Return to :meth:`save_state`."""
        self.Qn.x.array[:] = state["Qn"]
        self.kn.x.array[:] = state["kn"]
        self.Qm.x.array[:] = state["Qm"]
        self.Q_nodes = state["Q_nodes"].copy()
        self.t_prev, self.t_target = state["t_prev"], state["t_target"]
        self.contact.force[:] = state["contact_force"]
        self.contact.moment[:] = state["contact_moment"]
        solver = getattr(self.integrator, "solver", None)
        if solver is not None:
            solver.restore_factorization(state.get("factorization"))

    def add_point_loads(self, rhs: PETSc.Vec) -> None:
        """End loads and contact loads, consistently with the shape functions (owned entries).

        Nothing is done while every point load is zero (a beam between impacts): adding the
        zeros would not change ``rhs``.
        """
        c = self.contact
        if not (self._end_on or c.force.any() or c.moment.any()):
            return
        local = self._point_buffer
        with local.localForm() as loc:
            loc.set(0.0)
            arr = loc.array
            psi = self.w.x.array.reshape(-1, 6)[:, 3:] if self.nonlinear else None
            self._ends.scatter_loads(arr, self._end_force, self._end_moment, psi)
            self.contact.scatter_loads(arr, self.contact.force, self.contact.moment, psi)
        local.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        rhs.axpy(1.0, local)

    def point_load_values(self, new_solve: bool) -> np.ndarray | None:
        """The owned entries of :meth:`add_point_loads`' vector (an array made once), None while all are zero.

        ``new_solve``: the loads may have changed since the last call (a new solve, or a new load
        scale); the forces (which do not depend on the state) are scattered then, once, through
        the index maps of :meth:`.AxisPoints.add_forces`. While a point moment is on, the whole
        vector is made at every call (its work depends on ``psi``), as :meth:`add_point_loads` does.
        The values are those that :meth:`add_point_loads` adds, bit for bit.
        """
        c = self.contact
        native = self._native_forces
        if new_solve and native is None and not self._ghosts:  # the tests and scatter in one C call
            from gipsy_dolfinx.beam_native import NativePointForces

            try:
                native = NativePointForces(self._force_local, [(self._ends, self._end_force), (c, c.force)],
                                           c.moment)
            except ValueError:
                native = False
            self._native_forces = native
        if new_solve and native and native.applies(self._end_force, c.force, c.moment):
            flags = native.update(self._end_moment_on, self._end_on)
            self._moments_on, self._loads_on = bool(flags & 1), bool(flags & 2)
        elif new_solve:
            self._moments_on = self._end_moment_on or bool(c.moment.any())
            self._loads_on = self._end_on or self._moments_on or bool(c.force.any())
            if self._loads_on and not self._moments_on:
                buf = self._force_local
                buf.fill(0.0)
                self._ends.add_forces(buf, self._end_force)
                c.add_forces(buf, c.force)
                if self._ghosts:
                    self._force_function.x.petsc_vec.ghostUpdate(
                        addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE
                    )
        if not self._loads_on:
            return None
        if not self._moments_on:
            return self._force_owned
        local = self._point_local
        local.fill(0.0)
        psi = self._psi if self.nonlinear else None
        self._ends.scatter_loads(local, self._end_force, self._end_moment, psi)
        c.scatter_loads(local, c.force, c.moment, psi)
        if self._ghosts:
            self._point_buffer.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return self._point_owned

    def point_loads_depend_on_state(self) -> bool:
        """Whether the point loads of the coming solve depend on ``psi`` (a point moment is on).

        Valid after :meth:`point_load_values` with ``new_solve=True``.
        """
        return self._moments_on

    def has_applied_loads(self) -> bool:
        """Gravity, distributed or end loads (the loads of the energy books; contact loads excepted)."""
        return bool(np.any(self.spec.gravity)) or bool(self._distributed) or bool(self._end_loads)

    def add_applied_loads(self, rhs: PETSc.Vec) -> None:
        """The end loads of :meth:`add_point_loads` alone (owned entries)."""
        if not self._end_on:
            return
        local = self._point_buffer
        with local.localForm() as loc:
            loc.set(0.0)
            psi = self.w.x.array.reshape(-1, 6)[:, 3:] if self.nonlinear else None
            self._ends.scatter_loads(loc.array, self._end_force, self._end_moment, psi)
        local.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        rhs.axpy(1.0, local)

    def add_point_stiffness(self, A: PETSc.Mat) -> None:
        """The load stiffness of point moments (they act through ``tangent(psi)^T m``)."""
        if not (self.nonlinear and (self._end_moment_on or self.contact.moment.any())):
            return
        psi = self.w.x.array.reshape(-1, 6)[:, 3:]
        self._ends.add_moment_stiffness(A, self._end_moment, psi)
        self.contact.add_moment_stiffness(A, self.contact.moment, psi)

    # -- building and running ----------------------------------------------------------------
    def initialize(self) -> None:
        """Compile the forms and build the integrator and solver (once)."""
        if self.integrator is not None:
            return
        self._build_updates()
        ispec = self.spec.integrator
        solver = "linear" if not self.nonlinear else ispec.solver
        if solver == "linear" and self.nonlinear:
            raise ConfigError(
                "given solver linear for the nonlinear model, expected newton or modified (or model: linear)",
                "integrator.solver",
            )
        opts = NewtonOptions(rtol=ispec.tolerance, etol=ispec.tolerance, max_it=ispec.max_iterations)
        damping = Rayleigh(self.spec.damping.alpha, self.spec.damping.beta)
        dt = self._dt_hint
        if ispec.kind == "static":
            if damping.active:
                raise ConfigError("given damping with a static integrator, expected no damping", "damping")
            self.integrator = make_static(self, dt, solver, opts, ispec.control)
        elif ispec.kind == "newmark":
            self.integrator = BeamNewmark(
                self, dt, beta=ispec.beta, gamma=ispec.gamma, rayleigh=damping, solver=solver, options=opts
            )
        else:
            self.integrator = BeamGeneralizedAlpha(
                self, dt, rho_inf=ispec.rho_inf, rayleigh=damping, solver=solver, options=opts
            )
        if self.comm.size == 1:
            self.integrator.solver.use_factor_solver(self.serial_factor_solver)
        from gipsy_dolfinx.beam_native import native_enabled

        if self.comm.size > 1 or not native_enabled():  # the compiled pieces (beam_native*): not made
            self._native_forces = self._native_finish = False
        if self.motion and hasattr(self.integrator, "v_n"):
            self.motion.start(self.integrator.v_n, self.integrator.a_n, self.integrator.t)
        use = getattr(self.integrator.solver, "use_point_loads", None)
        if use is not None:  # the beam's solvers (beam_step): point loads without the rhs_hook
            # the prescribed values are read once only when nothing moves them (ramps, motion)
            use(self.point_load_values, fixed_bc_values=not self._bc_moving and not self.motion)
            if hasattr(self.integrator.solver, "loads_depend_on_state"):  # the compiled solve (beam_native)
                self.integrator.solver.loads_depend_on_state = self.point_loads_depend_on_state

    _dt_hint = 1.0

    def set_dt(self, dt: float) -> None:
        """Set the time step before :meth:`initialize` (or change it afterwards)."""
        if self.integrator is None:
            self._dt_hint = float(dt)
        elif dt != self.integrator.dt:
            self.integrator.set_dt(dt)

    def _build_updates(self) -> None:
        """Expressions of the multiplicative update, evaluated at the quadrature points (built once).

        One expression per point set: ``(exp(psi) Q_n, kappa)`` at the strain points (12
        components), ``exp(psi) Q_m`` at the inertia points; their value arrays are preallocated.
        """
        msh = self.msh
        self._msh_cpp = msh._cpp_object  # the compiled expressions are evaluated through it
        n_cells = msh.topology.index_map(1).size_local + msh.topology.index_map(1).num_ghosts
        self._all_cells = np.arange(n_cells, dtype=np.int32)
        self._updates = []
        self._update_copies: list[tuple[np.ndarray, np.ndarray]] = []
        #: (expression index, array, its indices, the indices in the expression's values) of every copy
        self._update_tables: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
        Lam = self.forms.step_rotation(self.w)
        # exp(psi) at the nodes of every local cell (they cover every local node, ghosts included)
        e = fem.Expression(Lam, self.V.element.interpolation_points())
        nodes = np.asarray(self.V.dofmap.list[self._all_cells], dtype=np.int64).ravel()  # blocks
        source = np.full(self.w.x.array.size // 6, -1, dtype=np.int64)
        source[nodes] = np.arange(nodes.size)  # the last (cell, node) row of each block
        if np.any(source < 0):
            raise RuntimeError("beam: a node in no local cell")  # pragma: no cover - dolfinx's layout
        self._node_exprs = [e]  # the Python objects, kept alive with their compiled ones
        values = np.zeros((n_cells, nodes.size // max(n_cells, 1) * 9), dtype=e.dtype)
        self._node_expm = (e._cpp_object, source, values)
        if not self.nonlinear:
            return
        stiff, LQm = self.forms.updated_history(Lam)
        cell = msh.basix_cell()
        for j, (expr, parts, q) in enumerate((
            (stiff, ((self.Qn, range(0, 9)), (self.kn, range(9, 12))), self.q_stiff),
            (LQm, ((self.Qm, range(0, 9)),), self.q_mass),
        ), start=1):
            X, _ = basix.make_quadrature(cell, q)
            e = fem.Expression(expr, X)
            self._node_exprs.append(e)
            out = []
            n_pts, size = X.shape[0], e.value_size
            values = np.zeros((n_cells, n_pts * size), dtype=e.dtype)
            for f, comps in parts:
                # values[c, p * size + comps[j]] goes to f's entry dofs[c, p] * bs + j
                bs = f.function_space.dofmap.index_map_bs
                dofs = np.asarray(f.function_space.dofmap.list[self._all_cells], dtype=np.int64)  # (c, p)
                dst_idx = (dofs[:, :, None] * bs + np.arange(bs)[None, None, :]).ravel()
                point = np.arange(n_cells)[:, None, None] * n_pts + np.arange(n_pts)[None, :, None]
                src_idx = (point * size + np.asarray(comps)[None, None, :]).ravel()
                dst = f.x.array
                self._update_tables.append((j, dst, dst_idx, src_idx))
                if np.array_equal(dst_idx, np.arange(dst.size)):  # in the array's own order: views
                    src = values.reshape(n_cells, n_pts, size)[:, :, comps.start : comps.stop]
                    self._update_copies.append((dst.reshape(src.shape), src))
                else:
                    out.append((dst, dst_idx, src_idx, np.empty(src_idx.size)))
            self._updates.append((e._cpp_object, tuple(out), values))

    @property
    def velocity_function(self) -> fem.Function:
        """The velocity (u' and spatial angular velocity) Function of the integrator."""
        if self.integrator is None or not hasattr(self.integrator, "v_n"):
            if not hasattr(self, "_zero_v"):
                self._zero_v = fem.Function(self.V)
            return self._zero_v
        return self.integrator.v_n

    def step(self):
        """One step of the integrator (see :mod:`.integrators`); returns the Newton result."""
        self.initialize()
        return self.integrator.step()

    def _diagnostic_forms(self) -> None:
        """Energy and momentum forms, compiled at their first use (not needed by a plain run)."""
        if self._energy_forms is not None:
            return
        v = self.velocity_function
        state = self.w
        ke, se = self.forms.energy_forms(v, state)
        self._energy_forms = (fem.form(ke), fem.form(se))
        self._momentum_forms = [fem.form(f) for f in self.forms.momentum_forms(v, state)]

    def energies(self) -> tuple[float, float]:
        """``(kinetic, strain)`` energies [J] of the current state (collective)."""
        self.initialize()
        self._diagnostic_forms()
        if self._energy_sums is None:  # both forms, one reduction (bit for bit assemble_scalar's)
            from gipsy_dolfinx.scalar_forms import ScalarForms

            self._energy_sums = ScalarForms(self._energy_forms, self.comm)
        return self._energy_sums()  # type: ignore[return-value]

    def finalize(self) -> None:
        """Free the solver's PETSc objects (collective)."""
        if self.integrator is not None:
            self.integrator.solver.destroy()
            self.integrator = None

    def momenta(self) -> tuple[np.ndarray, np.ndarray]:
        """Linear [kg m/s] and angular momentum about the origin [kg m^2/s] (collective)."""
        self.initialize()
        self._diagnostic_forms()
        from dolfinx.fem import assemble_scalar

        vals = np.array([self.comm.allreduce(assemble_scalar(f), op=MPI.SUM) for f in self._momentum_forms])
        return vals[:3], vals[3:]

    # -- reads (global axis order, same on every rank) -----------------------------------------
    def _blocks(self, f: fem.Function) -> np.ndarray:
        return f.x.array.reshape(-1, 6)

    def node_positions(self) -> np.ndarray:
        """Current positions (n_nodes, 3) of the FE nodes in axis order [m]."""
        return self.nodes.reference + self.nodes.interpolate(self._blocks(self.w), slice(0, 3))

    def node_displacements(self) -> np.ndarray:
        """Displacements (n_nodes, 3) of the FE nodes [m]."""
        return self.nodes.interpolate(self._blocks(self.w), slice(0, 3))

    def node_velocities(self) -> np.ndarray:
        """Velocities (n_nodes, 3) of the FE nodes [m/s]."""
        return self.nodes.interpolate(self._blocks(self.velocity_function), slice(0, 3))

    def node_angular_velocities(self) -> np.ndarray:
        """Spatial angular velocities (n_nodes, 3) of the FE nodes [rad/s]."""
        return self.nodes.interpolate(self._blocks(self.velocity_function), slice(3, 6))

    def node_rotations(self) -> np.ndarray:
        """Rotation matrices (n_nodes, 3, 3) of the FE nodes (current, incl. a pending increment)."""
        return self.nodes.rotations(self._current_Q())

    def _current_Q(self, blocks: np.ndarray | None = None) -> np.ndarray:
        """Current nodal rotation matrices: of every block, or of the ``blocks`` given only."""
        psi = self._blocks(self.w)[:, 3:]
        if blocks is None:
            return rot.np_expm(psi) @ self.Q_nodes if self.nonlinear else rot.np_expm(psi)
        return rot.np_expm(psi[blocks]) @ self.Q_nodes[blocks] if self.nonlinear else rot.np_expm(psi[blocks])

    def points(self, s) -> AxisPoints:
        """An :class:`~.beam_points.AxisPoints` for arc lengths ``s`` (build once, reuse)."""
        return AxisPoints(self.msh, self.V, self.axis, np.asarray(s, dtype=float))

    def positions_at(self, pts: AxisPoints) -> np.ndarray:
        """Current positions (n, 3) of axis points [m]."""
        return pts.reference + pts.interpolate(self._blocks(self.w), slice(0, 3))

    def velocities_at(self, pts: AxisPoints) -> np.ndarray:
        """Velocities (n, 3) of axis points [m/s]."""
        return pts.interpolate(self._blocks(self.velocity_function), slice(0, 3))

    def rotations_at(self, pts: AxisPoints) -> np.ndarray:
        """Rotation matrices (n, 3, 3) at axis points (at FE nodes: those nodes' own, computed alone)."""
        blocks = pts.node_blocks
        if blocks is not None:
            return pts.gather(self._current_Q(blocks).reshape(-1, 9)).reshape(pts.n, 3, 3)
        return pts.rotations(self._current_Q())

    # -- construction helpers ------------------------------------------------------------------
    def _make_supports(self) -> None:
        msh = self.msh
        ends = {"start": self.axis.points[0], "end": self.axis.points[-1]}
        scale = self.axis.length
        self.bcs: list = []
        self._bc_values: list = []
        motion: list[MovingDof] = []
        msh.topology.create_connectivity(0, 1)
        for sp in self.spec.supports:
            p = ends[sp.at]
            verts = mesh.locate_entities(
                msh, 0, lambda x, p=p: np.linalg.norm(x.T - p, axis=1) < 1e-9 * scale
            )
            moving = dict(sp.motion)
            for comp in sp.dof_indices:
                Vi = self.V.sub(comp)
                dofs = fem.locate_dofs_topological(Vi, 0, verts)
                c = fem.Constant(msh, 0.0)
                self.bcs.append(fem.dirichletbc(c, dofs, Vi))
                f = moving.get(DOF_NAMES[comp])
                if f is None:
                    self._bc_values.append((sp, comp, c))
                else:
                    motion.append(MovingDof(c, np.asarray(dofs, dtype=np.int64), f, comp >= 3))
        self._bc_set = [0.0] * len(self._bc_values)  # the values the constants hold
        self.motion = PrescribedMotion(motion, incremental=self.nonlinear)
        # the conditions whose value can change: a zero component times any ramp stays zero
        self._bc_moving = [i for i, (sp, comp, _) in enumerate(self._bc_values)
                           if (sp.displacement[comp] if comp < 3 else sp.rotation[comp - 3]) != 0.0]

    def _make_point_loads(self) -> None:
        L = self.axis.length
        self._end_loads = [ld for ld in self.spec.loads if ld.distributed is None]
        self._distributed = [ld for ld in self.spec.loads if ld.distributed is not None]
        self._ends = AxisPoints(self.msh, self.V, self.axis, np.array([0.0, L]))
        self._end_force = np.zeros((2, 3))
        self._end_moment = np.zeros((2, 3))
        cp = self.spec.coupling_points
        s = self.axis.node_s if cp is None else np.array(cp)
        self.contact = AxisPoints(self.msh, self.V, self.axis, s)
        self.contact.force = np.zeros((self.contact.n, 3))
        self.contact.moment = np.zeros((self.contact.n, 3))
        self.nodes = self.contact if cp is None else AxisPoints(self.msh, self.V, self.axis, self.axis.node_s)
        self._point_function = fem.Function(self.V, name="point_loads")
        self._point_buffer = self._point_function.x.petsc_vec
        # point_load_values: the vectors of all point loads and of the forces alone, and views
        imap = self.V.dofmap.index_map
        n_owned = imap.size_local * self.V.dofmap.index_map_bs
        self._ghosts = self.comm.size > 1
        self._point_local = self._point_function.x.array
        self._point_owned = self._point_local[:n_owned]
        self._force_function = fem.Function(self.V, name="point_forces")
        self._force_local = self._force_function.x.array
        self._force_owned = self._force_local[:n_owned]
        self._loads_on = self._moments_on = False

    def _end_force_of(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        f, m = np.zeros((2, 3)), np.zeros((2, 3))
        for ld in self._end_loads:
            r = ramp_factor(ld.ramp, t)
            i = 0 if ld.at == "start" else 1
            if ld.force is not None:
                f[i] += np.array(ld.force) * r
            if ld.moment is not None:
                m[i] += np.array(ld.moment) * r
        return f, m
