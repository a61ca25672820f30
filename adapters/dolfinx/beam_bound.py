# SPDX-License-Identifier: GPL-3.0-or-later
"""A beam's coupling surface bound to arrays the coupling manager owns: one call per coupling step.

:meth:`BeamStructure.bind <gipsy_dolfinx.beam_structure.BeamStructure.bind>` hands the beam, once,
the manager's load arrays (the mean force and moment of the coming step, or the end loads) and the
arrays of the surface state it gets back (positions, velocities, spins at the coupling points).
:meth:`~gipsy_dolfinx.beam_structure.BeamStructure.advance_bound` then does what ``write`` x 2,
``advance`` and ``read`` x 2 or 3 do, with no validated copies, no per-call dict look-ups and no
gathers on one rank: the loads are taken into the beam's point-load arrays, the step is solved
and the state is interpolated straight into the manager's arrays through index maps built once.

The arithmetic is that of the separate calls: the loads go through the same products and sums
(:func:`~gipsy_dolfinx.mean_loads.to_end_load`'s, with a scratch array for its quotient); the
interpolation sums the shape-function terms ``N_k f_k`` of each point in the element's dof order,
as the ``einsum`` of :meth:`AxisPoints.interpolate <gipsy_dolfinx.beam_points.AxisPoints.interpolate>`
does (the same values to the last bit on case 6.1). On several ranks the state goes through the
gathering reads.
"""

from __future__ import annotations

import math
import time

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.beam_points import AxisPoints
from gipsy_dolfinx.mean_loads import impulse_weight

__all__ = ["PointMap", "SurfaceReader", "BoundSurface"]

_add_reduce = np.add.reduce  # (array, axis, dtype, out, keepdims, initial)

try:  # SciPy's compiled CSR product y += A x (private module; without it, the NumPy path)
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - SciPy is a dependency of the environment
    _csr_matvec = None


class PointMap:
    """``sum_k N_k f_k`` of three components of a flat (n_blocks * 6) array, into a caller's (n, 3) array.

    One process owning every point (in order) only. The map is a sparse matrix, one row per point
    and component, its k entries in the element's node order; one compiled CSR product
    (SciPy's ``csr_matvec``, which sums ``0 + N_0 f_0 + N_1 f_1 + ...`` in the stored order) gives
    each value as the ``einsum`` sums it. Checked once, at construction, against the NumPy path
    (``take`` of the dofs, one product, the sum over the nodes) on values with signed zeros and
    mixed magnitudes: a build that contracts the products and sums (FMA) or reorders them differs
    and falls back to that path.
    """

    def __init__(self, pts: AxisPoints, first: int) -> None:
        p, k = pts.dofs.shape
        if k >= 8:
            raise ValueError(f"internal: PointMap of {k} nodes per element, expected at most 7")
        self.k = k
        self.index = (6 * pts.dofs[:, :, None] + first + np.arange(3)[None, None, :]).reshape(-1)
        self.weights = np.broadcast_to(pts.N[:, :, None], (p, k, 3)).copy()
        self.terms = np.empty((p, k, 3))
        self._flat = self.terms.reshape(-1)  # a view, made once
        # the CSR form: row 3 i + c holds N[i, j] at column 6 dofs[i, j] + first + c, j in order
        self.rows = 3 * p
        self.indptr = np.arange(0, 3 * p * k + 1, k, dtype=np.intc)
        self.columns = np.ascontiguousarray(
            (6 * pts.dofs[:, None, :] + first + np.arange(3)[None, :, None]).reshape(-1), dtype=np.intc
        )
        self.data = np.ascontiguousarray(np.broadcast_to(pts.N[:, None, :], (p, 3, k)).reshape(-1))
        self.size = int(self.index.max(initial=-1)) + 1  # the flat arrays must be at least this long
        self.compiled = _csr_matvec is not None and self._same_sums()

    def _numpy(self, flat: np.ndarray, out: np.ndarray) -> None:
        t = self.terms
        flat.take(self.index, out=self._flat)
        np.multiply(t, self.weights, out=t)
        # the sum over the k nodes from +0, in node order, as einsum sums (a -0.0 term gives +0.0):
        # a reduction over fewer than 8 terms is sequential (numpy's pairwise sum starts at 8)
        _add_reduce(t, 1, None, out, False, 0.0)

    def _same_sums(self) -> bool:
        """Whether the compiled product gives the NumPy path's values bit for bit (tried on a sample)."""
        rng = np.random.default_rng(20261217)
        a, b = np.empty((self.rows // 3, 3)), np.empty((self.rows // 3, 3))
        for _ in range(8):
            flat = rng.standard_normal(self.size) * 10.0 ** rng.integers(-12, 12, self.size)
            flat[rng.random(self.size) < 0.25] = -0.0
            self._numpy(flat, a)
            b.fill(0.0)
            _csr_matvec(self.rows, self.size, self.indptr, self.columns, self.data, flat, b.reshape(-1))
            if a.tobytes() != b.tobytes():
                return False
        return True

    def __call__(self, flat: np.ndarray, out: np.ndarray) -> None:
        """Interpolate into ``out`` (n, 3)."""
        if (
            self.compiled
            and flat.ndim == 1
            and flat.shape[0] >= self.size
            and out.size == self.rows
            and flat.dtype == np.float64
            and flat.flags.c_contiguous
            and out.flags.c_contiguous
        ):
            out.fill(0.0)  # the product adds into it: 0 + N_0 f_0 + ...
            _csr_matvec(self.rows, flat.shape[0], self.indptr, self.columns, self.data, flat, out.reshape(-1))
            return
        self._numpy(flat, out)


class SurfaceReader:
    """The coupling points' positions, velocities and spins into caller arrays (one rank owning them all).

    What :meth:`BeamModel.positions_at <gipsy_dolfinx.beam_model.BeamModel.positions_at>`,
    ``velocities_at`` and the spin read compute, bit for bit, with no temporaries but the terms.
    """

    def __init__(self, m: object) -> None:
        pts = m.contact  # type: ignore[attr-defined]
        self.disp = PointMap(pts, 0)
        self.spin = PointMap(pts, 3)
        self.reference = pts.reference
        self._arrays: tuple = (None, None, None, None)  # (w Function, its array, v Function, its array)

    def _views(self, m: object) -> tuple:
        wf, vf = m.w, m.velocity_function  # type: ignore[attr-defined]
        a = self._arrays
        if a[0] is not wf or a[2] is not vf:  # a Function's array is its storage for its lifetime
            a = self._arrays = (wf, wf.x.array, vf, vf.x.array)
        return a

    def position(self, m: object, out: np.ndarray) -> None:
        """Positions [m]: reference + displacement, as positions_at adds them."""
        self.disp(self._views(m)[1], out)
        out += self.reference

    def velocity(self, m: object, out: np.ndarray) -> None:
        """Velocities [m/s]."""
        self.disp(self._views(m)[3], out)

    def angular_velocity(self, m: object, out: np.ndarray) -> None:
        """Spins [rad/s]."""
        self.spin(self._views(m)[3], out)


class BoundSurface:
    """One beam's bound arrays and the maps that fill them (see the module docstring)."""

    def __init__(
        self,
        structure: object,
        force: np.ndarray,
        moment: np.ndarray | None,
        x: np.ndarray,
        v: np.ndarray,
        w: np.ndarray | None,
    ) -> None:
        m = structure._ensure()  # type: ignore[attr-defined]
        n = m.contact.n
        for name, a in (("force", force), ("moment", moment), ("x", x), ("v", v), ("w", w)):
            if a is not None and (a.dtype != np.float64 or a.shape != (n, 3) or not a.flags.c_contiguous):
                raise ConfigError(
                    f"{structure.name}.{name}: given an array of {a.dtype} {a.shape}, expected a "  # type: ignore[attr-defined]
                    f"contiguous float64 array of shape ({n}, 3) to bind"
                )
        self.structure = structure
        self.force, self.moment, self.x, self.v, self.w = force, moment, x, v, w
        self.reader = SurfaceReader(m) if m.contact._serial else None
        self.scratch = np.empty((n, 3))
        self._gamma_of: object = None  # the integrator whose impulse weight is kept
        self._gamma: float | None = None
        self._keep: float | None = None  # -(1 - gamma) / gamma, the factor on the last end load

    def take_loads(self, m: object, mean: bool) -> None:
        """The bound loads into the beam's point loads (as ``write`` and ``_take_loads`` do)."""
        c = m.contact  # type: ignore[attr-defined]
        if mean:
            integ = m.integrator  # type: ignore[attr-defined]
            if integ is not self._gamma_of:
                g = impulse_weight(integ)
                self._gamma_of, self._gamma = integ, g
                self._keep = None if g is None else -(1.0 - g) / g
            g = self._gamma
        pairs = (("contact_force", self.force, c.force), ("contact_moment", self.moment, c.moment))
        for name, src, dst in pairs:
            if src is None:
                continue
            # finite: one sum (ndarray.sum's reduction, without its wrapper); the full test only then
            if not math.isfinite(float(_add_reduce(src, None))) and not np.all(np.isfinite(src)):
                raise ConfigError(
                    f"given {name} with non-finite values, expected finite values of shape {src.shape}"
                )
            if not mean or g is None:
                np.copyto(dst, src)
            else:  # to_end_load, its quotient into a scratch array
                dst *= self._keep
                np.divide(src, g, out=self.scratch)
                dst += self.scratch

    def put_state(self, m: object) -> float:
        """The surface state into the bound arrays; the seconds it took (the exchange's share)."""
        t0 = time.perf_counter()
        r = self.reader
        if r is None:  # several ranks: the gathering reads
            s = self.structure
            self.x[...] = s.read(s.name, "surface_position")  # type: ignore[attr-defined]
            self.v[...] = s.read(s.name, "surface_velocity")  # type: ignore[attr-defined]
            if self.w is not None:
                self.w[...] = s.read(s.name, "surface_angular_velocity")  # type: ignore[attr-defined]
            return time.perf_counter() - t0
        r.position(m, self.x)
        r.velocity(m, self.v)
        if self.w is not None:
            r.angular_velocity(m, self.w)
        return time.perf_counter() - t0
