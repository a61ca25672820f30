# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's Newton solve in one compiled call (serial runs).

A beam of tens of elements costs a few microseconds per iteration in its compiled residual
kernel and in the back-substitution; the Python around them (the packing of the coefficients,
the assembler's call, the point loads, the norms, the tests of :meth:`.NewtonSolver.solve`) cost
several times that. :class:`BeamNativeNewtonSolver` does the whole loop of
:meth:`.NewtonSolver.solve` in C (:mod:`.beam_native_source`): the FFCx kernel of the residual is
called directly (its function pointer from the form's ``ufcx_form``), the coefficients and
constants are gathered from the arrays of their functions and constants by index tables made once
(and checked once against dolfinx's own ``pack_coefficients`` / ``pack_constants``), the kept
factorization is applied by PETSc's ``MatSolve`` and the norms are PETSc's ``VecNorm`` /
``VecDot``. What is rare stays in Python, called back from C: a new Jacobian and its factorization
(with the linear solve of that iteration, as the Python path does it), and the lifting of a
Dirichlet condition whose value is not reached. The states are those of the Python path bit for
bit (``tests/beam/test_beam_native.py``).

The compiled path is taken automatically when it applies: one rank, point loads that do not depend
on the state within a solve (forces; a point moment acts through ``tangent(psi)``, so a solve with
one goes the Python way), the additive update, the test against the first increment, a residual of
one cell integral whose coefficients and constants are plain gathers. Otherwise, or with
``GIPSY_BEAM_NATIVE=0`` in the environment, or without a C compiler, the solve is
:class:`~.beam_step.BeamNewtonSolver`'s (``native_reason`` says why).

The library is compiled once per source (``cc -O2 -ffp-contract=off``) into
``$GIPSY_CACHE`` (default ``~/.cache/gipsy-cosim``), keyed by the hash of the source and the flags.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np

from dolfinx import cpp as _cpp
from dolfinx import fem
from gipsy_cosim.errors import DivergenceError
from gipsy_dolfinx import beam_native_lib
from gipsy_dolfinx.beam_native_lib import FLAGS, native_enabled, native_library
from gipsy_dolfinx.beam_step import BeamLinearSolver, BeamNewtonSolver
from gipsy_dolfinx.linear import LinearSolver
from gipsy_dolfinx.newton import NewtonResult, NewtonSolver

__all__ = ["BeamNativeNewtonSolver", "NativePointForces", "solver_class", "native_library", "native_enabled",
           "FLAGS"]

_P, _I, _D = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_int64)


class _Ctx(ctypes.Structure):
    """``beam_ctx`` of the C source (every field 8 bytes, in the same order)."""

    _fields_ = [
        *((k, _I) for k in ("n", "n_owned", "n_cells", "n_cell_dofs", "cstride", "ncoord")),
        ("kernel", _P), ("cell_dofs", _P), ("coords", _P), ("coeffs", _P), ("elem", _P),
        ("n_w", _I), ("w_dst", _P), ("w_src", _P),
        ("n_other", _I), ("o_dst", _P), ("o_src", _P), ("o_arr", _P), ("arrays", _P),
        ("n_const", _I), ("c_src", _P), ("c_arr", _P), ("const_arrays", _P), ("constants", _P),
        ("x", _P), ("b", _P), ("du", _P), ("backup", _P),
        ("n_bc", _I), ("bc", _P), ("g_bc", _P), ("gw_bc", _P), ("loads", _P),
        ("vec_b", _P), ("vec_du", _P), ("factor", _P),
        ("vec_norm", _P), ("vec_dot", _P), ("mat_solve", _P), ("callback", _P),
        *((k, _D) for k in ("rtol", "etol", "atol", "eatol", "refactor_rate", "reject_rate",
                            "divergence_limit")),
        ("max_it", _I), ("modified", _I), ("factored", _I), ("e_scale", _D),
        *((k, _I) for k in ("iterations", "factorizations", "n_residual", "n_solve", "n_hist")),
        ("hist", _P), ("petsc_error", _I),
    ]


_CONVERGED, _MAX_IT, _NOT_FINITE, _GREW, _CB_ERROR, _PETSC_ERROR = range(6)
def _petsc_functions() -> tuple[int, int, int] | None:
    """Addresses of ``VecNorm``, ``VecDot``, ``MatSolve`` of the PETSc petsc4py loaded."""
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f if "libpetsc" in line and ".so" in line}
    except OSError:  # pragma: no cover - not Linux
        return None
    for p in sorted(paths):
        try:
            lib = ctypes.CDLL(p)
            return tuple(ctypes.cast(getattr(lib, n), ctypes.c_void_p).value  # type: ignore[return-value]
                         for n in ("VecNorm", "VecDot", "MatSolve"))
        except (OSError, AttributeError):
            continue
    return None


class _ForcesCtx(ctypes.Structure):
    """``forces_ctx`` of the C source."""

    _fields_ = [("n_buf", _I), ("buf", _P), ("n_sets", _I), ("n_terms", _P), ("rows", _P), ("cols", _P),
                ("weights", _P), ("force", _P), ("moment", _P), ("any_force", _P), ("n_moment", _I),
                ("n_any_force", _I)]


class NativePointForces:
    """``buf = 0``, then ``points.add_forces(buf, force)`` for each ``(points, force)``, in one C call.

    :meth:`update` also tells whether the moment array ``moment`` and the last force array have a
    non-zero entry (``point_load_values``' tests), and scatters only when forces alone are on.

    Built from the index maps of :class:`~.beam_points.AxisPoints` (its ``_f_rows``, ``_f_cols``,
    ``_f_weights``) and checked once against ``add_forces`` on random forces (bit for bit); raises
    ValueError where it does not apply (then the Python scatter is kept). ``forces`` are the arrays
    read at each call (kept by identity: :meth:`applies` tells whether they are still those).
    """

    def __init__(self, buf: np.ndarray, sets: list[tuple[Any, np.ndarray]], moment: np.ndarray) -> None:
        lib = native_library()
        if lib is None:
            raise ValueError("no compiled library")
        tables = []
        for pts, force in sets:
            rows, cols, weights = (getattr(pts, k, None) for k in ("_f_rows", "_f_cols", "_f_weights"))
            if rows is None or cols is None or weights is None or force.dtype != np.float64:
                raise ValueError("points without the index maps of add_forces")
            if not force.flags.c_contiguous:
                raise ValueError("a force array that is not contiguous")
            tables.append(tuple(np.ascontiguousarray(x, dtype=t) for x, t in
                                ((rows, np.int64), (cols, np.int64), (weights, np.float64))))
        self.forces = [f for _, f in sets]
        self._keep = (buf, tables)
        ptrs = {k: (ctypes.c_void_p * max(len(tables), 1))(*[t[i].ctypes.data for t in tables])
                for i, k in enumerate(("rows", "cols", "weights"))}
        ptrs["force"] = (ctypes.c_void_p * max(len(sets), 1))(*[f.ctypes.data for f in self.forces])
        n_terms = np.array([t[0].size for t in tables], dtype=np.int64)
        self._arrays = (ptrs, n_terms)
        addresses = {k: ctypes.addressof(v) for k, v in ptrs.items()}
        if moment.dtype != np.float64 or not moment.flags.c_contiguous:
            raise ValueError("a moment array that is not contiguous")
        self.moment = moment
        last = self.forces[-1]
        self._ctx = _ForcesCtx(n_buf=buf.size, buf=buf.ctypes.data, n_sets=len(sets),
                               n_terms=n_terms.ctypes.data, moment=moment.ctypes.data, n_moment=moment.size,
                               any_force=last.ctypes.data, n_any_force=last.size, **addresses)
        self._call = lib.beam_point_forces
        self._update = lib.beam_point_loads
        self._address = ctypes.addressof(self._ctx)
        # checked once against the Python scatter on random forces
        saved = [f.copy() for f in self.forces]
        rng = np.random.default_rng(3)
        try:
            for f in self.forces:
                f[...] = rng.standard_normal(f.shape)
            ref = np.zeros_like(buf)
            for pts, force in sets:
                pts.add_forces(ref, force)
            self()
            same = ref.tobytes() == buf.tobytes()
        finally:
            for f, s in zip(self.forces, saved, strict=True):
                f[...] = s
        if not same:
            raise ValueError("the compiled scatter differs from add_forces")

    def applies(self, first: np.ndarray, second: np.ndarray, moment: np.ndarray) -> bool:
        """Whether the arrays are those this was built for (the model's two force sets, its moments)."""
        forces = self.forces
        return len(forces) == 2 and first is forces[0] and second is forces[1] and moment is self.moment

    def update(self, end_moment_on: bool, end_on: bool) -> int:
        """``moments_on | loads_on << 1`` as ``point_load_values`` finds them (then the forces scattered)."""
        return self._update(self._address, end_moment_on, end_on)

    def __call__(self) -> None:
        """The scatter into ``buf``."""
        self._call(self._address)


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


def _probe(arrays: list[np.ndarray], pack: Any) -> tuple[Any, np.ndarray]:
    """``(pack(), starts)`` with ``arrays`` filled with distinct codes, then put back.

    Array ``j``'s entry ``i`` holds ``starts[j] + i + 1`` while ``pack`` runs, so each packed value
    names its source (:func:`_sources`).
    """
    saved = [a.copy() for a in arrays]
    starts = np.concatenate([[0], np.cumsum([a.size for a in arrays], dtype=np.int64)])
    try:
        for a, s in zip(arrays, starts, strict=False):
            a[:] = s + 1 + np.arange(a.size)
        return pack(), starts
    finally:
        for a, s in zip(arrays, saved, strict=True):
            a[:] = s


def _sources(flat: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(index, array)`` of each value packed by :func:`_probe`; None if one is not a plain copy."""
    code = flat.astype(np.int64) - 1
    if not np.array_equal(code + 1, flat) or code.min(initial=0) < 0 or code.max(initial=0) >= starts[-1]:
        return None
    arr = np.searchsorted(starts, code, side="right") - 1
    return code - starts[arr], arr


class BeamNativeNewtonSolver(BeamNewtonSolver):
    """:class:`~.beam_step.BeamNewtonSolver` whose solve is one compiled call (see the module docstring).

    ``native_reason``: None when the compiled path is set up, else why not (the Python path).
    ``native_solves``: the solves done by the compiled path.
    """

    #: ``() -> bool``: whether the point loads depend on the state in the coming solve (set by the
    #: model); without it every solve takes the Python path
    loads_depend_on_state: Any = None

    def __init__(self, F: Any, *args: Any, **kw: Any) -> None:
        super().__init__(F, *args, **kw)
        self.native_solves = 0
        self._ctx: _Ctx | None = None
        self.native_reason: str | None = self._setup_native(F)

    # -- set-up (once) ----------------------------------------------------------------------
    def _setup_native(self, F_ufl: Any) -> str | None:
        if not native_enabled():
            return "GIPSY_BEAM_NATIVE=0"
        if self.comm.size != 1:
            return "more than one rank"
        if self._step is not None or self.on_increment is not None:
            return "a step-referenced test or an on_increment hook"
        if getattr(self.update, "__func__", None) is not NewtonSolver._additive_update:
            return "a model's own update of the increment"
        F = self._F_cpp
        cell = fem.IntegralType.cell
        if set(F.integral_types) != {cell} or list(F.integral_ids(cell)) != [-1]:
            return "a residual of other integrals than one over all cells"
        uf = self.F_form.ufcx_form
        offsets = uf.form_integral_offsets
        if offsets[1] - offsets[0] != 1:
            return "a residual of several cell kernels"
        integral = uf.form_integrals[offsets[0]]
        V = self.w.function_space
        if integral.needs_facet_permutations or V.element.needs_dof_transformations:
            return "a kernel that needs permutations or dof transformations"
        n = self._x_arr.size
        if self._n_owned != n or self._b_arr.size != n or self._owned_in_all is not None:
            return "ghost entries"
        lib = native_library()
        if lib is None:
            return beam_native_lib.library_error()
        petsc = _petsc_functions()
        if petsc is None:
            return "PETSc's library not found in the process"
        coeff = self._coefficient_tables()
        if coeff is None:
            return "packed coefficients that are not a gather of their functions' arrays"
        consts = self._constant_tables(F_ufl)
        if consts is None:
            return "packed constants that are not a gather of the constants' values"
        import cffi

        kernel = int(cffi.FFI().cast("uintptr_t", integral.tabulate_tensor_float64))
        cells = np.asarray(F.domains(cell, -1), dtype=np.int64)
        bs = V.dofmap.index_map_bs
        blocks = np.asarray(V.dofmap.list, dtype=np.int64)[cells]
        self._n_cell_dofs = blocks.shape[1] * bs
        cell_dofs = (blocks[:, :, None] * bs + np.arange(bs)[None, None, :]).reshape(cells.size, -1)
        msh = V.mesh
        geometry_nodes = np.asarray(msh.geometry.dofmap)[cells]
        coords = np.ascontiguousarray(msh.geometry.x[geometry_nodes].reshape(cells.size, -1))
        o_dst, o_src, o_arr, w_dst, w_src, arrays, cstride = coeff
        c_src, c_arr, const_arrays, n_const = consts
        self._keep = keep = {
            "cell_dofs": np.ascontiguousarray(cell_dofs), "coords": coords,
            "coeffs": np.zeros(cells.size * cstride), "elem": np.zeros(self._n_cell_dofs),
            "w_dst": w_dst, "w_src": w_src, "o_dst": o_dst, "o_src": o_src, "o_arr": o_arr,
            "arrays": (ctypes.c_void_p * max(len(arrays), 1))(*[_ptr(a) for a in arrays]),
            "arrays_ref": arrays,
            "c_src": c_src, "c_arr": c_arr,
            "const_arrays": (ctypes.c_void_p * max(len(const_arrays), 1))(*[_ptr(a) for a in const_arrays]),
            "const_ref": const_arrays, "constants": np.zeros(max(n_const, 1)),
            "bc": np.asarray(self._bc_all, dtype=np.int64),
            "hist": np.zeros(4 * self.options.max_it), "backup": self._backup.array,
            "du": self.du.array, "callback": _CALLBACK(self._callback),
        }
        o = self.options
        c = _Ctx(
            n=n, n_owned=self._n_owned, n_cells=cells.size, n_cell_dofs=self._n_cell_dofs, cstride=cstride,
            ncoord=coords.shape[1], kernel=kernel, cell_dofs=_ptr(keep["cell_dofs"]), coords=_ptr(coords),
            coeffs=_ptr(keep["coeffs"]), elem=_ptr(keep["elem"]),
            n_w=w_dst.size, w_dst=_ptr(w_dst), w_src=_ptr(w_src),
            n_other=o_dst.size, o_dst=_ptr(o_dst), o_src=_ptr(o_src), o_arr=_ptr(o_arr),
            arrays=ctypes.addressof(keep["arrays"]),
            n_const=n_const, c_src=_ptr(c_src), c_arr=_ptr(c_arr),
            const_arrays=ctypes.addressof(keep["const_arrays"]), constants=_ptr(keep["constants"]),
            x=_ptr(self._x_arr), b=_ptr(self._b_arr), du=_ptr(keep["du"]), backup=_ptr(keep["backup"]),
            n_bc=keep["bc"].size, bc=_ptr(keep["bc"]), g_bc=_ptr(self._g_bc), gw_bc=_ptr(self._gw_bc),
            loads=None, vec_b=self.b.handle, vec_du=self.du.handle, factor=None,
            vec_norm=petsc[0], vec_dot=petsc[1], mat_solve=petsc[2],
            callback=ctypes.cast(keep["callback"], ctypes.c_void_p).value,
            rtol=o.rtol, etol=o.etol, atol=o.atol, eatol=o.eatol, refactor_rate=o.refactor_rate,
            reject_rate=o.reject_rate, divergence_limit=o.divergence_limit, max_it=o.max_it,
            modified=int(o.modified), hist=_ptr(keep["hist"]),
        )
        self._ctx = c
        self._ctx_address = ctypes.addressof(c)
        self._newton = lib.beam_newton
        self._factor_mat: Any = None
        self._factor_seen = -1
        self._step_label: int | str = 0
        self._cb_error: BaseException | None = None
        self._forces: np.ndarray | None = None
        self._forces_ptr = 0
        return None

    def _coefficient_tables(self) -> tuple | None:
        """Where each packed coefficient comes from: (array, index), found with distinct test values."""
        F = self._F_cpp
        funcs = list(F.coefficients)
        arrays = [f.x.array for f in funcs]
        if any(a.dtype != np.float64 or not a.flags.c_contiguous for a in arrays):
            return None
        packed, starts = _probe(arrays, lambda: _cpp.fem.pack_coefficients(F))
        if len(packed) != 1:
            return None
        (table,) = packed.values()
        found = _sources(np.asarray(table, dtype=np.float64).ravel(), starts)
        if found is None:
            return None
        src, arr = found
        w_ptr = self._x_arr.ctypes.data
        is_w = np.array([a.ctypes.data == w_ptr for a in arrays])[arr]
        dst = np.arange(src.size, dtype=np.int64)
        return (np.ascontiguousarray(dst[~is_w]), np.ascontiguousarray(src[~is_w]),
                np.ascontiguousarray(arr[~is_w]), np.ascontiguousarray(dst[is_w]),
                np.ascontiguousarray(src[is_w]), arrays, table.shape[1])

    def _constant_tables(self, F_ufl: Any) -> tuple | None:
        """Where each packed constant comes from (the constants' own value arrays, views kept)."""
        F = self._F_cpp
        values = [np.asarray(c._cpp_object.value) for c in F_ufl.constants()]
        flats = [v.reshape(-1) for v in values]
        pairs = zip(flats, values, strict=True)
        if any(f.dtype != np.float64 or not np.shares_memory(f, v) for f, v in pairs):
            return None
        packed, starts = _probe(flats, lambda: np.asarray(_cpp.fem.pack_constants(F), dtype=np.float64))
        found = _sources(packed.ravel(), starts)
        if found is None:
            return None
        src, arr = found
        return (np.ascontiguousarray(src), np.ascontiguousarray(arr), flats, packed.size)

    # -- the solve -------------------------------------------------------------------------
    def _callback(self, what: int) -> int:
        """From C: 1, a new Jacobian, its factorization and this iteration's solve; 2, the lifting."""
        try:
            if what == 1:
                self.b.stateIncrease()  # written by C
                self.assemble_jacobian()
                self._linear_solve(self._step_label)
                self._keep_factor()
            else:
                bc = self._bc_all
                self._gw[bc] = self._gw_bc
                fem.apply_lifting(self._b_arr, [self.J_form], bcs=[self.bcs], x0=[self._x_arr], alpha=-1.0)
            return 0
        except BaseException as err:  # noqa: BLE001 - carried across C, raised by solve()
            self._cb_error = err
            return 1

    def _keep_factor(self) -> None:
        self._factor_mat = self.ksp.getPC().getFactorMatrix()
        self._ctx.factor = self._factor_mat.handle  # type: ignore[union-attr]
        self._factor_seen = self.n_factor

    def solve(self, step: int | str = 0) -> NewtonResult:
        """:meth:`.NewtonSolver.solve`, in one compiled call when it applies (else the Python one)."""
        c = self._ctx
        if c is None or self.point_loads is None or self._fresh:
            return super().solve(step)
        loads = self.point_loads(True)
        depends = self.loads_depend_on_state
        if loads is not None and (depends is None or depends()):
            return super().solve(step)
        if not self.fixed_bc_values:
            self._read_bc_values()
            self._g.take(self._bc_all, out=self._g_bc)
        if loads is None:
            c.loads = None
        elif loads is self._forces:
            c.loads = self._forces_ptr
        else:
            self._forces, self._forces_ptr = loads, loads.ctypes.data
            c.loads = self._forces_ptr
        if self._factored and self._factor_seen != self.n_factor:
            self._keep_factor()  # a factorization made by the Python path
        c.factored = int(self._factored)
        c.e_scale = self._e_scale
        n_res, n_sol = c.n_residual, c.n_solve
        self._step_label = step
        status = self._newton(self._ctx_address)
        self.x.stateIncrease()  # written by C
        self.b.stateIncrease()
        self.n_residual += c.n_residual - n_res
        self.n_solve += c.n_solve - n_sol
        self._e_scale = c.e_scale
        self.native_solves += 1
        flat = self._keep["hist"][: 4 * c.n_hist].tolist()
        history = [{"it": i // 4, "du": flat[i], "energy": flat[i + 1], "refactored": flat[i + 2] != 0.0}
                   for i in range(0, len(flat), 4)]
        for i in range(3, len(flat), 4):
            if flat[i]:
                history[i // 4]["rejected"] = True
        if status == _CONVERGED:
            return NewtonResult(iterations=int(c.iterations), factorizations=int(c.factorizations),
                                history=history)
        o = self.options
        if status == _CB_ERROR:
            err, self._cb_error = self._cb_error, None
            if isinstance(err, DivergenceError):
                self._fail(step, history, str(err))
            raise err  # type: ignore[misc]
        if status == _PETSC_ERROR:
            self._fail(step, history, f"PETSc error {c.petsc_error} in the compiled solve")
        reason = {_MAX_IT: f"no convergence in {o.max_it} iterations", _NOT_FINITE: "a non-finite increment",
                  _GREW: f"the increment grew past {o.divergence_limit:g} x the first"}[status]
        self._fail(step, history, reason)
        raise AssertionError("unreachable")  # pragma: no cover


def solver_class(base: type) -> type:
    """The beam's class for a generic solver class (``make_solver``'s hook); others unchanged.

    Newton: :class:`BeamNativeNewtonSolver` (the compiled solve where it applies, else
    :class:`.beam_step.BeamNewtonSolver`'s); the linear solver: :class:`.beam_step.BeamLinearSolver`.
    """
    if issubclass(base, LinearSolver):
        return BeamLinearSolver
    if base is NewtonSolver:
        return BeamNativeNewtonSolver
    return base
