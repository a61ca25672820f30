# SPDX-License-Identifier: GPL-3.0-or-later
"""Shell contact triangulations: the split of 6-node triangles into 4 linear sub-triangles."""

from __future__ import annotations

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = ["split_p2"]


def split_p2(triangles6: np.ndarray) -> np.ndarray:
    """Split 6-node triangles (m, 6) into 4 linear triangles each, (4 m, 3), on the same nodes.

    Node order of a 6-node triangle: corners 0, 1, 2, then mid-edge nodes 3 (0-1), 4 (1-2),
    5 (2-0) (gmsh/meshio/VTK order). Sub-triangles keep the parent's orientation:
    (0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5), in that order for each parent, so sub-triangle
    4 k + j belongs to parent k. The shell's nodes stay the coupling points.
    """
    t = np.asarray(triangles6)
    if t.ndim != 2 or t.shape[1] != 6:
        raise ConfigError(f"triangles: given shape {t.shape}, expected (m, 6) for 6-node triangles")
    sub = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]])
    return t[:, sub].reshape(-1, 3)
