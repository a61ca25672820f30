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
from gipsy_liggghts.belts import belt_faces, check_tangential
from gipsy_liggghts.bins import check_bins
from gipsy_liggghts.flow_plan import plan_flows
from gipsy_liggghts.packing import pack_positions
from gipsy_liggghts.restitution import restitution_warnings
from gipsy_liggghts.script import Layout, build_layout, mean_masses, plane_triangles
from gipsy_liggghts.stl import read_stl
from gipsy_liggghts.timestep import TimestepLimit, check_timestep
from gipsy_liggghts.wall_motion import wall_motion_specs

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
                    ls.Pack(
                        p.material,
                        p.count,
                        region,
                        radius=p.radius,
                        seed=p.seed,
                        velocity=p.velocity,
                        arrangement=ls.PackArrangement(p.arrangement),
                    )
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
                        arrangement=ls.PackArrangement(p.arrangement),
                    )
                )
    walls = []
    for j, w in enumerate(d.walls):
        mat = w.material or next(iter(d.materials))
        if isinstance(w, MeshWall):
            belt = w.surface_velocity or (0.0, 0.0, 0.0)
            motion = wall_motion_specs(w)
            walls.append(ls.StlWall(f"wall{j}", base_dir / w.mesh, mat, w.velocity, w.scale, belt, **motion))
        else:
            k, _ = _axis_plane(w.normal, f"dem.walls[{j}].normal")
            motion = wall_motion_specs(w)
            walls.append(ls.PlaneWall(f"wall{j}", ls.Axis(k), w.point[k], mat, w.velocity, **motion))
    beams, shells = [], []
    contacts = []
    known = set(d.materials) | set(surfaces)
    # A contact with a material that only walls use applies to each of those walls (by name).
    pmats = {p.material for p in (*d.particles, *d.inlets)}
    wall_names: dict[str, list[str]] = {}
    for w, spec_w in zip(d.walls, walls, strict=True):
        wall_names.setdefault(w.material or next(iter(d.materials)), []).append(spec_w.name)
    for c in scene.contact:
        if c.between[1] not in known or c.between[0] in surfaces:
            continue  # a surface left out (shells in :func:`check`); structure pairs: the core's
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
                        restitution=c.restitution,
                        friction=c.friction,
                        cohesion=c.cohesion_energy_density,
                    ),
                )
            )
    for name, cs in surfaces.items():
        st = scene.structure(name)
        surf = f"{st.name}_surface"
        fr = max((c.friction for c in scene.contact if st.name in c.between and c.between[0] not in surfaces),
                 default=0.0)
        mats[surf] = ls.Material(
            st.material.young, min(st.material.poisson, 0.4999), st.material.density, 1.0, fr
        )
        x = cs.points
        if cs.triangles is None:  # spheres on an axis (beams)
            beams.append(ls.BeamSurface(st.name, cs.radius, x.shape[0], surf, positions=x))
        else:
            belt = getattr(st, "surface_velocity", None) or (0.0, 0.0, 0.0)
            shells.append(
                ls.ShellSurface(st.name, x, cs.triangles, surf, one_sided=cs.one_sided, belt_velocity=belt)
            )
    drag = None if d.drag is None else ls.Drag(ls.DragLaw(d.drag.law), d.drag.coefficient)
    inlets, outlets = plan_flows(scene, surfaces, base_dir)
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
        inlets=inlets,
        outlets=outlets,
        log_every=scene.output_every * scene.coupling.substeps,  # DEM steps per output frame
        **({"skin": d.skin} if d.skin is not None else {}),
    )


def _check_walls(spec: ls.LiggghtsSpec, end: float) -> None:
    """STL walls start inside the domain, and moving walls stay in it until ``end`` [s].

    The engine checks the same when it starts and at each advance; here it is found before any
    engine starts. A plane wall is a mesh spanning the domain's cross-section (:func:`plane_triangles`),
    so it can move only along its normal.
    """
    lo_d, hi_d = np.array(spec.domain.lo), np.array(spec.domain.hi)
    for j, w in enumerate(spec.walls):
        vel = np.array(w.velocity, dtype=float)
        if isinstance(w, ls.PlaneWall):
            if not vel.any():
                continue
            pts = plane_triangles(spec, w).reshape(-1, 3)
        else:
            pts = read_stl(w.path, f"dem.walls[{j}].mesh").reshape(-1, 3) * w.scale
            out = np.flatnonzero(~spec.domain.contains(pts))
            if out.size:
                raise ConfigError(
                    f"given a vertex at {pts[out[0]].tolist()} (scaled), expected every vertex inside "
                    f"dem.domain {list(spec.domain.lo)}..{list(spec.domain.hi)}",
                    f"dem.walls[{j}].mesh",
                )
        lo, hi = pts.min(axis=0) + vel * end, pts.max(axis=0) + vel * end
        if np.any(lo < lo_d) or np.any(hi > hi_d):
            raise ConfigError(
                f"given {vel.tolist()} m/s, expected the wall to stay in dem.domain until time.end: at "
                f"{end:g} s it would span {lo.tolist()}..{hi.tolist()} "
                f"(domain {lo_d.tolist()}..{hi_d.tolist()})",
                f"dem.walls[{j}].velocity",
            )


def _check_in_domain(domain: ls.Domain, surfaces: dict[str, ContactSurface]) -> None:
    """Every structure's reference contact surface lies in the DEM domain (else LIGGGHTS loses it)."""
    for name, cs in surfaces.items():
        inside = domain.contains(cs.points)
        if not inside.all():
            k = int(np.flatnonzero(~inside)[0])
            raise ConfigError(
                f"given a domain {list(domain.lo)}..{list(domain.hi)} that leaves point {k} of "
                f"structure {name!r} at {np.round(cs.points[k], 9).tolist()} outside, expected a domain "
                "that holds every shape the structures can take",
                "dem.domain",
            )


def _limit_paths(scene: Scene) -> Any:
    """Name a time-step limit's pair as the scene does, with the YAML path of its law.

    The path is its contact entry, else the materials: ``glass-dem.walls[0], dem.materials.glass``.
    """
    d = scene.dem
    assert d is not None
    walls = {f"wall{j}": (j, w.material or next(iter(d.materials))) for j, w in enumerate(d.walls)}

    names = [st.name for st in scene.structures]

    def label(b: str) -> str:
        if b in walls:
            return f"dem.walls[{walls[b][0]}]"
        return b if b in d.materials else f"structures[{names.index(b)}]"

    def path(lim: TimestepLimit) -> str:
        a, b = lim.pair
        if lim.of_material:
            return f"dem.materials.{a}"
        c = scene.contact_for(a, walls[b][1] if b in walls else b)
        if c is not None:
            return f"contact[{scene.contact.index(c)}]"
        other = f"dem.materials.{b}" if b in d.materials else label(b)
        return f"no contact entry: hertz from dem.materials.{a} and {other}"

    return lambda lim: f"{lim.pair[0]}-{label(lim.pair[1])}, {path(lim)}"


class LiggghtsPlan:
    """The scene's DEM, validated: spec, particle layout, time-step limits and warnings."""

    def __init__(self, scene: Scene, surfaces: dict[str, ContactSurface], ctx: BuildContext) -> None:
        d = scene.dem
        assert d is not None
        for k, w in enumerate(d.walls):
            if isinstance(w, MeshWall):
                tris = read_stl(ctx.base_dir / w.mesh, f"dem.walls[{k}].mesh")
                if w.surface_velocity is not None:
                    check_tangential(w.surface_velocity, tris * w.scale, f"dem.walls[{k}].surface_velocity")
        for k, st in enumerate(scene.structures):
            belt = getattr(st, "surface_velocity", None)
            if belt is not None and st.name in surfaces and surfaces[st.name].triangles is not None:
                cs = surfaces[st.name]
                faces = belt_faces(cs.one_sided, len(cs.triangles))
                check_tangential(belt, cs.points[cs.triangles], f"structures[{k}].surface_velocity", faces)
        _check_in_domain(ls.Domain(d.domain[0], d.domain[1]), surfaces)
        with at_path("dem"):
            self.spec = liggghts_spec(scene, surfaces, ctx.out_dir, ctx.base_dir)
        check_bins(self.spec)
        packs = [k for k, p in enumerate(d.particles) if isinstance(p, Pack)]
        places = [
            pack_positions(pk, f"dem.particles[{k}]") for k, pk in zip(packs, self.spec.packs, strict=True)
        ]
        self.layout: Layout = build_layout(self.spec, places)
        _check_walls(self.spec, scene.time.end)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                self.limits: list[TimestepLimit] = check_timestep(self.spec, _limit_paths(scene))
            except ConfigError as exc:
                raise ConfigError(
                    f"{exc.message} (the DEM step is time.dt / coupling.substeps = {scene.time.dt:g} s / "
                    f"{scene.coupling.substeps}: lower time.dt or use more coupling.substeps)",
                    "time.dt",
                ) from None
        self.warnings = [f"time.dt: {w.message}" for w in caught]
        self.warnings += restitution_warnings(scene, mean_masses(self.spec, self.layout))
        singles = np.array(
            [j for j, p in enumerate(d.particles) if isinstance(p, SingleParticle)], dtype=np.int64
        )
        one = self.spec.singles  # in the same order as the scene's single entries
        self.starts = [
            ParticleStart("dem.particles[{}].position", one["position"], one["radius"], entries=singles)
        ] if len(singles) else []
        self.starts += [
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
