# SPDX-License-Identifier: GPL-3.0-or-later
"""Belt surfaces: a tangential surface velocity on a mesh wall or a shell (a conveyor belt).

LIGGGHTS (``fix mesh/surface ... surface_vel vx vy vz``, FixMeshSurface::setVel) gives each
triangle the nodal velocity v_s minus its component along the triangle's normal, rescaled to
|v_s|; ``fix wall/gran`` takes a contact's wall velocity from those nodal velocities (barycentric),
so friction and damping act on the slip against the belt while the mesh stays where it is.

* STL walls at rest: LIGGGHTS' own ``surface_vel`` (a moving mesh's ``fix move/mesh`` zeroes the
  nodal velocities at each step, which is why the scene refuses a belt on a moving wall).
* Shells: the coupling helper writes the shell's nodal velocities into the mesh at every DEM step
  (``helper/shell_mesh.cpp``), which would replace LIGGGHTS' surface velocity; so the helper adds the
  belt itself after each update, by LIGGGHTS' rule at the triangle's current normal: a deforming
  belt carries v_node + |v_s| t, t the unit projection of v_s on the triangle's plane.

The velocity must lie in the surface when the run starts (:func:`check_tangential`): a velocity
with a normal component is refused, not projected, since a projection would silently change the
speed the user asked for on a tilted face.
"""

from __future__ import annotations

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = ["TANGENT_TOLERANCE", "belt_faces", "check_tangential", "face_belt_velocity"]

#: Largest |v . n| / |v| accepted on any triangle: a tilted STL in single precision has normals
#: good to about 1e-7; a surface velocity out of the surface by more is refused.
TANGENT_TOLERANCE = 1e-6


def _normals(tris: np.ndarray) -> np.ndarray:
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return n / np.linalg.norm(n, axis=1)[:, None]


def belt_faces(one_sided: np.ndarray | None, count: int) -> np.ndarray:
    """Which of ``count`` triangles a belt's velocity must lie in: all but a shell's rim.

    A shell with ``contact_side: both`` closes its free edges by a rim (face 2 of ``one_sided``,
    :mod:`gipsy_dolfinx.shell_faces`), across the belt's direction where an edge is: the rim takes
    LIGGGHTS' projection (no belt velocity where the rim's normal is along the belt).
    """
    if one_sided is None:
        return np.ones(count, dtype=bool)
    return np.asarray(one_sided) < 2


def check_tangential(
    v: tuple[float, float, float], tris: np.ndarray, path: str, faces: np.ndarray | None = None
) -> None:
    """Refuse ``v`` (at ``path``) if it has a normal component on a triangle of ``tris`` (m, 3, 3).

    ``faces`` (m,) bool: the triangles checked (default all; see :func:`belt_faces`).
    """
    a = np.asarray(v, dtype=float)
    speed = float(np.linalg.norm(a))
    if speed == 0.0:
        return
    off = np.abs(_normals(np.asarray(tris, dtype=float)) @ a) / speed
    if faces is not None:
        off = np.where(faces, off, 0.0)
    k = int(np.argmax(off))
    if off[k] > TANGENT_TOLERANCE:
        n = _normals(np.asarray(tris, dtype=float)[k : k + 1])[0]
        raise ConfigError(
            f"given {a.tolist()} m/s, {off[k]:.3g} of it along the normal {np.round(n, 6).tolist()} of "
            f"triangle {k}, expected a velocity in the surface on every triangle (|v . n| <= "
            f"{TANGENT_TOLERANCE:g} |v|; a curved belt can move only along its straight lines)",
            path,
        )


def face_belt_velocity(v: tuple[float, float, float], normals: np.ndarray) -> np.ndarray:
    """LIGGGHTS' belt velocity of each triangle (m, 3): v minus its normal part, rescaled to |v|."""
    a = np.asarray(v, dtype=float)
    t = a[None, :] - (normals @ a)[:, None] * normals
    mag = np.linalg.norm(t, axis=1)
    out = np.zeros_like(t)
    ok = mag > 0
    out[ok] = t[ok] / mag[ok, None] * np.linalg.norm(a)
    return out
