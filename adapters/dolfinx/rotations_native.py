# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's rotations at axis points for output, in one compiled call.

A frame of a nonlinear beam reports, at each coupling point, the rotation interpolated from the
nodal rotations of its element, ``Q = exp(sum_k N_k log(Q_k Q_0^T)) Q_0``
(:meth:`.beam_points.AxisPoints.rotations`), and its rotation vector ``log(Q)``. In numpy that is
a logarithm of every element node of every point and an exponential per point, some thirty array
operations on a few dozen 3x3 matrices (~0.25 ms a frame on case 6.1's 21 points); here it is one C
loop (a few microseconds).

The closed forms (``theta = |psi|``, ``P = skew(psi)``):

* ``exp(psi) = I + sin(theta)/theta P + 2 sin^2(theta/2)/theta^2 P^2``, the second coefficient
  in its half-angle form (no cancellation in ``1 - cos``), both by their Taylor series for
  ``theta^2 < 1e-4`` (truncation below 1e-16);
* ``log(R)``: with ``w`` the axial vector of ``(R - R^T)/2`` (``sin(theta) n``) and
  ``c = (tr R - 1)/2`` (``cos theta``), ``theta = atan2(|w|, c)``, accurate from 0 to pi (no
  ``arccos`` near 1). For ``c >= 0`` the vector is ``theta/|w| w``; for ``c < 0`` the axis comes
  from the symmetric part, ``(R + R^T)/2 - c I = (1 - c) n n^T`` (its column of largest diagonal,
  normalized; the sign of ``n . w``), which keeps it exact near pi, where ``|w|`` vanishes. The
  result has ``|psi| <= pi``.

Same formulas as :mod:`.rotations`' ``np_expm``/``np_logm`` up to rounding (not bit for bit: a
different order of the same sums); ``tests/beam/test_rotations_native.py`` checks them against
SciPy's ``expm``/``logm`` and the numpy path. The library is compiled with ``cc`` (or ``$CC``) into
``$GIPSY_CACHE`` (as :mod:`.beam_native_lib`); without a compiler the numpy path is used.
"""

from __future__ import annotations

import ctypes
import os

import numpy as np

from gipsy_cosim.cbuild import compiled

__all__ = ["SOURCE", "library", "PointRotations", "point_rotations", "expm", "logm"]

SOURCE = r"""
#include <math.h>
#include <stdint.h>

static void rot_exp(const double *p, double *R) {
  double t2 = p[0]*p[0] + p[1]*p[1] + p[2]*p[2], a, b;
  if (t2 < 1e-4) {
    a = 1.0 - t2/6.0 + t2*t2/120.0;
    b = 0.5 - t2/24.0 + t2*t2/720.0;
  } else {
    double t = sqrt(t2), h = sin(0.5*t)/(0.5*t);
    a = sin(t)/t;
    b = 0.5*h*h;
  }
  double P[9] = {0.0, -p[2], p[1], p[2], 0.0, -p[0], -p[1], p[0], 0.0};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double pp = P[3*i]*P[j] + P[3*i+1]*P[3+j] + P[3*i+2]*P[6+j];
      R[3*i+j] = (i == j ? 1.0 : 0.0) + a*P[3*i+j] + b*pp;
    }
}

static void rot_log(const double *R, double *out) {
  double w0 = 0.5*(R[7] - R[5]), w1 = 0.5*(R[2] - R[6]), w2 = 0.5*(R[3] - R[1]);
  double c = 0.5*(R[0] + R[4] + R[8] - 1.0);
  double s = sqrt(w0*w0 + w1*w1 + w2*w2);
  double theta = atan2(s, c);
  if (c >= 0.0) {
    double f = s > 0.0 ? theta/s : 1.0;
    out[0] = f*w0; out[1] = f*w1; out[2] = f*w2;
    return;
  }
  double M[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) M[3*i+j] = 0.5*(R[3*i+j] + R[3*j+i]) - (i == j ? c : 0.0);
  int k = 0;
  if (M[4] > M[3*k+k]) k = 1;
  if (M[8] > M[3*k+k]) k = 2;
  double n0 = M[k], n1 = M[3+k], n2 = M[6+k];
  double nn = sqrt(n0*n0 + n1*n1 + n2*n2);
  double sign = (n0*w0 + n1*w1 + n2*w2) < 0.0 ? -1.0 : 1.0;
  double f = sign*theta/nn;
  out[0] = f*n0; out[1] = f*n1; out[2] = f*n2;
}

void rot_expm(int64_t n, const double *psi, double *R) {
  for (int64_t i = 0; i < n; i++) rot_exp(psi + 3*i, R + 9*i);
}

void rot_logm(int64_t n, const double *R, double *psi) {
  for (int64_t i = 0; i < n; i++) rot_log(R + 9*i, psi + 3*i);
}

/* Q (nb, 3, 3) nodal rotations; dofs, N (n, k): each point's element nodes and shape values;
   out R (n, 3, 3) = exp(sum_j N_j log(Q_j Q_0^T)) Q_0 and psi (n, 3) = log(R). */
void rot_points(int64_t n, int64_t k, const double *Q, const int64_t *dofs, const double *N,
                double *R, double *psi) {
  for (int64_t p = 0; p < n; p++) {
    const double *Q0 = Q + 9*dofs[p*k];
    double s[3] = {0.0, 0.0, 0.0}, A[9], l[3], E[9];
    for (int64_t j = 0; j < k; j++) {
      const double *Qj = Q + 9*dofs[p*k + j];
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
          A[3*a+b] = Qj[3*a]*Q0[3*b] + Qj[3*a+1]*Q0[3*b+1] + Qj[3*a+2]*Q0[3*b+2];
      rot_log(A, l);
      double w = N[p*k + j];
      s[0] += w*l[0]; s[1] += w*l[1]; s[2] += w*l[2];
    }
    rot_exp(s, E);
    double *Rp = R + 9*p;
    for (int a = 0; a < 3; a++)
      for (int b = 0; b < 3; b++)
        Rp[3*a+b] = E[3*a]*Q0[b] + E[3*a+1]*Q0[3+b] + E[3*a+2]*Q0[6+b];
    rot_log(Rp, psi + 3*p);
  }
}
"""

#: compiler flags (no fused multiply-adds: the same sums on every machine)
FLAGS = ["-O2", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99"]

_LIB: ctypes.CDLL | None = None
_TRIED = False


def _build() -> ctypes.CDLL:
    lib = compiled("rotations", SOURCE, FLAGS)
    P, I64 = ctypes.c_void_p, ctypes.c_int64
    lib.rot_expm.argtypes = [I64, P, P]
    lib.rot_logm.argtypes = [I64, P, P]
    lib.rot_points.argtypes = [I64, I64, P, P, P, P, P]
    for f in (lib.rot_expm, lib.rot_logm, lib.rot_points):
        f.restype = None
    return lib


def library() -> ctypes.CDLL | None:
    """The compiled library (built at the first call); None without a compiler or when it fails.

    ``GIPSY_BEAM_NATIVE=0`` (the beam's switch to its Python paths) turns it off as well.
    """
    global _LIB, _TRIED
    if not _TRIED:
        _TRIED = True
        if os.environ.get("GIPSY_BEAM_NATIVE", "1").strip() != "0":
            try:
                _LIB = _build()
            except OSError:  # no compiler, a compile error, an unwritable cache
                _LIB = None
    return _LIB


def _f8(a: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).reshape(shape)


def expm(psi: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of rotation vectors (n, 3) (the compiled library must load)."""
    lib = library()
    assert lib is not None
    p = _f8(psi, (-1, 3))
    out = np.empty((p.shape[0], 3, 3))
    lib.rot_expm(p.shape[0], p.ctypes.data, out.ctypes.data)
    return out


def logm(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (n, 3), ``|psi| <= pi``, of rotation matrices (n, 3, 3) (the library must load)."""
    lib = library()
    assert lib is not None
    r = _f8(R, (-1, 3, 3))
    out = np.empty((r.shape[0], 3))
    lib.rot_logm(r.shape[0], r.ctypes.data, out.ctypes.data)
    return out


class PointRotations:
    """The rotations at fixed points: element nodes ``dofs`` (n, k) and shape values ``N`` (n, k).

    ``self(Q)`` gives ``(R, psi)``: ``R = exp(sum_j N_j log(Q_j Q_0^T)) Q_0`` (n, 3, 3) from the
    nodal rotations ``Q`` (nb, 3, 3) and ``psi = log(R)`` (n, 3), new arrays (see the module
    docstring). The compiled library must load (:func:`library`).
    """

    def __init__(self, dofs: np.ndarray, N: np.ndarray, n_blocks: int) -> None:
        lib = library()
        if lib is None:
            raise OSError("the rotations' compiled library is not available")
        self._fn = lib.rot_points
        self.dofs = np.ascontiguousarray(dofs, dtype=np.int64)
        self.N = _f8(N, self.dofs.shape)
        self.n, self.k = self.dofs.shape
        if self.n and (self.dofs.min() < 0 or self.dofs.max() >= n_blocks):
            raise IndexError(f"dofs: given blocks {self.dofs.min()}..{self.dofs.max()}, expected "
                             f"0..{n_blocks - 1}")
        self.n_blocks = n_blocks

    def __call__(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(R, psi)`` from ``Q`` (nb, 3, 3) with nb the blocks given at construction."""
        if Q.shape != (self.n_blocks, 3, 3) or Q.dtype != np.float64 or not Q.flags.c_contiguous:
            Q = _f8(Q, (self.n_blocks, 3, 3))
        R, psi = np.empty((self.n, 3, 3)), np.empty((self.n, 3))
        self._fn(self.n, self.k, Q.ctypes.data, self.dofs.ctypes.data, self.N.ctypes.data, R.ctypes.data,
                 psi.ctypes.data)
        return R, psi


def point_rotations(Q: np.ndarray, dofs: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:class:`PointRotations` once: ``(R, psi)`` at the points ``dofs``, ``N`` from ``Q``."""
    q = _f8(Q, (-1, 3, 3))
    return PointRotations(dofs, N, q.shape[0])(q)
