# SPDX-License-Identifier: GPL-3.0-or-later
"""Sanity of a mesh file's contents before a shell is built on it: finite points, valid node indices.

meshio reads what it is given: a NaN coordinate stays NaN, and in gmsh's ASCII format a negative
node number becomes a negative index that numpy wraps around to another node (a silently wrong
mesh). :func:`check_msh_nodes` reads the ``$Elements`` section of an ASCII ``.msh`` (versions 2 and
4) for node numbers < 1 before meshio does; :func:`check_points_and_cells` checks what meshio read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = ["check_msh_nodes", "check_points_and_cells"]


def check_msh_nodes(path: Path, data: bytes) -> None:
    """Refuse an ASCII gmsh file whose elements refer to a node number < 1 (gmsh numbers from 1)."""
    if not data.startswith(b"$MeshFormat"):
        return
    lines = data.split(b"\n", 3)
    version = lines[1].split() if len(lines) > 1 else []
    if len(version) < 2 or version[1] != b"0":  # binary files: meshio's own reader
        return
    start = data.find(b"$Elements")
    end = data.find(b"$EndElements", start)
    if start < 0 or end < 0:
        return
    rows = data[start:end].split(b"\n")[2:]
    v4 = version[0].startswith(b"4")
    left = 0
    for k, row in enumerate(rows):
        words = row.split()
        if not words:
            continue
        try:
            if v4:
                if left == 0:  # a block header: entityDim entityTag elementType numElementsInBlock
                    left = int(words[3]) if len(words) == 4 else 0
                    continue
                left -= 1
                nodes = words[1:]
            else:  # id type ntags tags... nodes...
                nodes = words[3 + int(words[2]) :] if len(words) > 3 else []
        except ValueError:
            return  # not a gmsh file after all: meshio says what is wrong
        bad = [n for n in nodes if n.startswith(b"-") or n == b"0"]
        if bad:
            raise ConfigError(
                f"given mesh file {str(path)!r} whose element line {k + 1} of $Elements refers to node "
                f"{bad[0].decode(errors='replace')}, expected node numbers from 1"
            )


def check_points_and_cells(path: Path, points: np.ndarray, blocks: list) -> None:
    """Finite coordinates; every cell's node indices in 0..n-1 and distinct."""
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise ConfigError(
            f"given mesh file {str(path)!r} with a non-finite coordinate at node {int(bad[0])} "
            f"({points[bad[0]].tolist()}), expected finite numbers"
        )
    n = len(points)
    for b, block in enumerate(blocks):
        cells = np.asarray(block.data)
        if not cells.size or cells.ndim != 2:
            continue
        out = ((cells < 0) | (cells >= n)).any(axis=1)
        s = np.sort(cells, axis=1)
        repeated = (s[:, 1:] == s[:, :-1]).any(axis=1) if cells.shape[1] > 1 else np.zeros(len(cells), bool)
        if out.any() or repeated.any():
            k = int(np.flatnonzero(out | repeated)[0])
            what = f"expected node indices 0..{n - 1}" if out[k] else "expected distinct nodes"
            raise ConfigError(
                f"given mesh file {str(path)!r} whose {block.type} cell {k} (block {b}) has the nodes "
                f"{cells[k].tolist()}, {what}"
            )
