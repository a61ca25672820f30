# SPDX-License-Identifier: GPL-3.0-or-later
"""The compiled rotation exponential, logarithm and point rotations against SciPy and numpy.

Tolerances: matrices and rotation vectors of size <= pi computed in double precision by
different formulas agree to a few ulps of their largest entry; 1e-13 absolute leaves a factor
of ~30 over the worst case seen (3e-15), and is far below any error that changes an angle
visibly (a wrong branch near pi or a lost Taylor term near 0 is 1e-9 or more).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm
from scipy.linalg import logm as scipy_logm

from gipsy_dolfinx import rotations as rot
from gipsy_dolfinx import rotations_native as rn

pytestmark = pytest.mark.skipif(rn.library() is None, reason="no C compiler for the rotations' library")

TOL = 1e-13


def _axes(n: int, rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=(n, 3))
    return a / np.linalg.norm(a, axis=1)[:, None]


def _angles() -> np.ndarray:
    """From 0 through the Taylor threshold (theta^2 = 1e-4) to pi."""
    small = [0.0, 1e-300, 1e-15, 1e-9, 1e-6, 1e-3, 0.0099999, 0.01, 0.0100001]
    near_pi = [np.pi - 1e-3, np.pi - 1e-6, np.pi - 1e-9, np.pi - 1e-12]
    return np.array(small + list(np.linspace(0.05, 3.1, 12)) + near_pi)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def test_expm_against_scipy() -> None:
    rng = np.random.default_rng(1)
    th = _angles()
    psi = _axes(len(th), rng) * th[:, None]
    got = rn.expm(psi)
    ref = np.array([scipy_expm(_skew(p)) for p in psi])
    assert np.abs(got - ref).max() < TOL, np.abs(got - ref).max()
    # rotations: orthogonal with determinant 1 to rounding
    assert np.abs(got @ got.transpose(0, 2, 1) - np.eye(3)).max() < TOL


def test_logm_against_scipy_and_near_pi() -> None:
    rng = np.random.default_rng(2)
    th = _angles()
    psi = _axes(len(th), rng) * th[:, None]
    R = np.array([scipy_expm(_skew(p)) for p in psi])
    got = rn.logm(R)
    # the rotation vectors given (|psi| < pi: the principal value is the one given)
    err = np.abs(got - psi).max(axis=1)
    assert err.max() < TOL, (th[err.argmax()], err.max())
    # and SciPy's logm where it is well conditioned (away from pi)
    away = th < 3.0
    ref = np.array([[L[2, 1], L[0, 2], L[1, 0]] for L in (scipy_logm(r).real for r in R[away])])
    assert np.abs(got[away] - ref).max() < TOL
    # the numpy twin near 0 and away from pi (its axis near pi comes from |w| ~ 1e-6 and less)
    assert np.abs(rot.np_logm(R[away]) - got[away]).max() < TOL


def test_logm_at_pi_exactly() -> None:
    """At pi the axis' sign is arbitrary: |psi| = pi and exp(log R) = R."""
    rng = np.random.default_rng(3)
    n = _axes(6, rng)
    R = 2 * n[:, :, None] * n[:, None, :] - np.eye(3)  # rotation by pi: 2 n n^T - I
    got = rn.logm(R)
    assert np.abs(np.linalg.norm(got, axis=1) - np.pi).max() < TOL
    assert np.abs(rn.expm(got) - R).max() < TOL
    assert np.abs(np.abs(np.einsum("ni,ni->n", got, n)) - np.pi).max() < TOL


def test_point_rotations_against_numpy() -> None:
    """The interpolation of AxisPoints.rotations, exp(sum N_k log(Q_k Q_0^T)) Q_0, and its log."""
    rng = np.random.default_rng(4)
    nb, n, k = 7, 9, 3
    Q = rot.np_expm(_axes(nb, rng) * rng.uniform(0.0, 3.0, nb)[:, None])
    dofs = rng.integers(0, nb, size=(n, k))
    xi = rng.uniform(0.0, 1.0, n)
    xi[:3] = [0.0, 0.5, 1.0]
    N = np.stack([(1 - xi) * (1 - 2 * xi), xi * (2 * xi - 1), 4 * xi * (1 - xi)], axis=1)
    R, psi = rn.point_rotations(Q, dofs, N)
    Qe, Q0 = Q[dofs], Q[dofs][:, 0]
    rel = rot.np_logm(np.einsum("pkij,plj->pkil", Qe, Q0).reshape(-1, 3, 3)).reshape(n, k, 3)
    ref = rot.np_expm(np.einsum("pk,pkc->pc", N, rel)) @ Q0
    assert np.abs(R - ref).max() < TOL
    assert np.abs(psi - rot.np_logm(ref)).max() < TOL
    with pytest.raises(IndexError):
        rn.point_rotations(Q[:2], dofs, N)
