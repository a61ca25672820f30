# SPDX-License-Identifier: GPL-3.0-or-later
"""The place of a shell's support or load on the distributed dolfinx mesh: its nodes, edges, cells.

A ``group`` is selected by the mesh's own entities: the nodes of the group (of its points, edges
or cells in the mesh file, or of a generated edge), the boundary edges all of whose three nodes
are in it and the cells of a surface group (or, for a node group, the cells all of whose six nodes
are in it). Nodes are matched by their input index, never by their coordinates, so the two
coincident nodes of a slit or a fold stay distinct: a clamp on one lip leaves the other free.
A ``box`` selects by coordinates: every node, edge and cell inside it (within the mesh tolerance),
coincident nodes alike. A load without a place (a traction) acts on every cell.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gipsy_dolfinx.shell_mesh import SurfaceMesh

__all__ = ["Place"]


class Place:
    """The local (owned and ghost) nodes, facets and cells of a box, a group or the whole shell.

    Args:
        surface: the serial surface mesh (its groups).
        mesh: the dolfinx mesh built from it (:func:`~.shell_mesh.to_dolfinx`).
        place: an object with ``box`` and ``group`` (both None: the whole shell).
        tol: the coordinate tolerance of a box [m].
    """

    def __init__(self, surface: SurfaceMesh, mesh: Any, place: Any, tol: float) -> None:
        self.mesh = mesh
        self.box = place.box
        self.group = place.group
        self.tol = tol
        self.kind = "box" if self.box is not None else ("group" if self.group is not None else "all")
        x = mesh.geometry.x
        if self.kind == "box":
            lo, hi = (np.asarray(c, float) for c in self.box)
            self._lo, self._hi = lo - tol, hi + tol
            self.node_mask = self._inside(x.T)
        elif self.kind == "group":
            wanted = surface.group_nodes(self.group)
            ids = np.asarray(mesh.geometry.input_global_indices, dtype=np.int64)
            self.node_mask = np.isin(ids, wanted)
            self._cell_group = surface.cell_groups.get(self.group)
        else:
            self.node_mask = np.ones(x.shape[0], bool)

    def _inside(self, x: np.ndarray) -> np.ndarray:
        """Coordinates (3, n) -> inside the box (n,)."""
        return np.all((x.T >= self._lo) & (x.T <= self._hi), axis=1)

    def nodes(self) -> np.ndarray:
        """Local geometry node indices (rows of ``mesh.geometry.x``) of the place."""
        return np.flatnonzero(self.node_mask)

    def facets(self, candidates: np.ndarray) -> np.ndarray:
        """Those of the local facets ``candidates`` that lie in the place (sorted, int32)."""
        from dolfinx.mesh import entities_to_geometry, locate_entities

        tdim = self.mesh.topology.dim
        if self.kind == "box":
            inside = locate_entities(self.mesh, tdim - 1, self._inside)
            return np.intersect1d(inside, candidates).astype(np.int32)
        cand = np.asarray(candidates, dtype=np.int32)
        if self.kind == "all" or cand.size == 0:
            return np.sort(cand)
        geo = entities_to_geometry(self.mesh, tdim - 1, cand, False)
        return np.sort(cand[np.all(self.node_mask[geo], axis=1)]).astype(np.int32)

    def cells(self) -> np.ndarray:
        """Local cell indices (owned and ghost) of the place (sorted, int32)."""
        from dolfinx.mesh import locate_entities

        tdim = self.mesh.topology.dim
        imap = self.mesh.topology.index_map(tdim)
        n_local = imap.size_local + imap.num_ghosts
        if self.kind == "all":
            return np.arange(n_local, dtype=np.int32)
        if self.kind == "box":
            return np.asarray(locate_entities(self.mesh, tdim, self._inside), dtype=np.int32)
        if self._cell_group is not None:
            orig = np.asarray(self.mesh.topology.original_cell_index)
            return np.flatnonzero(np.isin(orig, self._cell_group)).astype(np.int32)
        dm = np.asarray(self.mesh.geometry.dofmap)
        return np.flatnonzero(np.all(self.node_mask[dm], axis=1)).astype(np.int32)
