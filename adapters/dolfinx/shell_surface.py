# SPDX-License-Identifier: GPL-3.0-or-later
"""The shell's coupling surface: its nodes in a fixed global order, and consistent nodal loads.

The coupling nodes are the nodes of the input mesh, in the input order (the same on every rank,
whatever the partition). Each 6-node triangle is exposed as 4 linear sub-triangles (corner, corner,
corner and the middle one), in input cell order and with the input orientation.

Values on owned dofs are gathered into global ``(n, 3)`` arrays with one ``Allreduce`` (each node is
owned by exactly one rank), and global arrays are scattered back by indexing: no per-node Python
loop. :meth:`CouplingSurface.nodal_loads` turns forces at arbitrary points of the (deformed)
surface into consistent nodal forces with the P2 shape functions of the triangle that holds each
point, identically on every rank.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

__all__ = ["CouplingSurface", "p2_shape", "sub_triangles"]


def p2_shape(xi: np.ndarray, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P2 shape functions (gmsh node order) and their derivatives at (xi, eta): each (..., 6)."""
    l0, l1, l2 = 1 - xi - eta, xi, eta
    N = np.stack(
        [l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), 4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0], -1
    )
    dxi = np.stack([-(4 * l0 - 1), 4 * l1 - 1, 0 * xi, 4 * (l0 - l1), 4 * l2, -4 * l2], -1)
    deta = np.stack([-(4 * l0 - 1), 0 * xi, 4 * l2 - 1, -4 * l1, 4 * l1, 4 * (l0 - l2)], -1)
    return N, dxi, deta


def sub_triangles(cells: np.ndarray) -> np.ndarray:
    """The 4 linear sub-triangles (4m, 3) of 6-node triangles (m, 6) in gmsh order."""
    c = cells
    tri = np.stack(
        [c[:, [0, 3, 5]], c[:, [3, 1, 4]], c[:, [5, 4, 2]], c[:, [3, 4, 5]]],
        axis=1,
    )
    return tri.reshape(-1, 3).astype(np.int64)


class CouplingSurface:
    """Global node order, gather/scatter of nodal values, and consistent point loads.

    Args:
        owned_ids: input (global) node index of each node this rank owns.
        surface: the serial :class:`~.shell_mesh.SurfaceMesh` (the same object on every rank).
        comm: the communicator.
    """

    def __init__(self, owned_ids: np.ndarray, surface, comm) -> None:
        self.comm = comm
        self.n_nodes = surface.n_nodes
        self.cells = np.asarray(surface.cells, np.int64)
        self.reference_points = np.asarray(surface.points, np.float64)
        self.triangles = sub_triangles(self.cells)
        self.owned_ids = np.asarray(owned_ids, np.int64)
        self.n_owned = len(self.owned_ids)
        check = np.zeros(self.n_nodes, np.int64)
        np.add.at(check, self.owned_ids, 1)
        self.comm.Allreduce(MPI.IN_PLACE, check, op=MPI.SUM)
        if not np.all(check == 1):
            raise RuntimeError("the shell's dofs do not cover each input node exactly once")

    def gather(self, owned: np.ndarray) -> np.ndarray:
        """Owned nodal values (n_owned, k) -> global array (n_nodes, k), same on every rank."""
        owned = np.asarray(owned, np.float64)
        out = np.zeros((self.n_nodes, owned.shape[1]), np.float64)
        out[self.owned_ids] = owned
        self.comm.Allreduce(MPI.IN_PLACE, out, op=MPI.SUM)
        return out

    def scatter(self, values: np.ndarray) -> np.ndarray:
        """Global (n_nodes, k) -> the rows of the owned nodes."""
        return np.asarray(values)[self.owned_ids]

    # ------------------------------------------------------------------ consistent point loads
    def locate(self, positions: np.ndarray, points: np.ndarray, candidates: int = 4, iterations: int = 8):
        """Cell and (xi, eta) of the point of the surface nearest each point.

        ``positions`` are the current node coordinates (n_nodes, 3). Gauss-Newton on the P2 map
        of the ``candidates`` cells with the nearest centroids; the result is clipped to the cell.
        """
        pts = np.asarray(points, np.float64).reshape(-1, 3)
        X = positions[self.cells]  # (m, 6, 3)
        centroids = X.mean(axis=1)
        k = min(candidates, len(self.cells))
        cand = np.empty((len(pts), k), np.int64)
        c2 = (centroids**2).sum(1)
        for s in range(0, len(pts), 1024):  # |p - c|^2 up to |p|^2, by one matrix product per chunk
            d2 = c2[None, :] - 2.0 * (pts[s : s + 1024] @ centroids.T)
            cand[s : s + 1024] = np.argpartition(d2, k - 1, axis=1)[:, :k]
        Xc = X[cand]  # (p, k, 6, 3)
        xi = np.full(cand.shape, 1 / 3)
        eta = np.full(cand.shape, 1 / 3)
        target = pts[:, None, :]

        def at(w):  # (p, k, 6) weights x (p, k, 6, 3) nodes -> (p, k, 3)
            return np.matmul(w[..., None, :], Xc)[..., 0, :]

        for _ in range(iterations):
            N, dN1, dN2 = p2_shape(xi, eta)
            x, t1, t2 = at(N), at(dN1), at(dN2)
            r = target - x
            a11, a12, a22 = (t1 * t1).sum(-1), (t1 * t2).sum(-1), (t2 * t2).sum(-1)
            b1, b2 = (t1 * r).sum(-1), (t2 * r).sum(-1)
            det = a11 * a22 - a12 * a12
            xi = xi + (a22 * b1 - a12 * b2) / det
            eta = eta + (a11 * b2 - a12 * b1) / det
            xi, eta = np.clip(xi, 0.0, 1.0), np.clip(eta, 0.0, 1.0)
            over = xi + eta > 1.0
            s_ = np.maximum(xi + eta, 1.0)
            xi = np.where(over, xi / s_, xi)
            eta = np.where(over, eta / s_, eta)
        N, _, _ = p2_shape(xi, eta)
        dist = np.linalg.norm(target - at(N), axis=-1)
        best = np.argmin(dist, axis=1)
        rows = np.arange(len(pts))
        return cand[rows, best], xi[rows, best], eta[rows, best], dist[rows, best]

    def nodal_loads(self, positions: np.ndarray, points: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Consistent nodal values (n_nodes, 3) of forces (or moments) acting at points.

        Each force is shared by the 6 nodes of its triangle with the P2 shape functions at the
        point (so the resultant and the work in any P2 displacement are exact).
        """
        f = np.asarray(forces, np.float64).reshape(-1, 3)
        out = np.zeros((self.n_nodes, 3))
        if len(f) == 0:
            return out
        cell, xi, eta, _ = self.locate(positions, points)
        N, _, _ = p2_shape(xi, eta)  # (p, 6)
        nodes = self.cells[cell]  # (p, 6)
        np.add.at(out, nodes.ravel(), (N[:, :, None] * f[:, None, :]).reshape(-1, 3))
        return out
