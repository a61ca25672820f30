# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``liggghts`` DEM engine: from a scene's ``dem`` section to LIGGGHTS, driven in-process.

Registered as the entry point ``liggghts`` of ``gipsy_cosim.engines`` (see
:mod:`gipsy_cosim.registry`). :meth:`LiggghtsKind.plan` builds, once per run and with no engine
started, the :class:`~.spec.LiggghtsSpec` (only numbers, enums and validated names cross into it),
the particle layout (packs placed), and the time-step check; :meth:`LiggghtsPlan.build` opens
LIGGGHTS from exactly those.

Each structure's contact surface gets a DEM material of its own (``<name>_surface``, from the
structure's young/poisson/density; restitution 1 and the contact entry's friction), because a
LIGGGHTS surface needs a material.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError, at_path
from gipsy_cosim.plugin import BuildContext, ContactSurface, ParticleStart
from gipsy_cosim.scene import BoxRegion, MeshWall, Pack, Scene, SingleParticle
from gipsy_liggghts import spec as ls
from gipsy_liggghts.packing import pack_positions
from gipsy_liggghts.script import Layout, build_layout
from gipsy_liggghts.stl import read_stl
from gipsy_liggghts.timestep import TimestepLimit, check_timestep

__all__ = ["LIGGGHTS", "LiggghtsKind", "LiggghtsPlan", "liggghts_spec"]


def _axis_plane(normal: tuple[float, float, float], where: str) -> tuple[int, float]:
    n = np.asarray(normal)
    k = int(np.argmax(np.abs(n)))
    if not math.isclose(abs(n[k]), 1.0, rel_tol=0, abs_tol=1e-12):
        raise ConfigError(
            f"given normal {list(normal)}, expected a normal along x, y or z "
            "(planes are axis-aligned in this version)",
            where,
        )
    return k, float(n[k])


def liggghts_spec(
    scene: Scene, surfaces: dict[str, ContactSurface], out_dir: Path, base_dir: Path
) -> ls.LiggghtsSpec:
    """The :class:`~gipsy_liggghts.spec.LiggghtsSpec` of the scene's ``dem`` (built once per run)."""
    d = scene.dem
    assert d is not None
    mats = {
        k: ls.Material(m.young, m.poisson, m.density, m.restitution, m.friction, m.rolling_friction or None)
        for k, m in d.materials.items()
    }
    particles, packs = [], []
    for p in d.particles:
        if isinstance(p, SingleParticle):
            particles.append(ls.Particle(p.material, p.radius, p.position, p.velocity, p.spin))
        else:
            assert isinstance(p, Pack)
            reg = p.region
            if isinstance(reg, BoxRegion):
                region = ls.BoxRegion(reg.box[0], reg.box[1])
            else:
                ax = "xyz".index(reg.axis)
                region = ls.CylinderRegion(
                    ls.Axis(ax),
                    reg.center,
                    reg.radius,
                    reg.center[ax] - reg.length / 2,
                    reg.center[ax] + reg.length / 2,
                )
            if p.radius is not None:
                packs.append(
                    ls.Pack(p.material, p.count, region, radius=p.radius, seed=p.seed, velocity=p.velocity)
                )
            else:
                dist = p.distribution
                radii = tuple(np.linspace(dist.min, dist.max, 5)) if dist.max > dist.min else (dist.min,)
                packs.append(
                    ls.Pack(
                        p.material,
                        p.count,
                        region,
                        radii=radii,
                        fractions=tuple([1.0 / len(radii)] * len(radii)),
                        seed=p.seed,
                        velocity=p.velocity,
                    )
                )
    walls = []
    for j, w in enumerate(d.walls):
        mat = w.material or next(iter(d.materials))
        if isinstance(w, MeshWall):
            walls.append(ls.StlWall(f"wall{j}", base_dir / w.mesh, mat, w.velocity, w.scale))
        else:
            k, _ = _axis_plane(w.normal, f"dem.walls[{j}].normal")
            walls.append(ls.PlaneWall(f"wall{j}", ls.Axis(k), w.point[k], mat, w.velocity))
    beams, shells = [], []
    contacts = []
    known = set(d.materials) | set(surfaces)
    # A contact with a material that only walls use applies to each of those walls (by name).
    pmats = {p.material for p in d.particles}
    wall_names: dict[str, list[str]] = {}
    for w, spec_w in zip(d.walls, walls, strict=True):
        wall_names.setdefault(w.material or next(iter(d.materials)), []).append(spec_w.name)
    for c in scene.contact:
        if c.between[1] not in known:
            continue  # a surface left out (shells in :func:`check`)
        a, b = c.between
        pairs = [(a, b)]
        if b not in pmats and b in wall_names:
            pairs = [(a, name) for name in wall_names[b]]
        elif a not in pmats and a in wall_names:
            pairs = [(name, b) for name in wall_names[a]]
        for pair in pairs:
            contacts.append(
                ls.ContactRule(
                    pair,
                    ls.Contact(
                        model=c.model,
                        stiffness=c.stiffness if c.model == "penalty" else None,
                        damping=c.damping if c.model == "penalty" else None,
                        friction=c.friction,
                    ),
                )
            )
    for name, cs in surfaces.items():
        st = scene.structure(name)
        surf = f"{st.name}_surface"
        fr = max((c.friction for c in scene.contact if st.name in c.between), default=0.0)
        mats[surf] = ls.Material(
            st.material.young, min(st.material.poisson, 0.4999), st.material.density, 1.0, fr
        )
        x = cs.points
        if cs.triangles is None:  # spheres on an axis (beams)
            beams.append(ls.BeamSurface(st.name, cs.radius, x.shape[0], surf, positions=x))
        else:
            shells.append(ls.ShellSurface(st.name, x, cs.triangles, surf))
    drag = None if d.drag is None else ls.Drag(ls.DragLaw(d.drag.law), d.drag.coefficient)
    return ls.LiggghtsSpec(
        domain=ls.Domain(d.domain[0], d.domain[1]),
        dt=scene.dem_dt,
        output_dir=out_dir,
        materials=mats,
        particles=particles,
        packs=packs,
        gravity=d.gravity,
        drag=drag,
        walls=walls,
        beams=beams,
        shells=shells,
        contacts=contacts,
        load_average=ls.LoadAverage(scene.coupling.dem_loads),
        **({"skin": d.skin} if d.skin is not None else {}),
    )


class LiggghtsPlan:
    """The scene's DEM, validated: spec, particle layout, time-step limits and warnings."""

    def __init__(self, scene: Scene, surfaces: dict[str, ContactSurface], ctx: BuildContext) -> None:
        d = scene.dem
        assert d is not None
        for k, w in enumerate(d.walls):
            if isinstance(w, MeshWall):
                read_stl(ctx.base_dir / w.mesh, f"dem.walls[{k}].mesh")
        with at_path("dem"):
            self.spec = liggghts_spec(scene, surfaces, ctx.out_dir, ctx.base_dir)
        packs = [k for k, p in enumerate(d.particles) if isinstance(p, Pack)]
        places = [
            pack_positions(pk, f"dem.particles[{k}]") for k, pk in zip(packs, self.spec.packs, strict=True)
        ]
        self.layout: Layout = build_layout(self.spec, places)
        with warnings.catch_warnings(record=True) as caught, at_path("time.dt"):
            warnings.simplefilter("always")
            self.limits: list[TimestepLimit] = check_timestep(self.spec)
        self.warnings = [str(w.message) for w in caught]
        self.starts = [
            ParticleStart(f"dem.particles[{j}].position", np.array([p.position]), np.array([p.radius]))
            for j, p in enumerate(d.particles)
            if isinstance(p, SingleParticle)
        ] + [
            ParticleStart(f"dem.particles[{k}].region", x, r) for k, (x, r) in zip(packs, places, strict=True)
        ]

    def build(self, comm: Any, surfaces: dict[str, np.ndarray]) -> Any:
        """Open LIGGGHTS with the structures' live surfaces (collective); the engine, initialized."""
        from gipsy_liggghts.engine import LiggghtsEngine

        engine = LiggghtsEngine(self.spec, comm, layout=self.layout, timestep_limits=self.limits)
        for name, x in surfaces.items():
            engine.write(name, "surface_position", x)
        engine.initialize()
        return engine


class LiggghtsKind:
    """The ``liggghts`` value of ``dem.engine``."""

    def plan(self, scene: Scene, surfaces: dict[str, ContactSurface], ctx: BuildContext) -> LiggghtsPlan:
        """Validate ``dem`` with the structures' reference surfaces and plan the engine."""
        return LiggghtsPlan(scene, surfaces, ctx)

    def check_environment(self, report: Any) -> None:
        """The rows of ``gipsy doctor`` for this engine package."""
        from gipsy_liggghts.doctor import check_environment

        check_environment(report)


LIGGGHTS = LiggghtsKind()
