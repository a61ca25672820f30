# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's time step on objects made once: its solvers and integrators.

A beam of tens of elements costs a few microseconds in its compiled kernels per Newton
iteration; what the generic classes of :mod:`.newton` and :mod:`.integrators` add around them
(new numpy views of PETSc vectors, per-iteration point-load scatters, temporaries of the Newmark
update) cost several times that. The classes here do the same arithmetic, in the same order (the
results are bitwise those of the generic classes), on arrays and vectors made at construction:

:class:`BeamNewtonSolver`, :class:`BeamLinearSolver`
    the right-hand side ``-R(w)`` is assembled into a vector whose numpy view is kept (a dolfinx
    ``la.Vector`` and the PETSc ``Vec`` that wraps it), by the compiled assembler with the form's
    constants packed once per solve; the model's point loads are taken from
    ``model.point_load_values(new_solve)`` (the owned entries, computed once per solve while they
    do not depend on the state, see :meth:`.beam_model.BeamModel.point_load_values`) and added
    to the owned entries. Without :meth:`~BeamNewtonSolver.use_point_loads` (set by the beam
    model) the generic ``rhs_hook`` is called as before.
:class:`BeamNewmark`, :class:`BeamGeneralizedAlpha`
    the Newmark update of velocity and acceleration on preallocated arrays, with the
    coefficients read once per change of the time step, and the model's end of step
    (``finish_step``: rates carried to the new frame, then the multiplicative update) with the
    step rotation computed once.

The beam model picks them through :func:`.beam_native.solver_class` (see :func:`.integrators.make_solver`) and
:meth:`.beam_model.BeamModel.initialize`. On one rank the Newton solve, the Newmark update and
the end of step are each one compiled call where they apply (:mod:`.beam_native`,
:mod:`.beam_native_finish`; the same numbers bit for bit; ``GIPSY_BEAM_NATIVE=0`` keeps the
Python code of this module).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from petsc4py import PETSc

from dolfinx import cpp as _cpp
from dolfinx import fem, la
from gipsy_dolfinx.integrators import GeneralizedAlpha, Newmark
from gipsy_dolfinx.linear import LinearSolver
from gipsy_dolfinx.newton import NewtonResult, NewtonSolver

__all__ = ["BeamNewtonSolver", "BeamLinearSolver", "BeamNewmark", "BeamGeneralizedAlpha"]

PointLoads = Callable[[bool], "np.ndarray | None"]


class _FastRhs:
    """The right-hand side of :class:`~.newton.NewtonSolver` on a kept numpy view (see the module docstring).

    Mixed into a :class:`~.newton.NewtonSolver` subclass; :meth:`_setup_fast_rhs` is called at the
    end of its construction.
    """

    point_loads: PointLoads | None = None
    #: the prescribed values never change (a model's supports all prescribe zero): read them once
    fixed_bc_values = False

    def _setup_fast_rhs(self: Any) -> None:
        dofmap = self.F_form.function_spaces[0].dofmap
        self._b_store = la.vector(dofmap.index_map, dofmap.index_map_bs)
        self.b.destroy()
        self.b = self._b_store.petsc_vec  # wraps the memory of _b_store: numpy and PETSc views alike
        self._b_arr = self._b_store.array  # local entries, ghosts included
        self._n_owned = dofmap.index_map.size_local * dofmap.index_map_bs
        self._b_owned = self._b_arr[: self._n_owned]
        self._x_arr = self.w.x.array
        self._F_cpp = self.F_form._cpp_object
        self._constants = _cpp.fem.pack_constants(self._F_cpp)
        self._gw_bc = np.zeros(self._bc_all.size)
        self._g_bc = np.zeros(self._bc_all.size)
        owned_in_all = np.searchsorted(self._bc_all, self._bc_owned)
        # serial: every Dirichlet dof is owned, in the same order
        same = np.array_equal(owned_in_all, np.arange(self._bc_all.size))
        self._owned_in_all = None if same else owned_in_all
        self._coeffs = _cpp.fem.pack_coefficients(self._F_cpp)
        self._w_cols = self._w_gather()

    def _w_gather(self: Any) -> tuple[np.ndarray, np.ndarray] | None:
        """``(columns, source)``: the packed coefficients of the unknown ``w``, gathered from its array.

        Within a solve only ``w`` changes, so its columns of the packed coefficients (the first
        coefficient's, cell by cell, node-major) are refreshed by one ``np.take``; the others are
        packed once per solve. The map is checked once here against dolfinx's own packing (a
        temporary ``w`` of distinct values); None (pack everything each time) if it differs or
        the form has another layout.
        """
        F = self._F_cpp
        if len(self._coeffs) != 1 or not F.coefficients or F.coefficients[0].name != self.w.name:
            return None
        (packed,) = self._coeffs.values()
        V = self.w.function_space
        bs = V.dofmap.index_map_bs
        cells = np.asarray(V.dofmap.list[: packed.shape[0]], dtype=np.int64)
        source = (cells[:, :, None] * bs + np.arange(bs)[None, None, :]).reshape(packed.shape[0], -1)
        x = self._x_arr
        keep = x.copy()
        try:
            x[:] = np.arange(1, x.size + 1)
            (fresh,) = _cpp.fem.pack_coefficients(F).values()
            ok = np.array_equal(fresh[:, : source.shape[1]], x[source])
        finally:
            x[:] = keep
        return (packed[:, : source.shape[1]], source) if ok else None

    def use_point_loads(self, point_loads: PointLoads, fixed_bc_values: bool = False) -> None:
        """Take the point loads from ``point_loads(new_solve)`` (owned entries or None), not ``rhs_hook``.

        ``fixed_bc_values``: the conditions' values never change (read once more now, then kept).
        """
        self.point_loads = point_loads
        self._read_bc_values()
        self._g.take(self._bc_all, out=self._g_bc)
        self.fixed_bc_values = fixed_bc_values

    def assemble_rhs(self: Any, bc_values: bool = True) -> PETSc.Vec:
        """Assemble ``rhs = -R(w)`` with the Dirichlet rows set to ``g - w`` (as the generic one does).

        ``bc_values=False`` (within a solve) reuses the prescribed values, the packed constants,
        the packed coefficients but those of ``w``, and the state-independent point loads of the
        last call with ``bc_values=True``.
        """
        arr = self._b_arr
        x = self._x_arr
        bc = self._bc_all
        gw_bc = self._gw_bc
        F = self._F_cpp
        w_cols = self._w_cols
        if bc_values or w_cols is None:
            self._coeffs = _cpp.fem.pack_coefficients(F)
            if w_cols is not None:
                (packed,) = self._coeffs.values()
                self._w_cols = w_cols = (packed[:, : w_cols[1].shape[1]], w_cols[1])
        else:
            x.take(w_cols[1], out=w_cols[0])
        if bc_values:
            if not self.fixed_bc_values:
                self._read_bc_values()
                self._g.take(bc, out=self._g_bc)
            self._constants = _cpp.fem.pack_constants(F)
        # what set_bc(b, bcs, x0=w, alpha=1) would write: g - w on the Dirichlet dofs
        np.subtract(self._g_bc, x[bc], out=gw_bc)
        lift = np.count_nonzero(gw_bc) > 0
        arr.fill(0.0)
        _cpp.fem.assemble_vector(arr, F, self._constants, self._coeffs)
        if lift:
            self._gw[bc] = gw_bc
            fem.apply_lifting(arr, [self.J_form], bcs=[self.bcs], x0=[x], alpha=-1.0)
        b = self.b
        if self._ghosts:
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        owned = self._b_owned
        loads = None
        if self.point_loads is not None:
            loads = self.point_loads(bc_values)
        if loads is not None:
            np.subtract(loads, owned, out=owned)  # -b + loads: b.scale(-1), then b += loads
        else:
            np.negative(owned, out=owned)  # b.scale(-1.0): the owned entries
            if self.point_loads is None and self.rhs_hook is not None:
                b.stateIncrease()
                self.rhs_hook(b)
        if self._bc_owned.size:
            owned[self._bc_owned] = gw_bc if self._owned_in_all is None else gw_bc[self._owned_in_all]
        b.stateIncrease()  # written through numpy: no cached norm of PETSc's may survive
        self.n_residual += 1
        return b


class BeamNewtonSolver(_FastRhs, NewtonSolver):
    """:class:`~.newton.NewtonSolver` with the right-hand side of :class:`_FastRhs`."""

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self._setup_fast_rhs()


class BeamLinearSolver(_FastRhs, LinearSolver):
    """:class:`~.linear.LinearSolver` with the right-hand side of :class:`_FastRhs`."""

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self._setup_fast_rhs()


class _FastDynamicStep:
    """The step of :class:`~.integrators._Dynamic` on arrays made once (see the module docstring)."""

    def _setup_fast_step(self: Any) -> None:
        self._arrays = tuple(f.x.array for f in (self.model.w, self.w_n, self.v_n, self.a_n))
        n = self._arrays[0].size
        self._a_new, self._tmp, self._tmp2 = np.empty(n), np.empty(n), np.empty(n)
        self._coef_arr = np.zeros(5)
        self._read_coefficients()
        # the update in one compiled call (the same operations; beam_native), unless the Python path is forced
        from gipsy_dolfinx.beam_native_lib import native_enabled, native_library

        lib = native_library() if native_enabled() else None
        self._native_newmark = None
        if lib is not None:
            arrays = (self._coef_arr, *self._arrays)
            self._native_newmark = (lib.beam_newmark, n, *(a.ctypes.data for a in arrays))

    def _read_coefficients(self: Any) -> None:
        self._coef = tuple(float(self._c[k].value) for k in ("c0", "c1", "c2", "cv0", "cv1"))
        if hasattr(self, "_coef_arr"):
            self._coef_arr[:] = self._coef

    def _set_coefficients(self: Any) -> None:
        super()._set_coefficients()  # type: ignore[misc]
        if hasattr(self, "_arrays"):
            self._read_coefficients()

    def step(self: Any) -> NewtonResult:
        """Advance by ``dt``; raise DivergenceError (state unchanged) if the solve fails."""
        t_new = self.t + self.dt
        books = self.books
        books.begin(self.t)
        result = self._solve_step(t_new, t_new - self.alpha_f * self.dt)
        w, wn, vn, an = self._arrays
        native = self._native_newmark
        if native is not None:
            native[0](*native[1:])
        else:
            c0, c1, c2, cv0, cv1 = self._coef
            a, tmp, tmp2 = self._a_new, self._tmp, self._tmp2
            # a = c0 (w - wn) - c1 vn - c2 an;  vn += cv0 an + cv1 a  (the generic step's operations)
            np.subtract(w, wn, out=a)
            a *= c0
            np.multiply(vn, c1, out=tmp)
            a -= tmp
            np.multiply(an, c2, out=tmp)
            a -= tmp
            np.multiply(an, cv0, out=tmp)
            np.multiply(a, cv1, out=tmp2)
            tmp += tmp2
            vn += tmp
            an[:] = a
        if books.active:
            np.subtract(w, wn, out=self._tmp)
            books.end(t_new, self._tmp)
        self.model.finish_step(self.v_n, self.a_n)
        wn[:] = w
        self.t = t_new
        self.step_index += 1
        return result


class BeamNewmark(_FastDynamicStep, Newmark):
    """:class:`~.integrators.Newmark` with the step of :class:`_FastDynamicStep`."""

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self._setup_fast_step()


class BeamGeneralizedAlpha(_FastDynamicStep, GeneralizedAlpha):
    """:class:`~.integrators.GeneralizedAlpha` with the step of :class:`_FastDynamicStep`."""

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self._setup_fast_step()
