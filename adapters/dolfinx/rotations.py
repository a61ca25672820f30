# SPDX-License-Identifier: GPL-3.0-or-later
"""Finite rotations: the exponential map of a rotation vector, its tangent operator, the logarithm.

Two twins of each formula: UFL (for forms and expressions) and numpy (vectorized over points,
arrays of shape ``(n, 3)`` and ``(n, 3, 3)``). For a rotation vector ``psi`` with ``theta = |psi|``
and ``P = skew(psi)``:

* ``expm(psi) = I + sin(theta)/theta P + (1 - cos theta)/theta^2 P^2`` (Rodrigues);
* ``tangent(psi) = I + (1 - cos theta)/theta^2 P + (theta - sin theta)/theta^3 P^2``, the operator
  with ``skew(tangent(psi) dpsi) = d(expm(psi)) expm(psi)^T``: a variation ``dpsi`` of the rotation
  vector is the spatial virtual rotation ``tangent(psi) dpsi``.

Near ``theta = 0`` the coefficients use their Taylor series (to ``theta^4``; the truncation error is
below 1e-16 for ``theta^2 < 1e-4``) so that values and derivatives stay finite at zero.

The UFL twins serve both structures: the beam (:mod:`.beam_forms`) and the shell's director
(:mod:`.shell_forms`, which calls :func:`expm` with ``guard=1e-30, norm_squared=True``: the form its
energy has always been compiled with, equal to rounding).
"""
from __future__ import annotations

import numpy as np
import ufl

__all__ = [
    "skew",
    "axial",
    "expm",
    "tangent",
    "np_skew",
    "np_expm",
    "np_tangent",
    "np_logm",
]

_SMALL = 1.0e-4  # threshold on theta^2 below which the Taylor series are used


def skew(v):
    """The skew-symmetric tensor ``skew(v)`` with ``skew(v) a = v x a`` (UFL)."""
    return ufl.as_matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def axial(A):
    """The axial vector of the skew part of ``A`` (UFL)."""
    return ufl.as_vector([0.5 * (A[2, 1] - A[1, 2]), 0.5 * (A[0, 2] - A[2, 0]), 0.5 * (A[1, 0] - A[0, 1])])


def _coefficients(psi, guard: float = 1e-300, norm_squared: bool = False):
    t2 = ufl.dot(psi, psi)
    t = ufl.sqrt(t2 + guard)
    small = ufl.lt(t2, _SMALL)
    a = ufl.conditional(small, 1 - t2 / 6 + t2 * t2 / 120, ufl.sin(t) / t)
    t2_b = t * t if norm_squared else t2
    b = ufl.conditional(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - ufl.cos(t)) / t2_b)
    c = ufl.conditional(small, 1.0 / 6 - t2 / 120 + t2 * t2 / 5040, (t - ufl.sin(t)) / (t2 * t))
    return a, b, c


def expm(psi, guard: float = 1e-300, norm_squared: bool = False):
    """The rotation tensor ``exp(skew(psi))`` (UFL).

    ``guard`` and ``norm_squared`` choose between forms of the same formula, equal to rounding:
    ``theta = sqrt(psi.psi + guard)`` (the guard keeps the unused branch finite at zero), and the
    second coefficient divided by ``psi.psi`` or, with ``norm_squared``, by ``theta * theta``.
    """
    a, b, _ = _coefficients(psi, guard, norm_squared)
    P = skew(psi)
    return ufl.Identity(3) + a * P + b * P * P


def tangent(psi):
    """The tangent operator: spatial virtual rotation = ``tangent(psi) dpsi`` (UFL)."""
    _, b, c = _coefficients(psi)
    P = skew(psi)
    return ufl.Identity(3) + b * P + c * P * P


def np_skew(v: np.ndarray) -> np.ndarray:
    """``skew`` of each row of ``v`` (n, 3) -> (n, 3, 3)."""
    v = np.asarray(v, dtype=float).reshape(-1, 3)
    S = np.zeros((v.shape[0], 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return S


def _np_coefficients(psi: np.ndarray):
    t2 = np.einsum("ni,ni->n", psi, psi)
    t = np.sqrt(t2)
    small = t2 < _SMALL
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1 - t2 / 6 + t2 * t2 / 120, np.sin(ts) / ts)
    b = np.where(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - np.cos(ts)) / ts**2)
    c = np.where(small, 1.0 / 6 - t2 / 120 + t2 * t2 / 5040, (ts - np.sin(ts)) / ts**3)
    return a, b, c


def np_expm(psi: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of rotation vectors (n, 3)."""
    psi = np.asarray(psi, dtype=float).reshape(-1, 3)
    a, b, _ = _np_coefficients(psi)
    P = np_skew(psi)
    return np.eye(3) + a[:, None, None] * P + b[:, None, None] * (P @ P)


def np_tangent(psi: np.ndarray) -> np.ndarray:
    """Tangent operators (n, 3, 3) of rotation vectors (n, 3) (see the module docstring)."""
    psi = np.asarray(psi, dtype=float).reshape(-1, 3)
    _, b, c = _np_coefficients(psi)
    P = np_skew(psi)
    return np.eye(3) + b[:, None, None] * P + c[:, None, None] * (P @ P)


def np_logm(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3), ``|psi| <= pi``, of rotation matrices (n, 3, 3).

    Robust near ``pi`` (the axis is taken from the symmetric part there).
    """
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    cos = np.clip((np.einsum("nii->n", R) - 1) / 2, -1.0, 1.0)
    theta = np.arccos(cos)
    w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    sin = np.sin(theta)
    out = np.empty_like(w)
    regular = sin > 1e-6
    out[regular] = w[regular] * (theta[regular] / sin[regular])[:, None]
    near0 = (~regular) & (cos > 0)
    out[near0] = w[near0]
    nearpi = (~regular) & (cos <= 0)
    if np.any(nearpi):
        B = 0.5 * (R[nearpi] + np.transpose(R[nearpi], (0, 2, 1)))
        # (R + R^T)/2 = I + (1 - cos) n n^T near pi: the largest diagonal gives the axis
        M = B - np.eye(3) * cos[nearpi][:, None, None]
        k = np.argmax(np.einsum("nii->ni", M), axis=1)
        n = M[np.arange(len(k)), :, k]
        n /= np.linalg.norm(n, axis=1)[:, None]
        sign = np.sign(np.einsum("ni,ni->n", n, w[nearpi]))
        sign[sign == 0] = 1.0
        out[nearpi] = n * (theta[nearpi] * sign)[:, None]
    return out
