# SPDX-License-Identifier: GPL-3.0-or-later
"""The end of the nonlinear beam's step in one compiled call (serial runs; see :mod:`.beam_native`).

:meth:`.beam_model.BeamModel.finish_step` evaluates three compiled expressions (``exp(psi)`` at
the nodes; ``exp(psi) Q_n`` and the new curvature at the strain points; ``exp(psi) Q_m`` at the
inertia points), turns the angular velocity and acceleration by ``exp(psi)`` and writes the new
history into the quadrature functions: a dozen Python calls around a few microseconds of kernels.
:class:`NativeEndOfStep` calls the expressions' FFCx kernels from C (``beam_finish`` of
:mod:`.beam_native_source`), with their coefficients gathered by index tables made once. The
tables are checked once against dolfinx's own evaluation of each expression on a random state
(bit for bit), or the Python path is kept. The nodal rotations ``Q_nodes = exp(psi) Q_nodes``
(only reads use them) are turned in place with numpy ``matmul``'s sums.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np
import ufl

from gipsy_dolfinx.beam_native_lib import native_library

__all__ = ["NativeEndOfStep", "native_end_of_step"]

_P, _I = ctypes.c_void_p, ctypes.c_int64


class _FinishCtx(ctypes.Structure):
    """``finish_ctx`` of the C source (every field 8 bytes, in the same order)."""

    _fields_ = [
        ("n_expr", _I), ("n_cells", _I), ("ncoord", _I), ("coords", _P),
        ("kernels", _P), ("cstride", _P), ("vsize", _P), ("n_gather", _P),
        ("coeffs", _P), ("values", _P), ("constants", _P),
        ("g_dst", _P), ("g_src", _P), ("g_arr", _P), ("arrays", _P),
        ("n_nodes", _I), ("r_source", _P), ("R", _P), ("v", _P), ("a", _P),
        ("n_copy", _I), ("cp_dst", _P), ("cp_dst_arr", _P), ("cp_src", _P), ("cp_src_expr", _P),
        ("dst_arrays", _P), ("w", _P), ("Q", _P),
    ]


def _pointers(arrays: list) -> Any:
    return (ctypes.c_void_p * max(len(arrays), 1))(*[a.ctypes.data for a in arrays])


class NativeEndOfStep:
    """``beam_finish`` for one model and one pair of rate functions ``v``, ``a`` (built once).

    Raises ValueError at construction when the expressions are not what the C path covers.
    """

    def __init__(self, model: Any, v: Any, a: Any) -> None:
        lib = native_library()
        if lib is None:
            raise ValueError("no compiled library")
        self.v, self.a = v, a
        exprs = model._node_exprs  # node exp(psi), then the updates at the strain and inertia points
        values = [model._node_expm[2], *(vals for _, _, vals in model._updates)]
        if len(exprs) != len(values):
            raise ValueError("the expressions and their value arrays differ")
        msh = model.msh
        cells = model._all_cells
        geometry_nodes = np.asarray(msh.geometry.dofmap)[cells]
        coords = np.ascontiguousarray(msh.geometry.x[geometry_nodes].reshape(cells.size, -1))
        arrays: list[np.ndarray] = []  # the source arrays of every gather, each once

        def array_id(x: np.ndarray) -> int:
            for i, y in enumerate(arrays):
                if y.ctypes.data == x.ctypes.data:
                    return i
            arrays.append(x)
            return len(arrays) - 1

        keep: dict[str, list] = {k: [] for k in ("coeffs", "g_dst", "g_src", "g_arr", "constants")}
        kernels, cstride, vsize, n_gather = [], [], [], []
        import cffi

        ffi = cffi.FFI()
        for e, vals in zip(exprs, values, strict=True):
            ux = e.ufcx_expression
            if ufl.algorithms.analysis.extract_constants(e.ufl_expression):
                raise ValueError("an expression with constants")
            original = ufl.algorithms.extract_coefficients(e.ufl_expression)
            funcs = [original[ux.original_coefficient_positions[i]] for i in range(ux.num_coefficients)]
            cols, src, arr = [], [], []
            col = 0
            for f in funcs:
                V = f.function_space
                if V.element.needs_dof_transformations or f.x.array.dtype != np.float64:
                    raise ValueError("a coefficient that needs dof transformations")
                bs = V.dofmap.index_map_bs
                dofs = np.asarray(V.dofmap.list, dtype=np.int64)[cells]
                s = (dofs[:, :, None] * bs + np.arange(bs)[None, None, :]).reshape(cells.size, -1)
                cols.append(col + np.arange(s.shape[1]))
                src.append(s)
                arr.append(np.full(s.shape, array_id(f.x.array), dtype=np.int64))
                col += s.shape[1]
            stride = col
            if funcs:  # packed cell by cell: the coefficients in order, each its cell's dofs
                d = np.arange(cells.size)[:, None] * stride + np.concatenate(cols)[None, :]
                S, A = np.concatenate(src, axis=1), np.concatenate(arr, axis=1)
            else:
                d = S = A = np.zeros(0, dtype=np.int64)
            for k, x in (("g_dst", d), ("g_src", S), ("g_arr", A)):
                keep[k].append(np.ascontiguousarray(x, dtype=np.int64).ravel())
            keep["coeffs"].append(np.zeros(max(cells.size * stride, 1)))
            keep["constants"].append(np.zeros(1))
            kernels.append(int(ffi.cast("uintptr_t", ux.tabulate_tensor_float64)))
            cstride.append(stride)
            if vals.shape[0] != cells.size or not vals.flags.c_contiguous:
                raise ValueError("a value array not of one row per cell")
            vsize.append(vals.shape[1])
            n_gather.append(keep["g_dst"][-1].size)
        # the history's copies: value (expression, index) -> (array, index)
        cp_dst, cp_dst_arr, cp_src, cp_src_expr = [], [], [], []
        dst_arrays: list[np.ndarray] = []
        for j, dst_array, dst_idx, src_idx in model._update_tables:
            dst_arrays.append(dst_array)
            cp_dst.append(dst_idx)
            cp_dst_arr.append(np.full(dst_idx.size, len(dst_arrays) - 1, dtype=np.int64))
            cp_src.append(src_idx)
            cp_src_expr.append(np.full(src_idx.size, j, dtype=np.int64))
        cat = [np.ascontiguousarray(np.concatenate(x), dtype=np.int64)
               for x in (cp_dst, cp_dst_arr, cp_src, cp_src_expr)]
        source = np.ascontiguousarray(model._node_expm[1], dtype=np.int64)
        ints = {k: np.array(x, dtype=np.int64) for k, x in
                (("kernels", kernels), ("cstride", cstride), ("vsize", vsize), ("n_gather", n_gather))}
        tables = {k: _pointers(keep[k]) for k in keep}
        self._keep = (keep, ints, tables, cat, source, coords, arrays, values, dst_arrays)
        self._tables = {"values": _pointers(values), "arrays": _pointers(arrays),
                        "dst": _pointers(dst_arrays)}
        R = model._R
        w = model.w.x.array
        self._ctx = _FinishCtx(
            n_expr=len(exprs), n_cells=cells.size, ncoord=coords.shape[1], coords=coords.ctypes.data,
            kernels=ints["kernels"].ctypes.data, cstride=ints["cstride"].ctypes.data,
            vsize=ints["vsize"].ctypes.data, n_gather=ints["n_gather"].ctypes.data,
            coeffs=ctypes.addressof(tables["coeffs"]), values=ctypes.addressof(self._tables["values"]),
            constants=ctypes.addressof(tables["constants"]), g_dst=ctypes.addressof(tables["g_dst"]),
            g_src=ctypes.addressof(tables["g_src"]), g_arr=ctypes.addressof(tables["g_arr"]),
            arrays=ctypes.addressof(self._tables["arrays"]), n_nodes=R.shape[0], r_source=source.ctypes.data,
            R=R.ctypes.data, v=v.x.array.ctypes.data if model.transport_angular_rates else None,
            a=a.x.array.ctypes.data if model.transport_angular_rates else None,
            n_copy=cat[0].size, cp_dst=cat[0].ctypes.data, cp_dst_arr=cat[1].ctypes.data,
            cp_src=cat[2].ctypes.data, cp_src_expr=cat[3].ctypes.data,
            dst_arrays=ctypes.addressof(self._tables["dst"]), w=w.ctypes.data,
        )
        if not (R.flags.c_contiguous and w.size == 6 * R.shape[0]):
            raise ValueError("nodal arrays not of one 6-block per node")
        self._address = ctypes.addressof(self._ctx)
        self._finish = lib.beam_finish
        self._eval = lib.beam_finish_eval
        self._check(model, exprs, values, arrays)

    def _check(self, model: Any, exprs: list, values: list, arrays: list) -> None:
        """Each expression evaluated by C equals dolfinx's evaluation, on a random state (bitwise)."""
        saved = [x.copy() for x in arrays]
        rng = np.random.default_rng(7)
        try:
            for x in arrays:
                x[:] = 0.3 * rng.standard_normal(x.size)
            for j, (e, vals) in enumerate(zip(exprs, values, strict=True)):
                ref = e.eval(model.msh, model._all_cells)
                self._eval(self._address, j)
                if ref.tobytes() != vals.tobytes():
                    raise ValueError(f"expression {j}: the compiled evaluation differs from dolfinx's")
        finally:
            for x, s in zip(arrays, saved, strict=True):
                x[:] = s

    _Q: Any = None

    def __call__(self, Q_nodes: np.ndarray) -> None:
        """``exp(psi)`` into the model's ``_R``, the rates turned, the history updated, ``psi = 0``.

        Then ``Q_nodes = exp(psi) Q_nodes`` in place (numpy ``matmul``'s sums; ``Q_nodes`` a
        contiguous (n, 3, 3) array, kept by identity).
        """
        if Q_nodes is not self._Q:
            if Q_nodes.shape != (self._ctx.n_nodes, 3, 3) or not Q_nodes.flags.c_contiguous:
                raise ValueError("Q_nodes: expected a contiguous (n_nodes, 3, 3) array")
            self._Q = Q_nodes
            self._ctx.Q = Q_nodes.ctypes.data
        self._finish(self._address)


def native_end_of_step(model: Any, v: Any, a: Any) -> NativeEndOfStep | None:
    """A :class:`NativeEndOfStep`, or None where it does not apply (the Python path is taken)."""
    if not (model.nonlinear and model.comm.size == 1):
        return None
    try:
        return NativeEndOfStep(model, v, a)
    except ValueError:
        return None
