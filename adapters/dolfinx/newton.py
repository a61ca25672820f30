# SPDX-License-Identifier: GPL-3.0-or-later
"""The shared Newton loop on dolfinx's low-level assembly (beam and shell).

One :class:`NewtonSolver` is built per problem, once: the residual form ``F`` and its Jacobian ``J``
are compiled at construction, the matrix, the vectors and the KSP (``preonly`` + LU with MUMPS) are
created then and reused by every :meth:`NewtonSolver.solve`. It only uses ``assemble_matrix``,
``assemble_vector``, ``apply_lifting`` and ``DirichletBC.set`` (stable across dolfinx 0.9 and 0.10).
A model may switch the LU to PETSc's own (:meth:`NewtonSolver.use_factor_solver`), which is much
cheaper than MUMPS for a small serial system (a beam).

The residual's per-iteration work is kept to what changes: the prescribed values ``g`` are read
from the conditions once per solve (they do not change within it), ``g - w`` once per iteration
into a preallocated array (it gives both the lifting test and the Dirichlet rows of the
right-hand side), and the lifting ``-J (g - w)`` is assembled only when ``g - w`` is not exactly
zero on some Dirichlet dof (a clamp after its first step: the lifting would add exact zeros).

Each iteration solves ``J du = -R(w)`` (with ``du = g - w`` on Dirichlet dofs, so prescribed values
are reached in the first iteration), then applies the increment (additively by default, or through
a model's ``update`` hook). Convergence needs BOTH

* the increment norm: ``||du_k|| <= rtol * ||du_0||`` (or ``<= atol``), and
* the energy norm: ``|du_k . R_k| <= etol * |du_0 . R_0|`` (or ``<= eatol``),

so it never waits on the raw residual, which stalls at round-off. With ``reference="step"`` both
are measured against the step's own increment ``w - w_n`` instead of the first increment (with
a floor for a step that barely moves; :mod:`.step_test`): the test to use when a predictor
starts the step near its answer, since ``du_0`` is then the predictor's error. The integrator
tells the solver ``w_n`` (:attr:`NewtonSolver.step_start`); without it, the value at the start
of the solve is taken. A solve that starts at equilibrium
(only round-off left: the increment below ``atol``) is converged from its second iteration when its
energy norm is below ``etol`` times the largest first energy norm of any solve so far. With
``modified=True`` the factorization is kept across iterations and across solves; it is renewed when
the contraction rate ``||du_k|| / ||du_{k-1}||`` exceeds ``refactor_rate`` (and at the first
iteration after :meth:`NewtonSolver.invalidate`). An increment computed with a stale factorization
that is more than ``reject_rate`` times the previous one (or not finite) is rejected, not applied:
the iteration is repeated from the same state with a fresh Jacobian (it is marked ``rejected`` in
the history). On failure (max iterations, a non-finite norm, a failed factorization) the unknown is
put back to its value at the start of :meth:`NewtonSolver.solve` and
:class:`gipsy_cosim.errors.DivergenceError` is raised with the step and the iteration history (its
message is one line: the reason and the last three energy norms; the whole history is on the
exception, and ``gipsy run`` writes it to the output folder).

Hooks (all optional, all collective):

``rhs_hook(rhs)``
    called with the right-hand side ``rhs = -R`` after assembly and the ghost update, before the
    Dirichlet rows are set: add point loads to the OWNED entries (``rhs.array`` is the owned part).
``update(du)``
    apply the increment ``du`` (a PETSc vector, ghosts up to date) to the unknown; default
    ``w += du``. A model with a multiplicative update supplies its own.
``on_increment(k)``
    called after each applied increment (iteration ``k``), e.g. to refresh derived quantities.
``jacobian_hook(A)``
    called after ``J`` is assembled (and flushed) and before ``A.assemble()``: add the stiffness of
    point loads that depend on the state (e.g. the moment of a fixed-axis point moment) with
    ``A.setValuesLocal(..., addv=ADD)``.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import ufl
from petsc4py import PETSc

from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from gipsy_cosim.errors import DivergenceError
from gipsy_dolfinx.step_test import StepReference

__all__ = [
    "NewtonOptions",
    "NewtonResult",
    "NewtonSolver",
    "make_lu_solver",
    "null_pivots",
    "FactorSolver",
    "failure_text",
]

#: the sparse LU behind the KSP: MUMPS (parallel, null-pivot detection) or PETSc's own (serial only;
#: a zero pivot fails the factorization, which the KSP reports as a negative converged reason)
FactorSolver = Literal["mumps", "petsc"]


@dataclass(frozen=True)
class NewtonOptions:
    """Settings of :class:`NewtonSolver` (defaults: full Newton to 1e-8).

    Attributes:
        rtol: increment norm relative to the first increment of the solve.
        etol: energy norm ``|du.R|`` relative to the first one of the solve.
        atol: absolute floor of the increment norm (a solve that starts converged stops at once).
        eatol: absolute floor of the energy norm.
        max_it: iterations before giving up.
        modified: reuse the factorization across iterations and solves (modified Newton).
        refactor_rate: with ``modified``, refactor when ``||du_k||/||du_{k-1}||`` exceeds this.
        reject_rate: with ``modified``, an increment from a stale factorization larger than this
            times the previous one is rejected and redone with a fresh Jacobian.
        divergence_limit: give up when ``||du_k|| > divergence_limit * ||du_0||``.
        reference: ``"first"``: rtol and etol are relative to the first increment and energy of
            the solve; ``"step"``: to the step's own increment ``w - w_n`` and its energy
            (:mod:`.step_test`), so that a predicted step may converge at its first increment.
        step_floor: with ``reference="step"``, a step is measured against at least this fraction
            of the largest step so far.
    """

    rtol: float = 1e-8
    etol: float = 1e-8
    atol: float = 1e-13
    eatol: float = 1e-24
    max_it: int = 30
    modified: bool = False
    refactor_rate: float = 0.3
    reject_rate: float = 2.0
    divergence_limit: float = 1e8
    reference: Literal["first", "step"] = "first"
    step_floor: float = 1e-3

    def __post_init__(self) -> None:
        from gipsy_cosim.errors import ConfigError

        if self.reference not in ("first", "step"):
            raise ConfigError(f"given reference={self.reference!r}, expected first or step")
        for name in ("rtol", "etol", "atol", "eatol", "refactor_rate", "reject_rate", "divergence_limit",
                     "step_floor"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"given {name}={v!r}, expected a positive finite number")
        if not (isinstance(self.max_it, int) and self.max_it >= 1):
            raise ConfigError(f"given max_it={self.max_it!r}, expected an integer >= 1")


@dataclass
class NewtonResult:
    """What a solve did: iterations, whether a new factorization was made, and the history.

    ``history`` holds one dict per iteration: ``it``, ``du`` (increment norm), ``energy``
    (``|du.R|``), ``refactored`` (a new factorization was used for that iteration).
    """

    iterations: int
    factorizations: int
    history: list[dict] = field(default_factory=list)


def make_lu_solver(comm, A: PETSc.Mat, prefix: str, solver: FactorSolver = "mumps") -> PETSc.KSP:
    """A KSP ``preonly`` + LU on ``A`` (created once; reused for every solve).

    With MUMPS (the default) its null-pivot detection (ICNTL(24)) is on, so that
    :func:`null_pivots` can tell a singular matrix (a structure without enough supports) instead
    of returning a huge solution. ``solver="petsc"`` takes PETSc's own sparse LU (serial only):
    for a small system (a beam: a few hundred unknowns) a factorization and a back-substitution
    cost a tenth of MUMPS'; a zero pivot makes the solve fail with a negative converged reason.
    """
    if solver not in ("mumps", "petsc"):
        raise ValueError(f"given factor solver {solver!r}, expected mumps or petsc")
    if solver == "petsc" and comm.size > 1:
        raise ValueError(f"given factor solver petsc on {comm.size} ranks, expected mumps (petsc is serial)")
    ksp = PETSc.KSP().create(comm)
    ksp.setOptionsPrefix(prefix)
    ksp.setOperators(A)
    ksp.setType(PETSc.KSP.Type.PREONLY)
    pc = ksp.getPC()
    pc.setType(PETSc.PC.Type.LU)
    pc.setFactorSolverType(solver)
    ksp.setFromOptions()
    if solver == "mumps":
        pc.setFactorSetUpSolverType()
        pc.getFactorMatrix().setMumpsIcntl(24, 1)
    return ksp


def null_pivots(ksp: PETSc.KSP) -> int:
    """Null pivots MUMPS found in the last factorization of ``ksp`` (0 if it cannot tell)."""
    if ksp.getPC().getFactorSolverType() != "mumps":
        return 0  # PETSc's LU fails the factorization on a zero pivot instead (a negative reason)
    try:
        return int(ksp.getPC().getFactorMatrix().getMumpsInfog(28))
    except (AttributeError, PETSc.Error):  # pragma: no cover - a PETSc without MUMPS info access
        return 0


def failure_text(reason: str, history: Sequence[dict]) -> str:
    """``reason; the last residuals |du.R| = a, b, c; ...``: one line, whatever the iteration count."""
    last = ", ".join(f"{h['energy']:.3e}" for h in list(history)[-3:]) or "none"
    return f"{reason}; the last residuals |du.R| = {last}; the state of the last converged step is kept"


class NewtonSolver:
    """Newton's method for ``R(w) = 0`` with forms compiled and PETSc objects created once.

    Args:
        F: the residual form (linear in the test function), ``R(w)``.
        w: the unknown; its values are the initial guess and, after a solve, the solution.
        bcs: Dirichlet conditions; their current values are imposed on ``w`` by the first increment.
        J: the Jacobian form; default ``ufl.derivative(F, w)``.
        options: :class:`NewtonOptions`.
        rhs_hook, update, on_increment, jacobian_hook: see the module docstring.
        form_compiler_options, jit_options: passed to ``dolfinx.fem.form``.
        residual_jit_options: ``jit_options`` for the residual alone (default: ``jit_options``),
            e.g. :func:`.native_kernels.residual_jit_options` for a kernel assembled at every
            iteration.
        prefix: PETSc options prefix of the KSP.

    Counters ``n_jacobian``, ``n_factor``, ``n_residual``, ``n_solve`` count the work done (for
    benchmarks); ``time_*`` are not kept here (benchmarks time whole steps).
    """

    def __init__(
        self,
        F: ufl.Form,
        w: fem.Function,
        bcs: Sequence[fem.DirichletBC] = (),
        J: ufl.Form | None = None,
        *,
        options: NewtonOptions | None = None,
        rhs_hook: Callable[[PETSc.Vec], None] | None = None,
        update: Callable[[PETSc.Vec], None] | None = None,
        on_increment: Callable[[int], None] | None = None,
        jacobian_hook: Callable[[PETSc.Mat], None] | None = None,
        form_compiler_options: dict | None = None,
        jit_options: dict | None = None,
        residual_jit_options: dict | None = None,
        prefix: str = "gipsy_newton_",
    ) -> None:
        self.w = w
        self.bcs = list(bcs)
        self.options = options or NewtonOptions()
        self.rhs_hook = rhs_hook
        self.update = update or self._additive_update
        self.on_increment = on_increment
        self.jacobian_hook = jacobian_hook
        if J is None:
            J = ufl.derivative(F, w, ufl.TrialFunction(w.function_space))
        kw = dict(form_compiler_options=form_compiler_options, jit_options=jit_options)
        #: the jit options the residual was compiled with
        self.residual_jit_options = jit_options if residual_jit_options is None else residual_jit_options
        self.F_form = fem.form(F, form_compiler_options=form_compiler_options,
                               jit_options=self.residual_jit_options)
        self.J_form = fem.form(J, **kw)
        self.A = fem_petsc.create_matrix(self.J_form)
        self.b = fem_petsc.create_vector(self.F_form)
        self.du = w.x.petsc_vec.duplicate()  # ghosted like w, so hooks may read ghost entries
        self.x = w.x.petsc_vec
        self._backup = self.x.duplicate()
        comm = w.function_space.mesh.comm
        self.comm = comm
        self._ghosts = comm.size > 1  # on one rank there are no ghosts: their updates are no-ops
        self.prefix = prefix
        self.factor_solver: FactorSolver = "mumps"
        self.ksp = make_lu_solver(comm, self.A, prefix)
        # Dirichlet data, built once: the values g - w of every condition go into _gw (local
        # array with ghosts); the lifting is needed where they are not zero
        self._gw = np.zeros_like(w.x.array)
        self._g = np.zeros_like(w.x.array)  # the prescribed values g at the Dirichlet dofs
        dofs = [bc.dof_indices() for bc in self.bcs]
        self._bc_all = np.unique(np.concatenate([d for d, _ in dofs])) if dofs else np.zeros(0, np.int32)
        self._bc_owned = (np.unique(np.concatenate([d[:n] for d, n in dofs])) if dofs
                          else np.zeros(0, np.int32))
        self._factored = False
        self._fresh = False
        self._last_saved: tuple[dict, int] | None = None  # (snapshot, n_jacobian when taken)
        self.n_jacobian = self.n_factor = self.n_residual = self.n_solve = 0
        self._e_scale = 0.0  # the largest first energy norm of any solve: the problem's scale
        #: w_n, the last converged state, for ``reference="step"`` (set by the integrator)
        self.step_start: PETSc.Vec | None = None
        self._step = (StepReference(self.x, self.A, self.options.step_floor)
                      if self.options.reference == "step" else None)
        if self._step is not None and not self.options.modified:
            self._step.window = 0  # rates are learned for a kept factorization only

    # -- pieces -----------------------------------------------------------------------------
    def use_factor_solver(self, solver: FactorSolver) -> None:
        """Factorize with ``solver`` from now on (a new KSP; the next solve refactorizes)."""
        if solver == self.factor_solver:
            return
        ksp = make_lu_solver(self.comm, self.A, self.prefix, solver)
        self.ksp.destroy()
        self.ksp = ksp
        self.factor_solver = solver
        self._factored = False

    def _additive_update(self, du: PETSc.Vec) -> None:
        self.x.axpy(1.0, du)
        if self._ghosts:
            self.x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)

    def _read_bc_values(self) -> None:
        """``g`` of every condition into :attr:`_g` (in order: a later condition wins, as in set_bc)."""
        for bc in self.bcs:
            bc.set(self._g, None, 1.0)

    def assemble_rhs(self, bc_values: bool = True) -> PETSc.Vec:
        """Assemble ``rhs = -R(w)`` with the Dirichlet rows set to ``g - w``; return it.

        ``bc_values=False`` reuses the prescribed values read at the last call (within a solve).
        """
        b = self.b
        x = self.w.x.array  # the local array of w, ghosts included (the memory of self.x)
        gw = self._gw
        if bc_values:
            self._read_bc_values()
        bc = self._bc_all
        # what set_bc(b, bcs, x0=w, alpha=1) would write, alpha * (g - w) with alpha = 1: g - w
        gw[bc] = self._g[bc] - x[bc]
        lift = bool(np.any(gw[bc]))
        with b.localForm() as bl:
            arr = bl.array_w
            arr[:] = 0.0
            fem.assemble_vector(arr, self.F_form)
            # b = F + J (g - w) on the free rows (skipped when g - w is exactly zero), then -b;
            # scale only after the reverse scatter, since VecScale does not touch the ghost entries
            if lift:
                fem.apply_lifting(arr, [self.J_form], bcs=[self.bcs], x0=[x], alpha=-1.0)
        if self._ghosts:
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        b.scale(-1.0)
        if self.rhs_hook is not None:
            self.rhs_hook(b)
        if self._bc_owned.size:
            b.array_w[self._bc_owned] = gw[self._bc_owned]
        self.n_residual += 1
        return b

    def assemble_jacobian(self) -> None:
        """Assemble ``J`` at the current ``w`` (the next solve refactorizes)."""
        self.A.zeroEntries()
        fem_petsc.assemble_matrix(self.A, self.J_form, bcs=self.bcs)
        if self.jacobian_hook is not None:
            self.A.assemble(PETSc.Mat.AssemblyType.FLUSH)
            self.jacobian_hook(self.A)
        self.A.assemble()
        self.n_jacobian += 1
        self._factored = True  # the KSP notices the new matrix state and refactorizes
        self._fresh = True  # the next solve factorizes: check it for null pivots
        self.n_factor += 1

    def invalidate(self) -> None:
        """Force a new Jacobian and factorization at the next iteration (e.g. after a new dt)."""
        self._factored = False

    def save_factorization(self) -> dict | None:
        """The matrix behind the kept factorization (modified Newton), for :meth:`restore_factorization`.

        A modified-Newton solve starts from the factorization of an earlier solve, so a snapshot of
        the unknowns alone does not say how the next steps go; with this one, a restored run
        factorizes the same matrix again and repeats the original bit for bit. ``None`` for full
        Newton and the linear solver (their next solve does not depend on earlier ones) and before
        the first factorization. The values are this rank's rows (local CSR, global columns).
        """
        if not (self.options.modified and self._factored):
            return None
        indptr, cols, vals = self.A.getValuesCSR()
        saved = {"indptr": indptr, "cols": cols, "values": vals}
        self._last_saved = (saved, self.n_jacobian)
        return saved

    def restore_factorization(self, saved: dict | None) -> None:
        """Return to :meth:`save_factorization` (``None``: the next solve makes a new Jacobian).

        Nothing is done when this solver made that snapshot and has assembled no Jacobian since (an
        in-memory restore within the same steps, e.g. coupling iterations). Otherwise the values
        are put back into the matrix, which the next solve factorizes.
        """
        if not self.options.modified:
            return
        if saved is None:
            self._factored = False
            return
        last = self._last_saved
        if self._factored and last is not None and last[0] is saved and last[1] == self.n_jacobian:
            return
        start, end = self.A.getOwnershipRange()
        rows = np.arange(start, end, dtype=PETSc.IntType)
        self.A.setValuesIJV(saved["indptr"], saved["cols"], saved["values"], rowmap=rows)
        self.A.assemble()
        self._factored = True
        self._fresh = True

    def _linear_solve(self, step) -> None:
        self.ksp.solve(self.b, self.du)
        self.n_solve += 1
        reason = self.ksp.getConvergedReason()
        nulls = null_pivots(self.ksp) if self._fresh else 0
        self._fresh = False
        if reason < 0 or nulls > 0:
            what = f"{nulls} null pivots" if nulls else f"KSP reason {reason}"
            raise DivergenceError(f"step {step}: the Jacobian is singular ({what}); given supports that "
                                  "leave a rigid-body motion or a mechanism free, expected enough supports",
                                  step=step, history=[])
        if self._ghosts:
            self.du.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)

    # -- the loop -------------------------------------------------------------------------
    def solve(self, step: int | str = 0) -> NewtonResult:
        """Solve ``R(w) = 0`` from the current ``w``; ``step`` only labels messages and errors."""
        o = self.options
        self.x.copy(self._backup)
        history: list[dict] = []
        du0 = e0 = None
        prev = None
        factorizations = 0
        refactor = (not o.modified) or (not self._factored)
        for k in range(o.max_it):
            self.assemble_rhs(bc_values=k == 0)
            if refactor:
                self.assemble_jacobian()
                factorizations += 1
            try:
                self._linear_solve(step)
            except DivergenceError as err:
                self._fail(step, history, str(err))
            dnorm = self.du.norm()
            energy = abs(self.du.dot(self.b))
            history.append({"it": k, "du": dnorm, "energy": energy, "refactored": bool(refactor)})
            finite = math.isfinite(dnorm) and math.isfinite(energy)
            grew = prev is not None and dnorm > o.reject_rate * prev
            if o.modified and not refactor and (not finite or grew):
                # A stale factorization gave a growing (or non-finite) increment: reject it, keep
                # the state, and retry this iteration with a Jacobian assembled here.
                history[-1]["rejected"] = True
                refactor = True
                continue
            if not finite:
                self._fail(step, history, "a non-finite increment")
            if du0 is None:
                du0, e0 = dnorm, energy
                self._e_scale = max(self._e_scale, energy)
            if dnorm > o.divergence_limit * max(du0, o.atol):
                self._fail(step, history, f"the increment grew past {o.divergence_limit:g} x the first")
            self.update(self.du)
            if self.on_increment is not None:
                self.on_increment(k)
            if self._step is not None:
                ok = self._step_converged(dnorm, energy, history)
            else:
                ok_du = dnorm <= o.atol or (k > 0 and dnorm <= o.rtol * du0)
                # a solve that starts at equilibrium (a load held, a predictor already on the path)
                # has only round-off to reduce: with the increment at the floor atol, an energy
                # below etol times the problem's scale (the largest first energy of any solve) is
                # converged too
                ok = ok_du and (energy <= o.eatol or (k > 0 and energy <= o.etol * e0)
                                or (k > 0 and dnorm <= o.atol and energy <= o.etol * self._e_scale))
            if ok:
                return NewtonResult(iterations=k + 1, factorizations=factorizations, history=history)
            if o.modified:
                rate = dnorm / prev if prev else 0.0
                refactor = prev is not None and rate > o.refactor_rate
            prev = dnorm
        self._fail(step, history, f"no convergence in {o.max_it} iterations")
        raise AssertionError("unreachable")  # pragma: no cover

    def _step_converged(self, dnorm: float, energy: float, history: list[dict]) -> bool:
        """The test of ``reference="step"`` after a correction (:mod:`.step_test`)."""
        o, ref = self.options, self._step
        start = self.step_start if self.step_start is not None else self._backup
        step_norm = ref.norm(start)  # also sets the dw that ref.energy() measures
        applied = [h["du"] for h in history if not h.get("rejected")]
        estimate = ref.estimate(applied)
        small = dnorm <= o.atol or min(dnorm, estimate) <= o.rtol * step_norm
        if not small:
            return False
        if not (energy <= o.eatol or energy <= o.etol * ref.energy()):
            return False
        ref.converged(applied, refactored=any(h["refactored"] for h in history))
        return True

    def _fail(self, step, history: list[dict], reason: str) -> None:
        self._backup.copy(self.x)
        self.x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        self._factored = False
        self.last_failure = (reason, history)
        raise DivergenceError(f"Newton failed in step {step}: {failure_text(reason, history)}",
                              step=step, history=history)

    def destroy(self) -> None:
        """Free the PETSc objects (collective)."""
        for obj in (self.ksp, self.A, self.b, self.du, self._backup):
            obj.destroy()
        if self._step is not None:
            self._step.destroy()
