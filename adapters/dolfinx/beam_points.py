# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's axis: its interval mesh, and points along it mapped to element dofs once.

:func:`axis_mesh` builds the interval mesh (embedded in 3D) of a polyline, elements distributed over
the segments in proportion to their lengths, and an :class:`Axis` that knows, in the GLOBAL axis
order, every element's arc-length range and every FE node's arc length (vertices and, for 3-node
elements, mid-nodes).

:class:`AxisPoints` takes arc-length parameters (the same list on every rank), assigns each point to
exactly one owned cell on exactly one rank, and keeps the cell's block dofs and the Lagrange shape
function values at the point. With it, fields are evaluated at the points and gathered into one
array in the given order on every rank, and point loads are scattered onto the dofs as
``N_i(xi) f`` (vectorized with numpy; no per-point Python loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import basix.ufl
import numpy as np
import ufl
from mpi4py import MPI

from dolfinx import fem, mesh
from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx import rotations as rot
from gipsy_dolfinx.beam_spec import GeometrySpec

__all__ = ["Axis", "AxisPoints", "axis_mesh", "shape_functions"]


@dataclass(frozen=True)
class Axis:
    """The reference axis in global order: element ``e`` spans ``[s0[e], s0[e] + h[e]]``."""

    points: np.ndarray  # polyline points (m, 3)
    s0: np.ndarray  # element start arc lengths (n_el,)
    h: np.ndarray  # element lengths (n_el,)
    x0: np.ndarray  # element start points (n_el, 3)
    direction: np.ndarray  # element unit tangents (n_el, 3)
    node_s: np.ndarray  # arc lengths of all FE nodes, axis order
    degree: int

    @property
    def length(self) -> float:
        """Total length [m]."""
        return float(self.s0[-1] + self.h[-1])

    def locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index and local coordinate in [0, 1] (along the axis) of arc lengths ``s``."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        e = np.clip(np.searchsorted(self.s0, s, side="right") - 1, 0, self.s0.size - 1)
        xi = np.clip((s - self.s0[e]) / self.h[e], 0.0, 1.0)
        return e, xi

    def position(self, s: np.ndarray) -> np.ndarray:
        """Reference positions (n, 3) of arc lengths ``s``."""
        e, xi = self.locate(s)
        return self.x0[e] + (xi * self.h[e])[:, None] * self.direction[e]


def axis_mesh(comm: MPI.Comm, geometry: GeometrySpec, count: int, degree: int) -> tuple[mesh.Mesh, Axis]:
    """The interval mesh of ``geometry`` with ``count`` elements, and its :class:`Axis`."""
    pts = geometry.points
    seg = np.diff(pts, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    nseg = lengths.size
    if count < nseg:
        raise ConfigError(
            f"given {count} elements for {nseg} segments, expected at least one per segment", "elements.count"
        )
    share = lengths / lengths.sum() * count
    n = np.maximum(np.floor(share).astype(int), 1)
    while n.sum() < count:
        n[int(np.argmax(share - n))] += 1
    while n.sum() > count:
        n[int(np.argmax(np.where(n > 1, n - share, -np.inf)))] -= 1
    verts = [pts[0]]
    for i in range(nseg):
        f = np.linspace(0.0, 1.0, n[i] + 1)[1:]
        verts.extend(pts[i] + f[:, None] * seg[i])
    x = np.array(verts)
    h = np.linalg.norm(np.diff(x, axis=0), axis=1)
    s_v = np.concatenate([[0.0], np.cumsum(h)])
    direction = np.diff(x, axis=0) / h[:, None]
    if degree == 1:
        node_s = s_v
    else:
        node_s = np.empty(2 * count + 1)
        node_s[0::2] = s_v
        node_s[1::2] = 0.5 * (s_v[:-1] + s_v[1:])
    axis = Axis(points=pts, s0=s_v[:-1], h=h, x0=x[:-1], direction=direction, node_s=node_s, degree=degree)
    cells = np.stack([np.arange(count), np.arange(1, count + 1)], axis=1).astype(np.int64)
    if comm.rank != 0:
        x, cells = np.zeros((0, 3)), np.zeros((0, 2), dtype=np.int64)
    domain = ufl.Mesh(basix.ufl.element("Lagrange", "interval", 1, shape=(3,)))
    msh = mesh.create_mesh(comm, cells, x, domain)
    return msh, axis


def shape_functions(degree: int, xi: np.ndarray) -> np.ndarray:
    """Lagrange shape functions (n, degree+1) on [0, 1], in basix's dof order (v0, v1, mid)."""
    xi = np.asarray(xi, dtype=float)
    if degree == 1:
        return np.stack([1 - xi, xi], axis=1)
    return np.stack([(1 - xi) * (1 - 2 * xi), xi * (2 * xi - 1), 4 * xi * (1 - xi)], axis=1)


class AxisPoints:
    """Points at arc lengths ``s`` (global order), each owned by one rank (see the module docstring)."""

    def __init__(self, msh: mesh.Mesh, V: fem.FunctionSpace, axis: Axis, s: np.ndarray) -> None:
        self.comm = msh.comm
        self.s = np.asarray(s, dtype=float).ravel()
        self.n = self.s.size
        self.reference = axis.position(self.s)
        e, xi = axis.locate(self.s)
        n_owned = msh.topology.index_map(msh.topology.dim).size_local
        orig = np.asarray(msh.topology.original_cell_index[:n_owned], dtype=np.int64)
        lookup = np.full(axis.s0.size, -1, dtype=np.int64)
        lookup[orig] = np.arange(n_owned)
        mine = lookup[e] >= 0
        self.idx = np.nonzero(mine)[0]
        cells = lookup[e[mine]].astype(np.int32)
        gdofs = msh.geometry.dofmap[cells]
        x_first = msh.geometry.x[gdofs[:, 0]]
        forward = np.linalg.norm(x_first - axis.x0[e[mine]], axis=1) < 1e-8 * axis.length
        xi_c = np.where(forward, xi[mine], 1.0 - xi[mine])
        self.N = shape_functions(axis.degree, xi_c)
        self.dofs = np.asarray(V.dofmap.list[cells], dtype=np.int64)
        counts = self.comm.allgather(int(self.idx.size))
        if sum(counts) != self.n:
            raise RuntimeError(f"axis points: {sum(counts)} of {self.n} points found an owner")
        # one rank owning every point in the given order: a gather is the identity
        self._serial = self.comm.size == 1 and bool(np.array_equal(self.idx, np.arange(self.n)))
        # points at FE nodes (the default coupling points): the shape functions there are exactly
        # one 1 and zeros, so the interpolation is the node's value; its block index per point
        node = (np.count_nonzero(self.N == 1.0, axis=1) == 1) & (np.count_nonzero(self.N, axis=1) == 1)
        self._node_blocks = (
            self.dofs[np.arange(self.N.shape[0]), np.argmax(self.N, axis=1)] if node.all() else None
        )
        # the force part of scatter_loads as one gather and one scatter on flat indices (built
        # once): the terms N_i f_c with N_i != 0, in the order np.add.at visits them there
        rows = 6 * self.dofs[:, :, None] + np.arange(3)[None, None, :]
        cols = 3 * self.idx[:, None, None] + np.arange(3)[None, None, :] + 0 * rows
        weights = np.broadcast_to(self.N[:, :, None], rows.shape)
        keep = weights != 0.0
        self._f_rows, self._f_cols, self._f_weights = rows[keep], cols[keep], weights[keep].copy()
        self._f_unique = np.unique(self._f_rows).size == self._f_rows.size
        self._f_terms = np.empty(self._f_rows.size)

    @property
    def node_blocks(self) -> np.ndarray | None:
        """The block (FE node) index of each owned point when every point sits at an FE node, else None."""
        return self._node_blocks

    def gather(self, local: np.ndarray) -> np.ndarray:
        """Place per-owned-point rows (n_mine, c) into a global (n, c) array on every rank."""
        local = np.asarray(local, dtype=float)
        # columns from the row shape (a rank that owns none of the points has 0 rows: -1 is undefined)
        local = local.reshape(self.idx.size, int(np.prod(local.shape[1:], dtype=np.int64)))
        if self._serial:
            return local.copy()
        parts = self.comm.allgather((self.idx, local))
        out = np.zeros((self.n, max(vals.shape[1] for _, vals in parts)))
        for idx, vals in parts:  # one entry per rank
            if idx.size:
                out[idx] = vals
        return out

    def interpolate(self, values6: np.ndarray, comps: slice) -> np.ndarray:
        """``sum_i N_i f_i`` of the columns ``comps`` of a (n_blocks, 6) array, global (n, c)."""
        if self._node_blocks is not None:  # at nodes: the nodal values (a copy)
            loc = values6[self._node_blocks, comps]
            return loc if self._serial else self.gather(loc)
        loc = np.einsum("pk,pkc->pc", self.N, values6[self.dofs][:, :, comps])
        return self.gather(loc)

    def rotations(self, Q_blocks: np.ndarray) -> np.ndarray:
        """Rotation matrices (n, 3, 3) at the points, interpolated from nodal rotations.

        ``Q(xi) = exp(sum_i N_i log(Q_i Q_0^T)) Q_0`` over the owning element's nodes.
        """
        Qe = Q_blocks[self.dofs]  # (p, k, 3, 3)
        Q0 = Qe[:, 0]
        p, k = Qe.shape[:2]
        rel = rot.np_logm(np.einsum("pkij,plj->pkil", Qe, Q0).reshape(-1, 3, 3)).reshape(p, k, 3)
        psi = np.einsum("pk,pkc->pc", self.N, rel)
        Q = rot.np_expm(psi) @ Q0 if p else np.zeros((0, 3, 3))
        return self.gather(Q.reshape(p, 9)).reshape(self.n, 3, 3)

    def scatter_loads(
        self, local6: np.ndarray, force: np.ndarray, moment: np.ndarray, psi_blocks: np.ndarray | None
    ) -> None:
        """Add ``N_i f`` and ``N_i tangent(psi)^T m`` to a local (ghosted) array of 6-blocks."""
        if self.idx.size == 0:
            return
        arr = local6.reshape(-1, 6)
        self.add_forces(local6, force)
        m = moment[self.idx]
        if np.any(m):
            if psi_blocks is not None:
                psi = np.einsum("pk,pkc->pc", self.N, psi_blocks[self.dofs])
                m = np.einsum("pji,pj->pi", rot.np_tangent(psi), m)
            np.add.at(
                arr,
                (self.dofs[:, :, None], np.arange(3, 6)[None, None, :]),
                self.N[:, :, None] * m[:, None, :],
            )

    def add_forces(self, local: np.ndarray, force: np.ndarray) -> None:
        """Add ``N_i f`` of every point to a flat local (ghosted) array of 6-blocks (no temporaries).

        ``force`` is the (n, 3) array of all points (global order); the index maps are built once.
        The sums are those of :meth:`scatter_loads` bit for bit (the same terms in the same order;
        a zero term adds nothing to a sum that starts at +0).
        """
        terms = self._f_terms
        if terms.size == 0:
            return
        force.reshape(-1).take(self._f_cols, out=terms)
        terms *= self._f_weights
        if self._f_unique:
            local[self._f_rows] += terms
        else:
            np.add.at(local, self._f_rows, terms)

    def add_moment_stiffness(self, A, moment: np.ndarray, psi_blocks: np.ndarray, h: float = 1e-6) -> None:
        """Add ``-N_i N_j d(tangent(psi)^T m)/dpsi`` to the rotation blocks of ``A`` (local indices).

        The derivative is taken by central differences (error ~h^2, far below Newton's tolerance).
        One ``setValuesLocal`` per loaded point: only points with a non-zero moment cost anything.
        """
        if self.idx.size == 0:
            return
        m = moment[self.idx]
        live = np.nonzero(np.any(m != 0, axis=1))[0]
        if live.size == 0:
            return
        from petsc4py import PETSc

        psi = np.einsum("pk,pkc->pc", self.N[live], psi_blocks[self.dofs[live]])
        K = np.empty((live.size, 3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            plus = np.einsum("pji,pj->pi", rot.np_tangent(psi + e), m[live])
            minus = np.einsum("pji,pj->pi", rot.np_tangent(psi - e), m[live])
            K[:, :, j] = (plus - minus) / (2 * h)
        for q, p in enumerate(live):  # one dense block per loaded point
            N = self.N[p]
            rows = (6 * self.dofs[p][:, None] + np.arange(3, 6)[None, :]).ravel().astype(np.int32)
            block = -np.einsum("i,j,ab->iajb", N, N, K[q]).reshape(rows.size, rows.size)
            A.setValuesLocal(rows, rows, block, addv=PETSc.InsertMode.ADD_VALUES)
