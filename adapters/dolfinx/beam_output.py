# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's rotations for output, without the ``exp(psi)`` of a step already finished.

:meth:`.beam_model.BeamModel.rotations_at` turns the nodal rotations by ``exp(psi)`` of the pending
increment first (``exp(psi) Q_nodes``). A frame is written after the step is finished, when the
increment is zero: ``exp(0)`` is the identity exactly (positive zeros off the diagonal), and the
product ``I Q`` is ``Q`` value for value except where ``Q`` holds ``-0.0`` (``-0 + 0 = +0``) or a
non-finite value. Without those, :func:`output_rotations` uses ``Q_nodes`` as it is: the same
matrices, bit for bit, without an ``exp`` of every node and a matrix product per frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["output_rotations"]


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
