# SPDX-License-Identifier: GPL-3.0-or-later
"""The nonlinear shell's stored rotations: singularity-free finite rotations by nodal updates.

The nonlinear shell's rotation unknown is the **incremental** rotation vector ``psi`` of the step
being solved (P2, spatial: the rotation of a node is ``expm(psi) R_n``), relative to the nodal
rotation matrices ``R_n`` of the last converged step, kept at every mesh node
(:attr:`NodalRotations.R`, a P2 tensor field used as storage). At a converged step
(:meth:`NodalRotations.accept`) every node is updated multiplicatively, ``R_n <- expm(psi_i) R_n``
(Rodrigues, :func:`.rotations.np_expm`), and ``psi`` is set back to zero. ``psi`` stays the size of
one step's rotation, so the tangent of the exponential map stays regular (it is singular at
|psi| = 2 pi, where the old total rotation vector met it): a strip rolls up past 2 pi, a free strip
spins any number of turns.

Between the nodes the stored rotation is interpolated relative to a reference rotation per cell
(Crisfield & Jelenic 1999): with ``R_c`` the rotation of the cell's first vertex, the relative
rotation vectors ``phi_i = log(R_i R_c^T)`` of the cell's six nodes (small: the rotation across one
cell) are interpolated with the P2 shape functions, and ``R_n(x) = expm(phi(x)) R_c``
(:meth:`NodalRotations.field`; ``phi`` a discontinuous P2 field, ``R_c`` a cell-wise constant one,
both refreshed at each update). It is exactly orthogonal, objective (a superposed rigid rotation
changes ``R_c`` only), exact at the nodes, and exact for a rotation about one axis varying
quadratically along the cell (the circle of a rolled strip: its curvature is the derivative of
the interpolated angle). Interpolating the nodal matrices themselves was tried first: it is
neither orthogonal nor exact, and its curvature error ``(h kappa)^2 / 12`` made the strip rolled
with 16 cells 1 % too stiff at 0.9 of the full circle. The update at the nodes leaves the field
between them slightly different from ``expm(psi(x)) R_n(x)`` (of the order of the interpolation
error of the step's increment), removed by the next step's Newton iterations.

The total rotation vector is kept beside, for output only (:attr:`NodalRotations.theta`): at
each update the principal value ``log(R_n)`` is continued along its axis onto the branch nearest
the previous vector plus the step's (:func:`continue_branch`), so a rotation about a fixed axis
reads ``-2 pi``, ``-3 pi``...; ``results.h5`` keeps its principal value (``principal_rotation`` of
:mod:`.shell_structure`). Angular rates: the integrator's rates of ``psi`` at the end of a step are
carried to the spatial angular velocity and acceleration (``T(psi) psi'``, ``T(psi) psi''``, the
tangent of :mod:`.rotations`; the term ``T' psi'`` of the acceleration is left out), which the next
step reads as the rates of its own ``psi`` at zero (exact for rotations about a fixed axis).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dolfinx import fem
from gipsy_dolfinx import rotations as rot

__all__ = ["NodalRotations", "continue_branch"]


def continue_branch(principal: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The rotation vectors (n, 3) of the same rotations as ``principal`` nearest ``reference``.

    The rotation vectors of one rotation ``phi n`` (|phi| <= pi) are ``(phi + 2 pi k) n``, k any
    integer; the one nearest ``reference`` has ``k = round((n.reference - phi) / 2 pi)``. The
    identity (phi = 0) takes the axis of the reference.
    """
    p = np.asarray(principal, float).reshape(-1, 3)
    ref = np.asarray(reference, float).reshape(-1, 3)
    phi = np.linalg.norm(p, axis=1)
    r = np.linalg.norm(ref, axis=1)
    tiny = phi < 1e-12
    ref_axis = ref / np.where(r > 0, r, 1.0)[:, None]
    axis = np.where(tiny[:, None], ref_axis, p / np.where(tiny, 1.0, phi)[:, None])
    s = np.einsum("ni,ni->n", axis, ref)
    k = np.round((s - phi) / (2 * np.pi))
    return axis * (phi + 2 * np.pi * k)[:, None]


class NodalRotations:
    """The nodal rotation matrices ``R_n`` and total rotation vectors of a nonlinear shell.

    Args:
        mesh: the shell's dolfinx mesh (P2 geometry: the P2 dofs are the geometry nodes).
        psi_dofs: (n_local_nodes, 3) dofs of the incremental rotation vector in the unknown's
            array, for every local geometry node (``NodeDofs.table[:, 3:]``).
    """

    def __init__(self, mesh: Any, psi_dofs: np.ndarray) -> None:
        VR = fem.functionspace(mesh, ("Lagrange", 2, (3, 3)))
        Vt = fem.functionspace(mesh, ("Lagrange", 2, (3,)))
        #: R_n: the rotation of each node at the last converged step (P2, row-major 3 x 3)
        self.R = fem.Function(VR, name="rotation_n")
        #: the total rotation vector of each node (output only; see the module docstring)
        self.theta = fem.Function(Vt, name="rotation_vector")
        geom = np.asarray(mesh.geometry.dofmap)[:, :6].ravel()
        n = mesh.geometry.x.shape[0]
        rows = {}
        for name, V in (("R", VR), ("theta", Vt)):
            blocks = np.full(n, -1, dtype=np.int64)
            blocks[geom] = np.asarray(V.dofmap.list)[:, :6].ravel()
            rows[name] = blocks
        if np.any(rows["R"] < 0) or np.any(rows["theta"] < 0):
            raise RuntimeError("some mesh nodes have no rotation dofs")
        self._rows_R, self._rows_t = rows["R"], rows["theta"]
        self.psi_dofs = np.asarray(psi_dofs, dtype=np.int64)
        # the interpolation: the reference rotation of each cell (DG0) and the nodes' rotation
        # vectors relative to it (DG2), over every local cell (owned and ghost)
        self._cell_nodes = np.asarray(mesh.geometry.dofmap)[:, :6].astype(np.int64)
        Vc = fem.functionspace(mesh, ("DG", 0, (3, 3)))
        Vp = fem.functionspace(mesh, ("DG", 2, (3,)))
        self.R_cell = fem.Function(Vc, name="rotation_cell")
        self.phi = fem.Function(Vp, name="rotation_relative")
        self._cell_dofs = np.asarray(Vc.dofmap.list)[:, 0].astype(np.int64)
        self._phi_dofs = np.asarray(Vp.dofmap.list)[:, :6].astype(np.int64)
        self.reset()

    def field(self):
        """The stored rotation between the nodes, ``expm(phi(x)) R_c`` (UFL, 3 x 3)."""
        return rot.expm(self.phi) * self.R_cell

    def _refresh(self) -> None:
        """The cells' reference rotations and the nodes' rotations relative to them, from ``R``."""
        Rc = self.matrices()[self._cell_nodes]  # (cells, 6, 3, 3)
        ref = Rc[:, 0]
        rel = Rc @ np.transpose(ref, (0, 2, 1))[:, None]
        self.R_cell.x.array.reshape(-1, 9)[self._cell_dofs] = ref.reshape(-1, 9)
        phi = rot.np_logm(rel.reshape(-1, 3, 3)).reshape(-1, 6, 3)
        self.phi.x.array.reshape(-1, 3)[self._phi_dofs.ravel()] = phi.reshape(-1, 3)
        if self.on_refresh is not None:
            self.on_refresh()

    #: called after the stored rotations changed (e.g. to evaluate them at the quadrature points)
    on_refresh = None

    # ------------------------------------------------------------------ nodal values
    def matrices(self) -> np.ndarray:
        """(n_local_nodes, 3, 3) the stored ``R_n`` at every local node."""
        return self.R.x.array.reshape(-1, 9)[self._rows_R].reshape(-1, 3, 3)

    def vectors(self) -> np.ndarray:
        """(n_local_nodes, 3) the stored total rotation vectors."""
        return self.theta.x.array.reshape(-1, 3)[self._rows_t]

    def _write(self, R: np.ndarray, theta: np.ndarray, nodes: np.ndarray | slice = slice(None)) -> None:
        self.R.x.array.reshape(-1, 9)[self._rows_R[nodes]] = R.reshape(-1, 9)
        self.theta.x.array.reshape(-1, 3)[self._rows_t[nodes]] = theta

    def reset(self) -> None:
        """Every node back to the identity (zero rotation vector)."""
        n = len(self._rows_R)
        self._write(np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3)))
        self.R.x.scatter_forward()
        self.theta.x.scatter_forward()
        self._refresh()

    def set_total(self, nodes: np.ndarray, theta: np.ndarray) -> None:
        """Set the rotation of the (owned) ``nodes`` to the rotation vectors ``theta`` (collective)."""
        theta = np.asarray(theta, float).reshape(-1, 3)
        self._write(rot.np_expm(theta), theta, nodes)
        self.R.x.scatter_forward()
        self.theta.x.scatter_forward()
        self._refresh()

    def total(self, w_array: np.ndarray, nodes: np.ndarray) -> np.ndarray:
        """(len(nodes), 3) the total rotation vectors now, of ``expm(psi) R_n`` at ``nodes``."""
        psi = w_array[self.psi_dofs[nodes]]
        if not np.any(psi):
            return self.vectors()[nodes].copy()
        R = rot.np_expm(psi) @ self.matrices()[nodes]
        return continue_branch(rot.np_logm(R), self.vectors()[nodes] + psi)

    # ------------------------------------------------------------------ step updates
    def transport(self, w_array: np.ndarray, rates: list[np.ndarray]) -> None:
        """Carry rates of ``psi`` (arrays of the unknown's layout) to spatial ones: ``T(psi) r``."""
        psi = w_array[self.psi_dofs]
        if not np.any(psi):
            return
        T = rot.np_tangent(psi)
        for r in rates:
            r[self.psi_dofs] = np.einsum("nij,nj->ni", T, r[self.psi_dofs])

    def accept(self, w_array: np.ndarray) -> None:
        """``R_n <- expm(psi) R_n`` at every local node (owned and ghost alike), then ``psi = 0``."""
        psi = w_array[self.psi_dofs]
        theta = self.vectors()
        R = rot.np_expm(psi) @ self.matrices()
        self._write(R, continue_branch(rot.np_logm(R), theta + psi))
        self._refresh()
        w_array[self.psi_dofs] = 0.0

    # ------------------------------------------------------------------ state
    def save(self) -> dict[str, np.ndarray]:
        """Copies of the stored arrays (the P2 fields' local arrays, ghosts included)."""
        return {"R": self.R.x.array.copy(), "theta": self.theta.x.array.copy()}

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Return to :meth:`save`."""
        self.R.x.array[:] = state["R"]
        self.theta.x.array[:] = state["theta"]
        self._refresh()
