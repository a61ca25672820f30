# SPDX-License-Identifier: GPL-3.0-or-later
"""Crisfield's arc-length method: static path following through limit points (snap-through).

The load factor ``lam`` on every load of the model (its loads and gravity; a model scales them
with ``set_load_scale``) becomes an unknown of each step; the step's increment ``(Dw, Dlam)`` lies
on the sphere ``Dw.Dw + psi^2 Dlam^2 q.q = dl^2`` about the last converged state, with ``q`` the
reference load vector (the external load at ``lam = 1``, at the current state) and ``psi = 1``
(spherical) or 0 (cylindrical: the displacement increment alone). Per iteration, one Jacobian
``K`` at the current ``(w, lam)`` and two solves with its factorization:
``K dR = -R(w, lam)`` and ``K dF = q``; the correction ``dR + dl dF`` takes the root ``dl`` of the
constraint's quadratic that keeps the increment closest in direction to the one so far (Crisfield
1981). The predictor follows the previous step's direction (``sign(dF.Dw_prev + psi^2 Dlam_prev
q.q)``), so the path goes on past a limit point where the load falls.

Step control: the first step's arc length makes its predictor raise ``lam`` by ``initial``; a step
that fails (no convergence, no real root) is retried from the converged state with half the arc
length, at most ``max_cutbacks`` times; after ``grow_after`` steps in a row converged in at most
``easy_iterations`` iterations the arc length doubles, up to ``max_ratio`` times the first one.
Convergence: the correction norm ``<= rtol ||Dw||`` and the energy ``|dR.R| <= etol`` times the
predictor's ``Dlam^2 q.K^-1 q`` (or below the absolute floors). The norms take every unknown as it
is (displacements and rotations together).
"""

from __future__ import annotations

import math
from typing import Any, Literal

from petsc4py import PETSc

from gipsy_cosim.errors import ConfigError, DivergenceError
from gipsy_dolfinx.integrators import StructuralModel, _Integrator, make_solver
from gipsy_dolfinx.newton import NewtonOptions, NewtonResult, failure_text

__all__ = ["ArcLength"]


class _StepFailed(Exception):
    def __init__(self, reason: str, history: list[dict]) -> None:
        super().__init__(reason)
        self.reason, self.history = reason, history


class ArcLength(_Integrator):
    """Arc-length path following (see the module docstring); one :meth:`step` is one arc step.

    Args:
        model: a :class:`~.integrators.StructuralModel` with ``set_load_scale(lam)``.
        dt: the pseudo-time of a step (the scene's time step; it does not set the load).
        options: Newton tolerances and iteration limit (:class:`~.newton.NewtonOptions`).
        shape: ``cylindrical`` (psi = 0) or ``spherical`` (psi = 1).
        initial, max_cutbacks, grow_after, easy_iterations, max_ratio: the step control.
    """

    def __init__(self, model: StructuralModel, dt: float, *, options: NewtonOptions | None = None,
                 shape: Literal["cylindrical", "spherical"] = "cylindrical", initial: float = 0.1,
                 max_cutbacks: int = 8, grow_after: int = 3, easy_iterations: int = 5,
                 max_ratio: float = 4.0, t0: float = 0.0) -> None:
        super().__init__(model, dt, t0)
        if shape not in ("cylindrical", "spherical"):
            raise ConfigError(f"given shape={shape!r}, expected cylindrical or spherical")
        if not (math.isfinite(initial) and initial > 0 and max_ratio >= 1):
            raise ConfigError(f"given initial={initial!r}, max_ratio={max_ratio!r}, expected > 0 and >= 1")
        self.psi2 = 1.0 if shape == "spherical" else 0.0
        self.initial, self.max_ratio = float(initial), float(max_ratio)
        self.max_cutbacks, self.grow_after, self.easy_iterations = max_cutbacks, grow_after, easy_iterations
        self.options = options or NewtonOptions()
        F = model.internal_form(model.w)
        ext = model.external_form()
        if ext is not None:
            F = F - ext
        self.residual_form = F
        self.solver = make_solver("newton", F, model, self.options, prefix=f"gipsy_arc{id(self)}_")
        s = self.solver
        self._q, self._b, self._dF, self._dR, self._dw = (s.du.duplicate() for _ in range(5))
        self._prev: PETSc.Vec | None = None
        self._prev_dlam = 0.0
        self.lam = 0.0
        self.dl: float | None = None
        self.dl0: float | None = None
        self._easy = 0
        self.last_iterations = 0

    def set_dt(self, dt: float) -> None:
        """Change the pseudo-time of a step (it does not change the arc length)."""
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"given dt={dt!r}, expected a positive finite number")
        self.dt = float(dt)

    @property
    def load_factor(self) -> float:
        """The load factor of the last converged step."""
        return self.lam

    # ------------------------------------------------------------------ pieces
    def _loads(self, lam: float) -> tuple[PETSc.Vec, PETSc.Vec]:
        """``(-R(w, lam), q)`` at the current state: two residual assemblies, at lam = 1 and 0."""
        s, m = self.solver, self.model
        m.set_load_scale(1.0)
        s.assemble_rhs().copy(self._q)
        m.set_load_scale(0.0)
        b0 = s.assemble_rhs()
        self._q.axpy(-1.0, b0)  # q = b(1) - b(0); its Dirichlet rows are zero
        b0.copy(self._b)
        self._b.axpy(lam, self._q)
        m.set_load_scale(lam)
        return self._b, self._q

    def _solve(self, rhs: PETSc.Vec, out: PETSc.Vec) -> None:
        s = self.solver
        s.ksp.solve(rhs, out)
        s.n_solve += 1
        if s.ksp.getConvergedReason() < 0:
            raise _StepFailed(f"the Jacobian is singular (KSP reason {s.ksp.getConvergedReason()})", [])
        if s._ghosts:
            out.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)

    def _jacobian(self, lam: float) -> None:
        self.model.set_load_scale(lam)
        self.solver.assemble_jacobian()

    def _apply(self, du: PETSc.Vec) -> None:
        self.solver.update(du)

    # ------------------------------------------------------------------ one arc step
    def _attempt(self, dl: float | None) -> tuple[float, float, int, list[dict]]:
        """One arc step of length ``dl`` (None: from ``initial``); (Dlam, dl, iterations, history)."""
        o, psi2, lam0 = self.options, self.psi2, self.lam
        dF, dR, dw = self._dF, self._dR, self._dw
        self._jacobian(lam0)
        _, q = self._loads(lam0)
        self._solve(q, dF)
        qq = psi2 * q.dot(q)
        a = dF.dot(dF) + qq
        if not (math.isfinite(a) and a > 0):
            raise _StepFailed("the reference load is zero (no load to scale)", [])
        if dl is None:
            dl = self.initial * math.sqrt(a)
            self.dl0 = dl
        dlam = dl / math.sqrt(a)
        if self._prev is not None and dF.dot(self._prev) + self._prev_dlam * qq < 0:
            dlam = -dlam
        dF.copy(dw)
        dw.scale(dlam)
        self._apply(dw)
        Dlam = dlam
        e0 = abs(dlam * dlam * dF.dot(q))
        s_du = self.solver.du
        history: list[dict] = []
        for k in range(o.max_it):
            lam = lam0 + Dlam
            self._jacobian(lam)
            b, q = self._loads(lam)
            self._solve(b, dR)
            self._solve(q, dF)
            qq = psi2 * q.dot(q)
            A = dF.dot(dF) + qq
            u_dot_u = dw.dot(dw) + 2 * dw.dot(dR) + dR.dot(dR)  # (Dw + dR).(Dw + dR)
            B = 2 * (dF.dot(dw) + dF.dot(dR)) + 2 * Dlam * qq
            C = u_dot_u + Dlam * Dlam * qq - dl * dl
            disc = B * B - 4 * A * C
            energy = abs(dR.dot(b))
            if not (math.isfinite(disc) and math.isfinite(energy)):
                raise _StepFailed("a non-finite increment", history)
            if disc < 0:
                history.append({"it": k, "du": math.nan, "energy": energy, "load_factor": lam,
                                "note": "no real root"})
                raise _StepFailed("the constraint has no real root", history)
            roots = [(-B + sgn * math.sqrt(disc)) / (2 * A) for sgn in (1.0, -1.0)]
            # the root whose new increment points most along the increment so far (Crisfield)
            dw_dR, dw_dF, dw_dw = dw.dot(dR), dw.dot(dF), dw.dot(dw)
            r = max(roots, key=lambda x: dw_dw + dw_dR + x * dw_dF + qq * Dlam * (Dlam + x))
            dR.copy(s_du)
            s_du.axpy(r, dF)
            norm = s_du.norm()
            self._apply(s_du)
            dw.axpy(1.0, s_du)
            Dlam += r
            history.append({"it": k, "du": norm, "energy": energy, "load_factor": lam0 + Dlam,
                            "refactored": True})
            ok_du = norm <= o.atol or norm <= o.rtol * dw.norm()
            ok_e = energy <= o.eatol or energy <= o.etol * max(e0, o.eatol)
            if ok_du and ok_e:
                return Dlam, dl, k + 1, history
        raise _StepFailed(f"no convergence in {o.max_it} iterations", history)

    def step(self) -> NewtonResult:
        """One arc-length step (cut when it fails, grown after easy steps; see the module)."""
        t_new = self.t + self.dt
        self.model.set_time(t_new, t_new)
        x = self.model.w.x.petsc_vec
        start = x.copy()
        dl, cuts, tried = self.dl, 0, []
        while True:
            try:
                Dlam, dl, its, history = self._attempt(dl)
                break
            except _StepFailed as err:
                start.copy(x)
                x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
                self.model.set_load_scale(self.lam)
                tried += [{"t": t_new, "h": dl or math.nan, **h} for h in err.history]
                if dl is None or cuts >= self.max_cutbacks:
                    start.destroy()
                    raise DivergenceError(
                        f"arc-length step {self.step_index + 1} failed at load factor {self.lam:.6g} "
                        f"(arc length {dl if dl is not None else math.nan:.3g} after {cuts} halvings): "
                        f"{failure_text(err.reason, err.history)}",
                        step=self.step_index + 1, history=tried) from None
                dl *= 0.5
                cuts += 1
        start.destroy()
        self.lam += Dlam
        if self._prev is None:
            self._prev = self._dw.duplicate()
        self._dw.copy(self._prev)
        self._prev_dlam = Dlam
        self.model.set_load_scale(self.lam)
        self.model.accept_step()
        self.w_n.x.array[:] = self.model.w.x.array
        self._easy = self._easy + 1 if (its <= self.easy_iterations and cuts == 0) else 0
        if self._easy >= self.grow_after and self.dl0 is not None:
            dl = min(2.0 * dl, self.max_ratio * self.dl0)
            self._easy = 0
        self.dl = dl
        self.last_iterations = its
        self.t = t_new
        self.step_index += 1
        return NewtonResult(iterations=its, factorizations=its + 1, history=history)

    def _local(self, vec: PETSc.Vec) -> Any:
        """The local array (owned and ghost entries, as ``Function.x.array``) of a ghosted vector."""
        vec.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        with vec.localForm() as loc:
            return loc.array.copy()

    def save_state(self) -> dict:
        """A complete in-memory snapshot (the path's state included; ``arc_prev`` is on the space)."""
        return {"t": self.t, "step": self.step_index, "w": self.model.w.x.array.copy(),
                "w_n": self.w_n.x.array.copy(), "model": self.model.save_state(), "lam": self.lam,
                "dl": self.dl, "dl0": self.dl0, "easy": self._easy, "prev_dlam": self._prev_dlam,
                "arc_prev": None if self._prev is None else self._local(self._prev)}

    def restore_state(self, state: dict) -> None:
        """Return to a snapshot of :meth:`save_state`."""
        self.t, self.step_index = state["t"], state["step"]
        self.model.w.x.array[:] = state["w"]
        self.w_n.x.array[:] = state["w_n"]
        self.lam, self.dl, self.dl0 = state["lam"], state["dl"], state["dl0"]
        self._easy, self._prev_dlam = state["easy"], state["prev_dlam"]
        if state["arc_prev"] is None:
            self._prev = None
        else:
            if self._prev is None:
                self._prev = self._dw.duplicate()
            with self._prev.localForm() as loc:
                loc.array[:] = state["arc_prev"]
        self.model.restore_state(state["model"])
        self.model.set_load_scale(self.lam)
        self.model.set_time(self.t, self.t)
