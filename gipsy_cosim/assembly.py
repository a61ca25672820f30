# SPDX-License-Identifier: GPL-3.0-or-later
"""The one assembly layer: a validated scene made into plans once, then into engines once.

:class:`Assembly` is what ``gipsy validate``, ``gipsy run``, ``gipsy bench``, ``gipsy study`` and
the Python API share. Constructing it runs every check that needs only the scene and its files,
with no engine started (``gipsy validate`` stops there):

1. each structure's kind (:mod:`gipsy_cosim.registry`) plans it: its engine spec, its mesh, its
   reference contact surface, each built once;
2. the DEM engine plans the ``dem`` section against those surfaces: its spec, the particles'
   starting places and the time-step check, each once;
3. no particle starts inside a structure (:mod:`gipsy_cosim.starts`), and the impact and travel
   limits hold (:func:`gipsy_cosim.stability.check_scene`), each once.

:meth:`Assembly.build` then starts the engines from those plans (collective): the structures
first, so that the DEM opens with their live surfaces, and returns them with the coupling links.
Every error names its YAML path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gipsy_cosim import registry, stability
from gipsy_cosim.coupling import StructureLink
from gipsy_cosim.errors import ConfigError, at_path
from gipsy_cosim.partition import structure_comm
from gipsy_cosim.plugin import BuildContext, ContactSurface, DemPlan, StructurePlan
from gipsy_cosim.protocol import DemEngine, Structure
from gipsy_cosim.scene import Scene
from gipsy_cosim.scene.motion import moving_until
from gipsy_cosim.starts import check_starts

__all__ = ["Assembly", "Engines"]


@dataclass
class Engines:
    """The started engines of a scene: the DEM (or None), the structures and their coupling links."""

    dem: DemEngine | None
    structures: list[Structure]
    links: list[StructureLink]


class Assembly:
    """Plans for every engine of a scene, validated (see the module docstring)."""

    def __init__(self, scene: Scene, base_dir: str | Path, out_dir: str | Path) -> None:
        self.scene = scene
        self.ctx = BuildContext(Path(base_dir), Path(out_dir))
        if not scene.structures and scene.dem is None:
            raise ConfigError("given a scene with nothing to simulate, expected dem or structures", "scene")
        self.structures: list[StructurePlan] = []
        for i, st in enumerate(scene.structures):
            kind = registry.lookup(registry.STRUCTURES, st.kind, f"structures[{i}].kind")
            with at_path(f"structures[{i}]"):
                self.structures.append(kind.plan(scene, i, self.ctx))
        self.surfaces: dict[str, ContactSurface] = {p.name: p.surface for p in self.structures}
        self.dem: DemPlan | None = None
        if scene.dem is not None:
            kind = registry.lookup(registry.ENGINES, scene.dem.engine, "dem.engine")
            with at_path("dem"):
                self.dem = kind.plan(scene, self.surfaces, self.ctx)
            check_starts(self.surfaces, self.dem.starts)
        stability.check_scene(scene)

    @property
    def warnings(self) -> list[str]:
        """What the checks found worth saying but not fatal (time-step margins)."""
        return list(self.dem.warnings) if self.dem is not None else []

    def build(self, comm: Any) -> Engines:
        """Start every engine from its plan (collective; each once) and make the coupling links."""
        scene = self.scene
        comms = [structure_comm(scene.structure(p.name).partition, len(p.surface.points), comm)
                 for p in self.structures]  # gipsy_cosim.partition: replicated or distributed
        structures = [p.build(c, scene.time.dt) for p, c in zip(self.structures, comms, strict=True)]
        links = [self._link(p, s) for p, s in zip(self.structures, structures, strict=True)]
        dem = None
        if self.dem is not None:
            live = {s.name: s.read(s.name, "surface_position") for s in structures}
            dem = self.dem.build(comm, live)
        return Engines(dem, structures, links)

    def _link(self, plan: StructurePlan, structure: Structure) -> StructureLink:
        """How the coupling manager sees a structure: spins, contact radius, when loads change."""
        st = self.scene.structure(plan.name)
        ramps = [ld.ramp.until for ld in st.loads if ld.ramp is not None]
        moving = moving_until(st.supports)  # prescribed support motion (scene.motion)
        ramps.append(moving)
        if st.integrator.scheme == "static" and st.integrator.control.method == "arc_length":
            ramps.append(math.inf)  # path following: the load factor changes at every step
        d = self.scene.dem
        loaded = bool(st.loads) or st.gravity_vector(d) is not None or moving > 0
        return StructureLink(
            structure,
            plan.name,
            rotations=plan.surface.rotations,
            contact_radius=plan.surface.radius,
            loaded_until=max(ramps, default=0.0),
            needs_first_solve=loaded,
            mean_loads=getattr(structure, "interface_loads", "end") == "mean",
        )
