# SPDX-License-Identifier: GPL-3.0-or-later
"""Read STL files (ASCII or binary) in Python and write the clean ASCII copies LIGGGHTS reads."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.files import MAX_MESH_BYTES, read_input_file
from gipsy_cosim.outdir import open_fresh

__all__ = ["read_stl", "write_stl"]


def read_stl(path: Path, where: str = "path") -> np.ndarray:
    """Return the triangles of an STL file as an (m, 3, 3) array; ConfigError if it is not one.

    The file must be a regular data file of bounded size (:mod:`gipsy_cosim.files`).
    """
    data = read_input_file(path, "STL file", where, MAX_MESH_BYTES)
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * n and n > 0:
            rec = np.frombuffer(
                data,
                dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                count=n,
                offset=84,
            )
            tris = rec["v"].astype(float)
            return _checked(tris, path, where)
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise ConfigError(
            f"{where}: given {str(path)!r}, which is neither binary nor ASCII STL, expected an STL file"
        ) from None
    words = text.split()
    if not words or words[0] != "solid":
        raise ConfigError(f"{where}: given {str(path)!r}, expected an STL file (ASCII starting with 'solid')")
    verts = []
    i = 0
    try:
        while i < len(words):
            if words[i] == "vertex":
                verts.append([float(words[i + 1]), float(words[i + 2]), float(words[i + 3])])
                i += 4
            else:
                i += 1
    except (ValueError, IndexError):
        raise ConfigError(
            f"{where}: given {str(path)!r} with a malformed vertex, expected 'vertex x y z'"
        ) from None
    if not verts or len(verts) % 3:
        raise ConfigError(f"{where}: given {str(path)!r} with {len(verts)} vertices, expected 3 per facet")
    return _checked(np.array(verts).reshape(-1, 3, 3), path, where)


def _checked(tris: np.ndarray, path: Path, where: str) -> np.ndarray:
    if not np.all(np.isfinite(tris)):
        raise ConfigError(
            f"{where}: given {str(path)!r} with non-finite coordinates, expected finite numbers"
        )
    area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    scale = max(float(np.ptp(tris.reshape(-1, 3), axis=0).max()), 1e-300)
    if np.any(area <= 1e-12 * scale**2):
        k = int(np.flatnonzero(area <= 1e-12 * scale**2)[0])
        raise ConfigError(
            f"{where}: given {str(path)!r} with a degenerate facet {k}, expected positive areas"
        )
    return tris


def write_stl(path: Path, tris: np.ndarray) -> None:
    """Write triangles (m, 3, 3) as ASCII STL with full double precision."""
    t = np.asarray(tris, dtype=float)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    lines = ["solid gipsy"]
    for k in range(len(t)):
        lines.append("facet normal {:.17g} {:.17g} {:.17g}".format(*n[k]))
        lines.append("outer loop")
        lines.extend("vertex {:.17g} {:.17g} {:.17g}".format(*v) for v in t[k])
        lines.append("endloop")
        lines.append("endfacet")
    lines.append("endsolid gipsy")
    with open_fresh(Path(path)) as fh:  # never through a link planted in the output folder
        fh.write("\n".join(lines) + "\n")
