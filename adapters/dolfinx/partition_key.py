# SPDX-License-Identifier: GPL-3.0-or-later
"""A fingerprint of how a structure's mesh and unknowns are split over the ranks.

A checkpoint holds each rank's part of a structure's state (``structures_rank_NNNN.npz``), which
only fits a restart whose ranks hold the same parts. Building the same mesh on the same number of
ranks does not promise that: the graph partitioner may place cells otherwise (seen on case 6.2's
chute on 2 ranks: 3128/3033 owned nodes written, 3084/3077 on the restart). :func:`partition_key`
digests what makes a rank's part: the input indices of its geometry nodes and cells, in local
order, and the global index of each local block of the unknown's space (owned, then ghosts). Equal
keys on every rank mean the per-rank states fit; otherwise :mod:`gipsy_cosim.checkpoint` maps the
partition-free form instead.
"""

from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["partition_key"]


def partition_key(V) -> str:
    """The fingerprint (hex), on this rank, of the partition of function space ``V`` and its mesh."""
    mesh = V.mesh
    imap = V.dofmap.index_map
    n = imap.size_local + imap.num_ghosts
    h = hashlib.sha256()
    h.update(np.asarray([imap.size_local, imap.num_ghosts, V.dofmap.index_map_bs], dtype=np.int64).tobytes())
    h.update(np.asarray(imap.local_to_global(np.arange(n, dtype=np.int32)), dtype=np.int64).tobytes())
    h.update(np.asarray(mesh.geometry.input_global_indices, dtype=np.int64).tobytes())
    h.update(np.asarray(mesh.topology.original_cell_index, dtype=np.int64).tobytes())
    return h.hexdigest()[:32]
