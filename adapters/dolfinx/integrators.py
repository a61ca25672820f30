# SPDX-License-Identifier: GPL-3.0-or-later
"""Time integrators shared by the structural models (beam, shell).

Newmark, generalized-alpha, Rayleigh damping and quasi-static load stepping.

An integrator drives any model that follows :class:`StructuralModel`: the model supplies UFL forms
as functions of a *state expression* (so the integrator can evaluate them at the generalized-alpha
mid-point) and a few hooks; the integrator owns the history (``w_n``, ``v_n``, ``a_n``, all dolfinx
Functions on the model's space), builds the residual once, hands it to a solver (full Newton,
modified Newton, or the factor-once :class:`~.linear.LinearSolver`), and updates the history with
whole-vector operations after each converged step.

Residual of a dynamic step (Chung-Hulbert generalized-alpha; Newmark is ``alpha_m = alpha_f = 0``)::

    R(w) = mass(w_f, a_m) + gyro(w_f, v_f) + alpha_R mass(w_f, v_f) + beta_R K(w_f) v_f
           + internal(w_f) - external(t_f) - point loads(t_f)

with ``dw = w - w_n``, ``a = c0 dw - c1 v_n - c2 a_n`` (Newmark's relation solved for the new
acceleration), ``v = v_n + dt ((1-gamma) a_n + gamma a)``, ``a_m = (1-alpha_m) a + alpha_m a_n``,
``v_f = (1-alpha_f) v + alpha_f v_n``, ``w_f = w_n + (1-alpha_f) dw``, ``t_f = t_{n+1} - alpha_f dt``.
``K(w_f) v_f`` is the directional derivative of the internal forces (the tangent stiffness at the
current state, so Rayleigh damping stays stiffness-proportional for large motions).

A model whose unknown holds a *per-step increment* (the beam's incremental rotation vector) sets it
back to zero in :meth:`StructuralModel.accept_step`; the integrator copies ``w`` into ``w_n`` only
after that, so ``dw`` is always the increment of the step being solved.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np
import ufl
from petsc4py import PETSc

from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from gipsy_cosim.errors import ConfigError, DivergenceError
from gipsy_dolfinx.linear import LinearSolver
from gipsy_dolfinx.newton import NewtonOptions, NewtonResult, NewtonSolver, failure_text, make_lu_solver
from gipsy_dolfinx.predictors import Predictor, check_predictor, predicted_increment
from gipsy_dolfinx.work_books import WorkBooks

__all__ = [
    "StructuralModel",
    "Rayleigh",
    "SolverKind",
    "Newmark",
    "GeneralizedAlpha",
    "QuasiStatic",
    "make_solver",
]

SolverKind = Literal["newton", "modified", "linear"]


class StructuralModel(Protocol):
    """What an integrator needs from a model (beam, shell). Forms use the model's test function.

    Attributes:
        w: the unknown (the Newton variable), a Function on the model's space.
        bcs: the Dirichlet conditions (values set by :meth:`set_time`).
        newton_update: ``None`` (additive increments) or a callable ``update(du)``.
        form_compiler_options, jit_options: passed to ``dolfinx.fem.form`` (may be ``None``).
        residual_jit_options: optional; ``jit_options`` for the residual of the Newton loop alone.
    """

    w: fem.Function
    bcs: list
    newton_update: Callable[[PETSc.Vec], None] | None
    form_compiler_options: dict | None
    jit_options: dict | None

    def internal_form(self, w: ufl.core.expr.Expr) -> ufl.Form:
        """Virtual work of the internal forces at the state expression ``w``."""

    def mass_form(self, w: ufl.core.expr.Expr, a: ufl.core.expr.Expr) -> ufl.Form | None:
        """Virtual work of the inertia ``M(w) a`` (linear in ``a``); ``None`` if massless."""

    def gyroscopic_form(self, w: ufl.core.expr.Expr, v: ufl.core.expr.Expr) -> ufl.Form | None:
        """Velocity-dependent inertia (e.g. ``omega x J omega``), or ``None``."""

    def external_form(self) -> ufl.Form | None:
        """Virtual work of distributed loads at the model's current load time, or ``None``."""

    def add_point_loads(self, rhs: PETSc.Vec) -> None:
        """Add point loads at the current load time to the owned entries of ``rhs = -R``.

        A model whose point loads depend on the state may also define ``add_point_stiffness(A)``
        (optional): it is passed to the solver as its ``jacobian_hook``.
        """

    def has_applied_loads(self) -> bool:
        """Whether the model has any load besides the coupling's contact loads (energy books)."""

    def add_applied_loads(self, rhs: PETSc.Vec) -> None:
        """Add the point loads of :meth:`add_point_loads` without the contact loads (energy books)."""

    def set_time(self, t: float, load_time: float) -> None:
        """Set prescribed motions (Dirichlet values) to time ``t`` and loads to ``load_time``."""

    def accept_step(self) -> None:
        """Called once a step has converged (multiplicative updates, resetting increments).

        Before it, a dynamic integrator calls the model's optional ``transport_rates(v, a)``
        (e.g. to turn angular rates into the new frame of a multiplicative rotation update).
        """

    def save_state(self) -> Any:
        """The model's own history (e.g. rotations at quadrature points), as copies."""

    def restore_state(self, state: Any) -> None:
        """Return to :meth:`save_state`."""


@dataclass(frozen=True)
class Rayleigh:
    """Rayleigh damping ``C = alpha M + beta K`` [1/s and s]."""

    alpha: float = 0.0
    beta: float = 0.0

    def __post_init__(self) -> None:
        for name in ("alpha", "beta"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"given damping {name}={v!r}, expected a finite number >= 0")

    @property
    def active(self) -> bool:
        """Whether any damping is on."""
        return self.alpha > 0 or self.beta > 0


def make_solver(kind: SolverKind, F: ufl.Form, model: StructuralModel, options: NewtonOptions | None,
                prefix: str) -> NewtonSolver:
    """The solver for ``kind``: full Newton, modified Newton, or the factor-once linear solver."""
    if kind not in ("newton", "modified", "linear"):
        raise ConfigError(f"given solver {kind!r}, expected one of newton, modified, linear")
    opts = options or NewtonOptions()
    if kind == "modified" and not opts.modified:
        opts = NewtonOptions(**{**opts.__dict__, "modified": True})
    cls = LinearSolver if kind == "linear" else NewtonSolver
    pick = getattr(model, "solver_class", None)  # optional: a model's own subclass (a fast path)
    cls = cls if pick is None else pick(cls)
    return cls(F, model.w, model.bcs, options=opts, rhs_hook=model.add_point_loads,
               update=model.newton_update, jacobian_hook=getattr(model, "add_point_stiffness", None),
               form_compiler_options=model.form_compiler_options,
               jit_options=model.jit_options,
               residual_jit_options=getattr(model, "residual_jit_options", None), prefix=prefix)


def _stiffness_times(model: StructuralModel, w_state, direction) -> ufl.Form:
    """``K(w_state) direction`` as a form: the derivative of the internal forces along ``direction``."""
    from ufl.algorithms import expand_derivatives

    V = model.w.function_space
    z = fem.Function(V, name="rayleigh_state")
    d = fem.Function(V, name="rayleigh_direction")
    form = expand_derivatives(ufl.derivative(model.internal_form(z), z, d))
    return ufl.replace(form, {z: w_state, d: direction})


def _check_dt(dt: float) -> float:
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ConfigError(f"given dt={dt!r}, expected a positive finite number")
    return float(dt)


class _Integrator:
    """Common state of the integrators: time, step counter, ``w_n``, the solver."""

    def __init__(self, model: StructuralModel, dt: float, t0: float = 0.0) -> None:
        self.model = model
        self.dt = _check_dt(dt)
        self.t = float(t0)
        self.step_index = 0
        V = model.w.function_space
        self.w_n = fem.Function(V, name="w_n")
        self.w_n.x.array[:] = model.w.x.array
        self.solver: NewtonSolver

    #: the load factor found by path following (:class:`~.arc_length.ArcLength`); None otherwise
    load_factor: float | None = None
    #: the work of the applied loads and of the damping (:mod:`.work_books`); None: not booked
    books: WorkBooks | None = None

    def _solve_step(self, t_new: float, load_time: float) -> NewtonResult:
        self.solver.step_start = self.w_n.x.petsc_vec  # for a test against the step (reference="step")
        self.model.set_time(t_new, load_time)
        try:
            return self.solver.solve(step=self.step_index + 1)
        except DivergenceError:
            self.model.set_time(self.t, self.t)
            raise

    @property
    def counters(self) -> dict[str, int]:
        """Work done by the solver so far (Jacobians, factorizations, residuals, solves)."""
        s = self.solver
        return {"jacobian": s.n_jacobian, "factor": s.n_factor, "residual": s.n_residual,
                "solve": s.n_solve}


class _Dynamic(_Integrator):
    """Generalized-alpha family (Newmark when ``alpha_m = alpha_f = 0``); see the module docstring."""

    def __init__(self, model: StructuralModel, dt: float, *, beta: float, gamma: float, alpha_m: float,
                 alpha_f: float, rayleigh: Rayleigh | None = None, solver: SolverKind = "newton",
                 options: NewtonOptions | None = None, t0: float = 0.0,
                 initial_acceleration: Literal["solve", "zero"] = "solve",
                 predictor: Predictor = "none") -> None:
        super().__init__(model, dt, t0)
        #: the first Newton iterate of a step (:mod:`.predictors`); the steps whose predicted
        #: solve failed and were solved again from ``w_n``
        self.predictor = check_predictor(predictor)
        self.predictor_failures = 0
        if not (0 < beta <= 1 and 0 < gamma <= 1.5):
            raise ConfigError(f"given beta={beta!r}, gamma={gamma!r}, "
                              "expected 0 < beta <= 1 and 0 < gamma <= 1.5")
        self.beta, self.gamma, self.alpha_m, self.alpha_f = float(beta), float(gamma), alpha_m, alpha_f
        self.rayleigh = rayleigh or Rayleigh()
        V = model.w.function_space
        self.v_n = fem.Function(V, name="velocity")
        self.a_n = fem.Function(V, name="acceleration")
        msh = V.mesh
        self._c = {k: fem.Constant(msh, 0.0) for k in ("c0", "c1", "c2", "cv0", "cv1")}
        self._set_coefficients()
        w, wn, vn, an = model.w, self.w_n, self.v_n, self.a_n
        c = self._c
        dw = w - wn
        a_new = c["c0"] * dw - c["c1"] * vn - c["c2"] * an
        v_new = vn + c["cv0"] * an + c["cv1"] * a_new
        am, af = alpha_m, alpha_f
        a_m = a_new if am == 0 else (1 - am) * a_new + am * an
        v_f = v_new if af == 0 else (1 - af) * v_new + af * vn
        w_f = w if af == 0 else wn + (1 - af) * dw
        F = model.internal_form(w_f)
        mass = model.mass_form(w_f, a_m)
        if mass is not None:
            F = F + mass
        gyro = model.gyroscopic_form(w_f, v_f)
        if gyro is not None:
            F = F + gyro
        if self.rayleigh.alpha > 0 and mass is not None:
            F = F + self.rayleigh.alpha * model.mass_form(w_f, v_f)
        if self.rayleigh.beta > 0:
            F = F + self.rayleigh.beta * _stiffness_times(model, w_f, v_f)
        ext = model.external_form()
        if ext is not None:
            F = F - ext
        self.residual_form = F
        self.solver = make_solver(solver, F, model, options, prefix=f"gipsy_dyn{id(self)}_")
        damping = None
        if self.rayleigh.alpha > 0 and mass is not None:
            damping = self.rayleigh.alpha * model.mass_form(model.w, vn)
        if self.rayleigh.beta > 0:
            stiff = self.rayleigh.beta * _stiffness_times(model, model.w, vn)
            damping = stiff if damping is None else damping + stiff
        self.books = WorkBooks(model, damping, vn, acceleration=self.a_n, reactions=True)
        if initial_acceleration == "solve":
            self.solve_initial_acceleration()
        elif initial_acceleration != "zero":
            raise ConfigError(f"given initial_acceleration={initial_acceleration!r}, expected solve or zero")

    def _set_coefficients(self) -> None:
        b, g, dt = self.beta, self.gamma, self.dt
        vals = {"c0": 1 / (b * dt * dt), "c1": 1 / (b * dt), "c2": 1 / (2 * b) - 1,
                "cv0": dt * (1 - g), "cv1": dt * g}
        for k, v in vals.items():
            self._c[k].value = v

    def set_dt(self, dt: float) -> None:
        """Change the time step (the next step refactorizes)."""
        self.dt = _check_dt(dt)
        self._set_coefficients()
        self.solver.invalidate()

    def solve_initial_acceleration(self) -> None:
        """Solve ``M a_0 = f_ext(t0) - f_int(w_0) - gyro(w_0, v_0)`` (rows of supports: 0).

        Done at construction with ``initial_acceleration="solve"``; call it again after setting an
        initial velocity or displacement by hand.
        """
        m = self.model
        V = m.w.function_space
        mass = m.mass_form(m.w, ufl.TrialFunction(V))
        if mass is None:
            return
        rhs = m.internal_form(m.w)
        gyro = m.gyroscopic_form(m.w, self.v_n)
        if gyro is not None:
            rhs = rhs + gyro
        ext = m.external_form()
        if ext is not None:
            rhs = rhs - ext
        kw = dict(form_compiler_options=m.form_compiler_options, jit_options=m.jit_options)
        a_form, L_form = fem.form(mass, **kw), fem.form(rhs, **kw)
        m.set_time(self.t, self.t)
        A = fem_petsc.assemble_matrix(a_form, bcs=m.bcs)
        A.assemble()
        b = fem_petsc.assemble_vector(L_form)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        b.scale(-1.0)  # after the reverse scatter: VecScale leaves ghost entries alone
        m.add_point_loads(b)
        fem_petsc.set_bc(b, m.bcs, x0=m.w.x.petsc_vec, alpha=0.0)
        ksp = make_lu_solver(V.mesh.comm, A, prefix=f"gipsy_a0_{id(self)}_")
        ksp.solve(b, self.a_n.x.petsc_vec)
        self.a_n.x.scatter_forward()
        for obj in (ksp, A, b):
            obj.destroy()

    def step(self) -> NewtonResult:
        """Advance by ``dt``; raise DivergenceError (state unchanged) if the solve fails."""
        t_new = self.t + self.dt
        self.books.begin(self.t)
        w = self.model.w.x.array
        predicted = predicted_increment(self.predictor, self.v_n.x.array, self.a_n.x.array, self.dt,
                                        self.beta, w)
        if predicted:
            w += self.w_n.x.array  # w = w_n + dw_pred (ghosts included: the arrays are local)
        try:
            result = self._solve_step(t_new, t_new - self.alpha_f * self.dt)
        except DivergenceError:
            w[:] = self.w_n.x.array  # the last converged state, not the predictor
            if not predicted:
                raise
            # a rough acceleration (a sudden load, a set initial state) can throw the predictor
            # far off: the step is solved again from w_n
            self.predictor_failures += 1
            result = self._solve_step(t_new, t_new - self.alpha_f * self.dt)
        c = {k: float(v.value) for k, v in self._c.items()}
        w, wn, vn, an = (f.x.array for f in (self.model.w, self.w_n, self.v_n, self.a_n))
        a_new = c["c0"] * (w - wn) - c["c1"] * vn - c["c2"] * an
        vn += c["cv0"] * an + c["cv1"] * a_new
        an[:] = a_new
        self.books.end(t_new, w - wn)
        transport = getattr(self.model, "transport_rates", None)
        if transport is not None:  # optional: rates of rotations carried to the new frame
            transport(self.v_n, self.a_n)
        self.model.accept_step()
        wn[:] = self.model.w.x.array
        self.t = t_new
        self.step_index += 1
        return result

    def save_state(self) -> dict:
        """A complete in-memory snapshot (unknown, history, time, model state)."""
        return {"t": self.t, "step": self.step_index, "dt": self.dt,
                "w": self.model.w.x.array.copy(), "w_n": self.w_n.x.array.copy(),
                "v": self.v_n.x.array.copy(), "a": self.a_n.x.array.copy(),
                "model": self.model.save_state(), **self.books.save()}

    def restore_state(self, state: dict) -> None:
        """Return to a snapshot of :meth:`save_state`."""
        self.t, self.step_index = state["t"], state["step"]
        if state["dt"] != self.dt:
            self.set_dt(state["dt"])
        self.model.w.x.array[:] = state["w"]
        self.w_n.x.array[:] = state["w_n"]
        self.v_n.x.array[:] = state["v"]
        self.a_n.x.array[:] = state["a"]
        self.books.restore(state)
        self.model.restore_state(state["model"])
        self.model.set_time(self.t, self.t)


class Newmark(_Dynamic):
    """Implicit Newmark; default average acceleration (``beta = 1/4``, ``gamma = 1/2``).

    Args:
        model: a :class:`StructuralModel`.
        dt: time step [s].
        beta, gamma: Newmark's parameters.
        rayleigh: :class:`Rayleigh` damping.
        solver: ``"newton"`` (full), ``"modified"`` or ``"linear"`` (factor once; linear models).
        options: :class:`~.newton.NewtonOptions`.
        t0: initial time.
        initial_acceleration: ``"solve"`` (``M a0 = f(t0)``) or ``"zero"``.
        predictor: the first Newton iterate of a step, ``"none"`` (``w_n``),
            ``"constant_acceleration"`` or ``"explicit_newmark"`` (:mod:`.predictors`).
    """

    def __init__(self, model: StructuralModel, dt: float, *, beta: float = 0.25, gamma: float = 0.5,
                 **kw: Any) -> None:
        super().__init__(model, dt, beta=beta, gamma=gamma, alpha_m=0.0, alpha_f=0.0, **kw)


class GeneralizedAlpha(_Dynamic):
    """Chung-Hulbert generalized-alpha with spectral radius ``rho_inf`` in [0, 1] at infinite frequency.

    ``alpha_m = (2 rho - 1)/(rho + 1)``, ``alpha_f = rho/(rho + 1)``,
    ``gamma = 1/2 - alpha_m + alpha_f``, ``beta = (1 - alpha_m + alpha_f)^2 / 4``: second order,
    unconditionally stable. Other arguments as :class:`Newmark`.
    """

    def __init__(self, model: StructuralModel, dt: float, *, rho_inf: float = 0.9, **kw: Any) -> None:
        if not (isinstance(rho_inf, int | float) and 0 <= rho_inf <= 1):
            raise ConfigError(f"given rho_inf={rho_inf!r}, expected a number in [0, 1]")
        am = (2 * rho_inf - 1) / (rho_inf + 1)
        af = rho_inf / (rho_inf + 1)
        super().__init__(model, dt, beta=0.25 * (1 - am + af) ** 2, gamma=0.5 - am + af,
                         alpha_m=am, alpha_f=af, **kw)


class QuasiStatic(_Integrator):
    """Load stepping: ``internal(w) = external(t)`` at ``t = t0 + dt, t0 + 2 dt, ...`` (no inertia).

    ``t`` is the load parameter the model's ramps read (a pseudo-time). Each step of ``dt`` is
    taken in sub-steps of ``h`` (automatic load control):

    - a sub-step whose Newton solve fails is halved and retried from the last converged state,
      down to ``h_min = dt / 2**max_cutbacks``; failing there raises DivergenceError (one line: the
      step, the load parameter, the last three residuals) with every attempt's iterations in its
      ``history``;
    - after ``grow_after`` sub-steps in a row that each converged in at most ``easy_iterations``
      iterations, ``h`` doubles, up to ``dt``; the next step starts with the last ``h``.

    With the defaults (``max_cutbacks=0``) every step is one solve of ``dt``. With ``extrapolate``
    (default) Newton starts from the last sub-step's increment scaled to the new one
    (``w_n + dw_prev h/h_prev``; for a per-step rotation increment that is "the same incremental
    rotation again"), which saves iterations on smooth load paths. :attr:`substeps` records
    ``(t, h, iterations)`` of the last step's converged sub-steps.
    """

    def __init__(self, model: StructuralModel, dt: float, *, solver: SolverKind = "newton",
                 options: NewtonOptions | None = None, t0: float = 0.0, max_cutbacks: int = 0,
                 grow_after: int = 3, easy_iterations: int = 5, extrapolate: bool = True) -> None:
        super().__init__(model, dt, t0)
        for name, v, low in (("max_cutbacks", max_cutbacks, 0), ("grow_after", grow_after, 1),
                             ("easy_iterations", easy_iterations, 1)):
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= low):
                raise ConfigError(f"given {name}={v!r}, expected an integer >= {low}")
        self.max_cutbacks = max_cutbacks
        self.grow_after = grow_after
        self.easy_iterations = easy_iterations
        self.extrapolate = bool(extrapolate)
        self._dw: np.ndarray | None = None
        self._h_prev = 0.0
        self.h = self.dt  # the sub-step the next step starts with
        self._easy = 0
        self.substeps: list[tuple[float, float, int]] = []
        F = model.internal_form(model.w)
        ext = model.external_form()
        if ext is not None:
            F = F - ext
        self.residual_form = F
        self.solver = make_solver(solver, F, model, options, prefix=f"gipsy_qs{id(self)}_")
        self.books = WorkBooks(model, reactions=True)

    def set_dt(self, dt: float) -> None:
        """Change the load step (the Jacobian does not depend on it: no refactorization)."""
        self.dt = _check_dt(dt)
        self.h = min(self.h, self.dt)

    def _one(self, t_new: float) -> NewtonResult:
        h = t_new - self.t
        w = self.model.w.x.array
        self.books.begin(self.t)
        motion = getattr(self.model, "motion", None)  # a support motion that turns: no extrapolation
        if self.extrapolate and self._dw is not None and self._h_prev > 0 and (
            not motion or motion.extrapolates(self.t, h, self._h_prev)
        ):
            w[:] = self.w_n.x.array + self._dw * (h / self._h_prev)
        try:
            result = self._solve_step(t_new, t_new)
        except DivergenceError:
            w[:] = self.w_n.x.array  # the last converged state, not the predictor
            raise
        self._dw = w - self.w_n.x.array
        self._h_prev = h
        self.books.end(t_new, self._dw)
        self.model.accept_step()
        self.w_n.x.array[:] = self.model.w.x.array
        self.t = t_new
        return result

    def step(self) -> NewtonResult:
        """Advance the load parameter by ``dt`` in sub-steps (cut and grown; see the class)."""
        target = self.t + self.dt
        h_min = self.dt / 2**self.max_cutbacks
        h = min(self.h, self.dt) if self.max_cutbacks > 0 else self.dt
        iterations = 0
        self.substeps = []
        tried: list[dict] = []  # every attempt's iterations, for the history of a failure
        end = 1e-12 * max(1.0, abs(target))
        while True:
            t_new = target if target - (self.t + h) <= end else self.t + h
            h_used = t_new - self.t
            try:
                res = self._one(t_new)
            except DivergenceError as err:
                reason, hist = getattr(self.solver, "last_failure", (str(err), err.history))
                tried += [{"t": t_new, "h": h_used, **it} for it in hist]
                if h <= h_min * (1 + 1e-9):
                    cut = f", the smallest allowed: dt/2^{self.max_cutbacks}" if self.max_cutbacks else ""
                    raise DivergenceError(
                        f"Newton failed in load step {self.step_index + 1} at load parameter "
                        f"t = {t_new:.6g} (sub-step {h_used:.3g}{cut}): {failure_text(reason, hist)}",
                        step=self.step_index + 1, history=tried) from None
                h *= 0.5
                self._easy = 0
                continue
            iterations += res.iterations
            tried += [{"t": t_new, "h": h_used, **it} for it in res.history]
            self.substeps.append((t_new, h_used, res.iterations))
            self._easy = self._easy + 1 if res.iterations <= self.easy_iterations else 0
            if self.max_cutbacks > 0 and self._easy >= self.grow_after and h < self.dt:
                h = min(2.0 * h, self.dt)
                self._easy = 0
            if t_new == target:
                break
        self.t = target
        self.h = h
        self.step_index += 1
        res.iterations = iterations
        return res

    def save_state(self) -> dict:
        """A complete in-memory snapshot."""
        return {"t": self.t, "step": self.step_index, "w": self.model.w.x.array.copy(),
                "w_n": self.w_n.x.array.copy(), "model": self.model.save_state(),
                "dw": None if self._dw is None else self._dw.copy(), "h_prev": self._h_prev,
                "h": self.h, "easy": self._easy, **self.books.save()}

    def restore_state(self, state: dict) -> None:
        """Return to a snapshot of :meth:`save_state`."""
        self.t, self.step_index = state["t"], state["step"]
        self.model.w.x.array[:] = state["w"]
        self.w_n.x.array[:] = state["w_n"]
        self._dw = None if state["dw"] is None else state["dw"].copy()
        self._h_prev = state["h_prev"]
        self.h, self._easy = state.get("h", self.dt), state.get("easy", 0)
        self.books.restore(state)
        self.model.restore_state(state["model"])
        self.model.set_time(self.t, self.t)
