# SPDX-License-Identifier: GPL-3.0-or-later
"""The work of a structure's applied loads and of its Rayleigh damping, booked by its integrator.

Applied loads are every load of the model except the coupling's contact loads (those are the
interface work, booked by the coupling manager): gravity and distributed loads (the model's
``external_form``: body loads, beam line loads, shell pressures and tractions, evaluated at the
current state, so a follower pressure is taken as it acts) and point loads (``add_applied_loads``:
beam end forces and moments, shell nodal and edge loads). Over each step the work is the
trapezoidal rule on the step's increment of the unknowns::

    W += 1/2 (f(w_n, t_n) + f(w_n+1, t_n+1)) . (w_n+1 - w_n)

and the damping forces ``f_d = alpha_R M v + beta_R K(w) v`` dissipate
``D += 1/2 (f_d,n + f_d,n+1) . (w_n+1 - w_n)``. For the average-acceleration Newmark scheme and
a linear model these are exact: the step's kinetic plus strain energy change is then W - D plus
the contact loads' work to round-off. For loads that do not depend on the configuration the
trapezoidal rule is exact in any case. A beam's rotational unknowns are the step's rotation
increment, on which a moment's work is ``m . psi``.

Prescribed support motion (:mod:`.prescribed`) works on the structure through the reactions at the
moving dofs: ``r = f_int(w) + M(w) a + gyro(w, v) + f_damp(w, v) - f_ext - point loads`` there at the
step's end state (its new velocity and acceleration), and ``W += 1/2 (r_n + r_n+1) . (w_n+1 - w_n)``
over those dofs (``r_0 = 0``: the structure starts at rest and unloaded at its supports).
It is booked into ``external``, so a moving support's energy input is not seen as injected energy.

Both vectors are assembled at the start and at the end of each step (the start state is not the
last step's end for a beam's rotations, whose frame is updated between steps); a structure with no
applied load and no damping assembles nothing. Only the owned entries are summed (then reduced
over the ranks).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc

__all__ = ["WorkBooks", "booked_work"]


class WorkBooks:
    """Running sums ``external`` and ``dissipated`` [J] of one integrator (see the module docstring).

    Args:
        model: the integrator's model (``external_form``, ``add_applied_loads``, ``has_applied_loads``).
        damping: the damping forces as a form at the model's current state and the given velocity
            Function, or None without damping.
        velocity: the Function the damping form reads (the integrator's ``v_n``), or None.
        acceleration: the integrator's acceleration Function (``a_n``, updated before :meth:`end`).
        reactions: book the work of a moving support (the model's ``motion``).
    """

    def __init__(
        self, model: Any, damping: ufl.Form | None = None, velocity: fem.Function | None = None,
        acceleration: fem.Function | None = None, reactions: bool = False,
    ) -> None:
        self.model = model
        self.external = 0.0
        self.dissipated = 0.0
        kw = dict(form_compiler_options=model.form_compiler_options, jit_options=model.jit_options)
        loads = model.has_applied_loads()
        ext = model.external_form() if loads else None
        self._ext = None if ext is None else fem.form(ext, **kw)
        self._point = loads
        self._damp = None if damping is None else fem.form(damping, **kw)
        self._velocity = velocity
        V = model.w.function_space
        self._n = V.dofmap.index_map.size_local * V.dofmap.index_map_bs
        self._vec = model.w.x.petsc_vec.duplicate() if (loads or self._damp is not None) else None
        self._start: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        self._comm = V.mesh.comm
        motion = getattr(model, "motion", None)
        self._support = None
        if reactions and motion:
            dofs = np.unique(np.concatenate([m.dofs for m in motion.moving]))
            dofs = dofs[dofs < self._n]  # owned entries only
            self._support = (fem.form(_reaction_form(model, damping, velocity, acceleration), **kw), dofs,
                             model.w.x.petsc_vec.duplicate())
        self._r_prev: np.ndarray | None = None

    @property
    def active(self) -> bool:
        """Whether anything is booked (applied loads, damping or a moving support)."""
        return self._vec is not None or self._support is not None

    def _reactions(self) -> np.ndarray:
        """The reactions at the moving dofs (owned) at the current state: ``R = F - point loads``."""
        form, dofs, vec = self._support  # type: ignore[misc]
        with vec.localForm() as loc:
            loc.set(0.0)
        fem_petsc.assemble_vector(vec, form)
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        vec.scale(-1.0)
        self.model.add_point_loads(vec)  # -F + P, the solver's right-hand side
        return -vec.array[dofs]

    def _assemble(self, form: Any, point: bool) -> np.ndarray:
        vec = self._vec
        assert vec is not None
        with vec.localForm() as loc:
            loc.set(0.0)
        if form is not None:
            fem_petsc.assemble_vector(vec, form)
            vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        if point:
            self.model.add_applied_loads(vec)
        return vec.array[: self._n].copy()

    def _vectors(self, t: float) -> tuple[np.ndarray | None, np.ndarray | None]:
        f = None
        if self._ext is not None or self._point:
            self.model.set_time(t, t)
            f = self._assemble(self._ext, self._point)
        d = None if self._damp is None else self._assemble(self._damp, False)
        return f, d

    def begin(self, t: float) -> None:
        """Before a step's solve: the applied loads at (w_n, t_n) and the damping forces at v_n."""
        if self._vec is not None:
            self._start = self._vectors(t)

    def end(self, t: float, dw: np.ndarray) -> None:
        """After the solve (the velocity updated, the step not accepted yet): add the step's work.

        ``dw``: the step's increment of the unknowns (local array, ghosts included).
        """
        if not self.active:
            return
        f, d = self._vectors(t) if self._vec is not None else (None, None)
        du = dw[: self._n]
        f0, d0 = self._start
        local = np.zeros(2)
        if self._support is not None:
            r = self._reactions()
            r0 = np.zeros_like(r) if self._r_prev is None else self._r_prev
            local[0] += 0.5 * float(np.dot(r0 + r, du[self._support[1]]))
            self._r_prev = r
        if f is not None and f0 is not None:
            local[0] += 0.5 * float(np.dot(f0 + f, du))
        if d is not None and d0 is not None:
            local[1] = 0.5 * float(np.dot(d0 + d, du))
        total = self._comm.allreduce(local, op=MPI.SUM)
        self.external += float(total[0])
        self.dissipated += float(total[1])

    def save(self) -> dict[str, float]:
        """The sums, for an integrator snapshot (and the last reactions of a moving support)."""
        out: dict[str, Any] = {"work_external": self.external, "work_damping": self.dissipated}
        if self._r_prev is not None:  # as an array on the space (a restart may repartition it)
            full = np.zeros(self.model.w.x.array.shape)
            full[self._support[1]] = self._r_prev  # type: ignore[index]
            out["support_reactions"] = full
        return out

    def restore(self, state: dict[str, Any]) -> None:
        """Put back the sums of :meth:`save` (a snapshot without them: zero)."""
        self.external = float(state.get("work_external", 0.0))
        self.dissipated = float(state.get("work_damping", 0.0))
        r = state.get("support_reactions")
        if self._support is not None:
            self._r_prev = None if r is None else np.asarray(r)[self._support[1]].copy()


def _reaction_form(model: Any, damping: ufl.Form | None, velocity: Any, acceleration: Any) -> ufl.Form:
    """``f_int(w) + M(w) a + gyro(w, v) + f_damp - f_ext`` at the model's state (the forces at its dofs)."""
    w = model.w
    F = model.internal_form(w)
    if acceleration is not None:
        mass = model.mass_form(w, acceleration)
        if mass is not None:
            F = F + mass
        gyro = model.gyroscopic_form(w, velocity) if velocity is not None else None
        if gyro is not None:
            F = F + gyro
    if damping is not None:
        F = F + damping
    ext = model.external_form()
    return F if ext is None else F - ext


def booked_work(integrator: Any) -> dict[str, float]:
    """``external_work`` and ``dissipated`` [J] of an integrator.

    0 before there is one (nothing has moved yet). Path following books no work of its loads
    (NaN; it is static: nothing is damped).
    """
    if integrator is None:
        return {"external_work": 0.0, "dissipated": 0.0}
    books = integrator.books
    if books is None:
        return {"external_work": math.nan, "dissipated": 0.0}
    return {"external_work": books.external, "dissipated": books.dissipated}
