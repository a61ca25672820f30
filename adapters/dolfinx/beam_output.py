# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's rotations for output, without the ``exp(psi)`` of a step already finished.

:meth:`.beam_model.BeamModel.rotations_at` turns the nodal rotations by ``exp(psi)`` of the pending
increment first (``exp(psi) Q_nodes``). A frame is written after the step is finished, when the
increment is zero: ``exp(0)`` is the identity exactly (positive zeros off the diagonal), and the
product ``I Q`` is ``Q`` value for value except where ``Q`` holds ``-0.0`` (``-0 + 0 = +0``) or a
non-finite value. Without those, :func:`output_rotations` uses ``Q_nodes`` as it is: the same
matrices, bit for bit, without an ``exp`` of every node and a matrix product per frame.

:func:`output_rotations_and_vectors` gives the rotations and their rotation vectors together, for
the frames: with the increment zero and points not at FE nodes to the bit (case 6.1's coupling
points: shape values 1 and +-1e-16), the interpolation ``exp(sum N_k log(Q_k Q_0^T)) Q_0`` and the
``log`` of the result in one compiled call (:mod:`.rotations_native`; equal to the numpy path to
rounding, ~1e-16 absolute), else the numpy path (``np_logm`` of :func:`output_rotations`).
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
from mpi4py import MPI

from gipsy_dolfinx.rotations import np_logm

__all__ = ["output_rotations", "output_rotations_and_vectors"]


def _as_is(Q: np.ndarray) -> bool:
    """Whether ``I @ Q`` is ``Q`` bit for bit: every value finite, no negative zero."""
    if not np.isfinite(Q).all():
        return False
    zero = Q == 0.0
    return not (zero.any() and np.signbit(Q[zero]).any())


def output_rotations(model: Any, pts: Any) -> np.ndarray:
    """``model.rotations_at(pts)`` (collective), from ``Q_nodes`` directly when the increment is zero."""
    if model.nonlinear:
        psi = model._blocks(model.w)[:, 3:]
        Q = model.Q_nodes
        # every rank decides alone: the shortcut changes no value, so ranks may differ in taking it
        if not psi.any() and _as_is(Q):
            blocks = pts.node_blocks
            if blocks is not None:
                return pts.gather(Q[blocks].reshape(-1, 9)).reshape(pts.n, 3, 3)
            return pts.rotations(Q)
    return model.rotations_at(pts)


_KERNELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # AxisPoints -> PointRotations | None


def _compiled(pts: Any) -> Any:
    """The :class:`.rotations_native.PointRotations` of ``pts`` (made once, kept with it), or None."""
    got = _KERNELS.get(pts, False)
    if got is False:
        from gipsy_dolfinx import rotations_native

        got = None
        if rotations_native.library() is not None:
            n_blocks = int(pts.dofs.max()) + 1 if pts.dofs.size else 0
            got = rotations_native.PointRotations(pts.dofs, pts.N, n_blocks)
        _KERNELS[pts] = got
    return got


def output_rotations_and_vectors(model: Any, pts: Any) -> tuple[np.ndarray, np.ndarray]:
    """(rotations (n, 3, 3), rotation vectors (n, 3), ``|psi| <= pi``) at ``pts`` (collective).

    The rotations are :func:`output_rotations`' to rounding (see the module docstring).
    """
    if model.nonlinear and pts.node_blocks is None:
        fn = _compiled(pts)
        ok = fn is not None and not model._blocks(model.w)[:, 3:].any()
        if not pts._serial:  # both paths gather, differently: every rank must take the same one
            ok = bool(pts.comm.allreduce(int(ok), op=MPI.MIN))
        if ok:
            Q = model.Q_nodes
            if Q.shape[0] < fn.n_blocks:
                raise ValueError(f"Q_nodes: given {Q.shape[0]} blocks, expected at least {fn.n_blocks}")
            R, psi = fn(Q[: fn.n_blocks])
            if pts._serial:
                return R, psi
            both = pts.gather(np.concatenate([R.reshape(-1, 9), psi], axis=1))
            return both[:, :9].reshape(pts.n, 3, 3), both[:, 9:].copy()
    R = output_rotations(model, pts)
    return R, np_logm(R)
