# SPDX-License-Identifier: GPL-3.0-or-later
"""From a validated scene to the adapters' own specs and participants (LIGGGHTS, beams, shells).

Only numbers, enums and validated names cross into the specs; the adapters validate again.
Each structure's contact surface gets a DEM material of its own (``<name>_surface``, from the
structure's young/poisson/density; restitution 1 and the contact entry's friction), because a
LIGGGHTS surface needs a material.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.run import StructureInfo
from gipsy_cosim.scene import Beam, BoxRegion, MeshWall, Pack, Scene, Shell, SingleParticle

__all__ = ["beam_spec", "shell_spec", "liggghts_spec", "structure", "dem", "StructureView"]


# ============================================================================ structures
def beam_spec(scene: Scene, i: int) -> Any:
    """The :class:`~gipsy_cosim.adapters.dolfinx.beam_spec.BeamSpec` of ``structures[i]``."""
    from gipsy_cosim.adapters.dolfinx import beam_spec as bs

    st = scene.structures[i]
    assert isinstance(st, Beam)
    where = f"structures[{i}]"
    g = st.geometry
    geom = (
        bs.GeometrySpec(polyline=tuple(g.points()))
        if g.polyline is not None
        else bs.GeometrySpec(start=g.start, end=g.end)
    )
    sec = st.section
    section = (
        bs.SectionSpec(shape="circle", radius=sec.radius)
        if sec.shape == "circle"
        else bs.SectionSpec(shape="rectangle", width=sec.width, height=sec.height)
    )
    supports = []
    for j, s in enumerate(st.supports):
        if s.at is None:
            raise ConfigError(
                f"given {'box' if s.box else 'group'} for a beam support, expected at: start|end",
                f"{where}.supports[{j}]",
            )
        supports.append(bs.SupportSpec(at=s.at, fix=s.fix if isinstance(s.fix, str) else tuple(s.fix)))
    loads = []
    for j, ld in enumerate(st.loads):
        if ld.pressure is not None:
            raise ConfigError(
                f"given pressure {ld.pressure:g} on a beam, expected force or moment",
                f"{where}.loads[{j}].pressure",
            )
        if ld.at is None:
            raise ConfigError("given a box load on a beam, expected at: start|end", f"{where}.loads[{j}]")
        loads.append(
            bs.LoadSpec(
                at=ld.at, force=ld.force, moment=ld.moment, ramp=None if ld.ramp is None else ld.ramp.until
            )
        )
    n = st.newton
    solver = "linear" if st.model == "linear" else ("modified" if n.modified else "newton")
    integ = bs.IntegratorSpec(
        kind=st.integrator.scheme,
        beta=st.integrator.beta,
        gamma=st.integrator.gamma,
        rho_inf=st.integrator.rho_inf,
        solver=solver,
        tolerance=n.tolerance,
        max_iterations=n.max_iterations,
    )
    gravity = scene.dem.gravity if (scene.dem is not None and st.gravity) else (0.0, 0.0, 0.0)
    return bs.BeamSpec(
        name=st.name,
        geometry=geom,
        section=section,
        material=bs.MaterialSpec(st.material.young, st.material.poisson, st.material.density),
        elements=bs.ElementsSpec(count=st.elements.count, nodes=st.elements.nodes),
        model=st.model,
        switch_rotation=st.switch_rotation,
        damping=bs.DampingSpec(alpha=st.damping.mass, beta=st.damping.stiffness),
        integrator=integ,
        supports=tuple(supports),
        loads=tuple(loads),
        gravity=gravity,
    )


def shell_spec(scene: Scene, i: int, base_dir: Path) -> Any:
    """The :class:`~gipsy_cosim.adapters.dolfinx.shell_spec.ShellSpec` of ``structures[i]``."""
    from gipsy_cosim.adapters.dolfinx import shell_spec as ss

    st = scene.structures[i]
    assert isinstance(st, Shell)
    geometry = None
    if st.geometry is not None:
        params = st.geometry.params()
        if isinstance(params["divisions"], tuple):
            params["divisions"] = tuple(params["divisions"])
        geometry = ss.ShellGeometry(kind=st.geometry.kind, params=params)
    supports = tuple(
        ss.ShellSupport(box=s.box, group=s.group, fix=s.fix if isinstance(s.fix, str) else tuple(s.fix))
        for s in st.supports
    )
    loads = tuple(
        ss.ShellLoad(
            box=ld.box,
            group=ld.group,
            force=ld.force,
            moment=ld.moment,
            pressure=ld.pressure,
            ramp_until=None if ld.ramp is None else ld.ramp.until,
        )
        for ld in st.loads
    )
    gravity = scene.dem.gravity if (scene.dem is not None and st.gravity) else None
    return ss.ShellSpec(
        name=st.name,
        thickness=st.thickness,
        material=ss.ShellMaterial(st.material.young, st.material.poisson, st.material.density),
        mesh=None if st.mesh is None else str(base_dir / st.mesh),
        geometry=geometry,
        model=st.model,
        switch_rotation=st.switch_rotation,
        damping=ss.ShellDamping(st.damping.mass, st.damping.stiffness),
        integrator=ss.ShellIntegrator(
            scheme="quasi_static" if st.integrator.scheme == "static" else st.integrator.scheme,
            beta=st.integrator.beta,
            gamma=st.integrator.gamma,
            rho_inf=st.integrator.rho_inf,
        ),
        newton=ss.ShellNewton(st.newton.tolerance, st.newton.max_iterations, st.newton.modified),
        supports=supports,
        loads=loads,
        gravity=gravity,
    )


class StructureView:
    """A structure participant plus what the driver reads for output and the energy audit."""

    def __init__(self, participant: Any, kind: str) -> None:
        self.p = participant
        self.kind = kind
        self.name = participant.name
        self._ref: np.ndarray | None = None

    # Participant -------------------------------------------------------------------------
    def initialize(self) -> None:
        """Build the engine."""
        self.p.initialize()

    def advance(self, dt: float) -> None:
        """One structural step."""
        self.p.advance(dt)

    def read(self, mesh: str, field: str) -> np.ndarray:
        """A coupling field."""
        return self.p.read(mesh, field)

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Set a coupling field."""
        self.p.write(mesh, field, values)

    def save_state(self) -> Any:
        """In-memory snapshot."""
        return self.p.save_state()

    def restore_state(self, state: Any) -> None:
        """Return to a snapshot."""
        self.p.restore_state(state)

    def finalize(self) -> None:
        """Release the engine."""
        self.p.finalize()

    # Extras ------------------------------------------------------------------------------
    def energy(self) -> dict[str, float]:
        """Kinetic and strain energy [J] from the engine."""
        p = self.p
        src = p if hasattr(p, "energies") else getattr(p, "model", None)
        if src is not None and hasattr(src, "energies"):
            k, s = src.energies()
            return {"kinetic": float(k), "strain": float(s)}
        out = {}
        if hasattr(p, "kinetic_energy"):
            out["kinetic"] = float(p.kinetic_energy())
        if hasattr(p, "strain_energy"):
            out["strain"] = float(p.strain_energy())
        return out

    def nodes(self) -> dict[str, Any]:
        """Reference positions, displacements and velocities of the surface points, and cells."""
        x = self.p.read(self.name, "surface_position")
        v = self.p.read(self.name, "surface_velocity")
        if self._ref is None:
            self._ref = x.copy()
        if self.kind == "beam":
            cells = ("line", np.column_stack([np.arange(len(x) - 1), np.arange(1, len(x))]))
        else:
            cells = ("triangle", np.asarray(self.p.triangles))
        return {"reference_position": self._ref, "displacement": x - self._ref, "velocity": v, "cells": cells}


def _beam_participant(spec: Any, comm: Any, dt: float) -> Any:
    try:
        from gipsy_cosim.adapters.dolfinx.beam_structure import BeamStructure
    except ImportError as exc:
        raise ConfigError(
            "given a beam, but this build has no beam participant (beam_structure) yet", "structures"
        ) from exc
    if spec.model == "auto":
        from gipsy_cosim.adapters.dolfinx.beam_auto import AutoBeamStructure

        return AutoBeamStructure(spec, comm, dt=dt)
    return BeamStructure(spec, comm, dt=dt)


def structure(scene: Scene, i: int, base_dir: Path, comm: Any) -> StructureInfo:
    """Build and initialize ``structures[i]`` (collective)."""
    from gipsy_cosim.coupling import StructureLink

    st = scene.structures[i]
    if isinstance(st, Beam):
        view = StructureView(_beam_participant(beam_spec(scene, i), comm, scene.time.dt), "beam")
        radius = st.contact_radius
        # Spins and moments matter only with tangential forces (friction, rolling friction):
        # without them the contact moment about a sphere centre is zero, so they are not exchanged.
        mats = scene.dem.materials if scene.dem is not None else {}
        rotations = any(c.friction > 0 for c in scene.contact if st.name in c.between) or any(
            m.rolling_friction > 0 or m.friction > 0 for m in mats.values()
        )
    else:
        from gipsy_cosim.adapters.dolfinx.shell import ShellStructure
        from gipsy_cosim.adapters.dolfinx.shell_auto import AutoShellStructure

        cls = AutoShellStructure if st.model == "auto" else ShellStructure
        view = StructureView(cls(shell_spec(scene, i, base_dir), comm), "shell")
        radius = 0.0
        rotations = False
    view.initialize()
    ramps = [ld.ramp.until for ld in st.loads if ld.ramp is not None]
    loaded = bool(st.loads) or (st.gravity and scene.dem is not None and any(scene.dem.gravity))
    link = StructureLink(
        view,
        st.name,
        rotations=rotations,
        contact_radius=radius,
        loaded_until=max(ramps, default=0.0),
        needs_first_solve=loaded,
    )
    penalty = None
    if scene.dem is not None:
        for c in scene.contact:
            if st.name in c.between and c.model == "penalty":
                penalty = c.stiffness
    return StructureInfo(
        link=link,
        scene=st,
        penalty=penalty,
        has_damping=st.damping.mass > 0 or st.damping.stiffness > 0,
        has_loads=loaded,
    )


# ============================================================================ DEM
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


def liggghts_spec(scene: Scene, links: list[Any], out_dir: Path, base_dir: Path) -> Any:
    """The :class:`~gipsy_cosim.adapters.liggghts.spec.LiggghtsSpec` of the scene's ``dem``."""
    from gipsy_cosim.adapters.liggghts import spec as ls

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
    known = set(d.materials) | {link.name for link in links}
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
    for link in links:
        st = scene.structure(link.name)
        surf = f"{st.name}_surface"
        fr = max((c.friction for c in scene.contact if st.name in c.between), default=0.0)
        mats[surf] = ls.Material(
            st.material.young, min(st.material.poisson, 0.4999), st.material.density, 1.0, fr
        )
        x = link.participant.read(link.name, "surface_position")
        if isinstance(st, Beam):
            beams.append(ls.BeamSurface(st.name, st.contact_radius, x.shape[0], surf, positions=x))
        else:
            shells.append(ls.ShellSurface(st.name, x, np.asarray(link.participant.p.triangles), surf))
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


def dem(scene: Scene, links: list[Any], out_dir: Path, base_dir: Path, comm: Any) -> Any:
    """Build (not initialize) the LIGGGHTS engine."""
    from gipsy_cosim.adapters.liggghts.engine import LiggghtsEngine

    return LiggghtsEngine(liggghts_spec(scene, links, out_dir, base_dir), comm)


def _axis_points(st: Beam) -> np.ndarray:
    """Reference positions of a beam's FE nodes (equal arc-length spacing), for checks only."""
    pts = np.array(st.geometry.points(), dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s_nodes = np.linspace(0.0, seg.sum(), st.elements.count * (st.elements.nodes - 1) + 1)
    s_pts = np.concatenate([[0.0], np.cumsum(seg)])
    return np.column_stack([np.interp(s_nodes, s_pts, pts[:, k]) for k in range(3)])


class _Frozen:
    """A stand-in structure exposing only its reference surface (for :func:`check`)."""

    def __init__(self, x: np.ndarray) -> None:
        self.x = x

    def read(self, mesh: str, field: str) -> np.ndarray:
        return self.x


def check(scene: Scene, base_dir: Path, out_dir: Path) -> list[str]:
    """Build every adapter spec (no engine) and run the DEM time-step check; return its warnings.

    This is what ``gipsy validate`` adds to the scene schema: the adapters' own validation of the
    numbers they receive. Shell surfaces are left out of the DEM check (their nodes come from the
    mesh, which only the shell engine builds).
    """
    import warnings

    links = []
    for i, st in enumerate(scene.structures):
        if isinstance(st, Beam):
            beam_spec(scene, i)
            from gipsy_cosim.coupling import StructureLink

            links.append(StructureLink(_Frozen(_axis_points(st)), st.name))  # type: ignore[arg-type]
        else:
            shell_spec(scene, i, base_dir)
            if st.mesh is not None:
                _check_mesh_file(base_dir / st.mesh, f"structures[{i}].mesh")
    if scene.dem is not None:
        from gipsy_cosim.adapters.liggghts.stl import read_stl

        for k, w in enumerate(scene.dem.walls):
            if getattr(w, "mesh", None) is not None:
                read_stl(base_dir / w.mesh, f"dem.walls[{k}].mesh")
    if scene.dem is None:
        return []
    from gipsy_cosim.adapters.liggghts.timestep import check_timestep

    spec = liggghts_spec(scene, links, out_dir, base_dir)
    from gipsy_cosim.adapters.liggghts.packing import pack_positions

    pack_entries = [k for k, p in enumerate(scene.dem.particles) if isinstance(p, Pack)]
    for k, pk in zip(pack_entries, spec.packs, strict=True):  # the packs fit their regions
        pack_positions(pk, f"dem.particles[{k}]")
    from gipsy_cosim.shell_starts import check_shell_starts

    check_shell_starts(scene, base_dir, out_dir)  # no particle starts inside a shell
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_timestep(spec)
    return [str(w.message) for w in caught]


def _check_mesh_file(path: Path, where: str) -> None:
    """Read a shell's mesh file as the shell engine will (meshio; no dolfinx): ConfigError if unusable."""
    from gipsy_cosim.adapters.dolfinx.shell_mesh import read_mesh

    try:
        read_mesh(path)
    except ConfigError as exc:
        raise ConfigError(str(exc), where) from None
