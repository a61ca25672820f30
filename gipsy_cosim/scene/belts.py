# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks of belt surfaces (``surface_velocity``), run when a scene is parsed.

A belt is a surface whose material moves along itself at a tangential velocity v_s while its
shape stays (LIGGGHTS' ``fix mesh/surface ... surface_vel``, the usual model of a conveyor belt):
contacts see the surface moving at v_s (friction and damping act on the slip against it), but the
surface does not move. Where it is accepted:

* ``dem.walls[i].surface_velocity`` on a mesh wall that does not move (``velocity`` zero): LIGGGHTS'
  ``fix move/mesh`` resets the mesh's node velocities at every step, so a belt velocity on a moving
  mesh would be lost;
* ``structures[i].surface_velocity`` on a shell, added to the shell's own nodal velocities at every
  step (the coupling moves the nodes; :mod:`gipsy_liggghts.belts`).

Refused: on a plane wall (LIGGGHTS 3.8's plane walls have only ``fix wall/gran ... shear dim v``:
one axis, and for a plane, which has no axis (``PrimitiveWall::axis()`` is -1), it stores v at
``shearAxisVec_[-1]``, out of bounds; give the plane as a mesh wall), on a beam (its contact
spheres are atoms: no surface to slide) and on other structures than shells.

That the velocity lies in the surface is checked where the surface is known, by the adapter
(:mod:`gipsy_liggghts.belts`).
"""

from __future__ import annotations

from typing import Any

from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.schema import Beam, MeshWall, PlaneWall

__all__ = ["check_belts"]


def check_belts(s: Any) -> None:
    """Refuse a surface velocity where no belt can be (path ``dem.walls[i]`` or ``structures[i]``)."""
    walls = s.dem.walls if s.dem is not None else []
    for i, w in enumerate(walls):
        v = w.surface_velocity
        if v is None or not any(v):
            continue
        path = f"dem.walls[{i}].surface_velocity"
        if isinstance(w, PlaneWall):
            raise SceneError(
                path,
                f"given {list(v)} on a plane wall, expected a mesh wall ({{mesh: FILE}}) or a shell as "
                "the belt (LIGGGHTS 3.8's plane walls carry no surface velocity: their 'shear' option "
                "takes one axis and indexes out of bounds for a plane)",
            )
        if isinstance(w, MeshWall) and (any(w.velocity) or w.rotate is not None or w.wiggle is not None):
            how = f"velocity {list(w.velocity)}" if any(w.velocity) else "rotate" if w.rotate else "wiggle"
            raise SceneError(
                path,
                f"given {list(v)} on a wall moving by {how}, expected a wall at rest "
                "(LIGGGHTS' moving meshes reset the surface velocity at every step)",
            )
    for i, st in enumerate(s.structures):
        v = getattr(st, "surface_velocity", None)
        if v is None or not any(v) or st.kind == "shell":
            continue
        why = (
            "a beam touches particles through contact spheres, which have no surface to move along"
            if isinstance(st, Beam)
            else "belts are verified on shells only"
        )
        raise SceneError(
            f"structures[{i}].surface_velocity",
            f"given {list(v)} on {st.kind} {st.name!r}, expected a shell ({why})",
        )
