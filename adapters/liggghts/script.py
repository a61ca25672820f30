# SPDX-License-Identifier: GPL-3.0-or-later
"""Generate the LIGGGHTS input for a spec: commands built from validated numbers only.

Atom types: 1..P are the particle materials (first-use order), then one type per surface
(walls, beams, shells, in that order), so each surface has its own contact table row.
Tags: the spec's single particles (1..), then the packs' particles, then each beam's spheres.
Fix and mesh IDs are generated here (``w0``, ``w1``...); no name from a scene is ever used.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gipsy_cosim.geometry import sphere_mass
from gipsy_liggghts.belts import check_tangential
from gipsy_liggghts.cohesion import cohesion_property
from gipsy_liggghts.packing import pack_positions
from gipsy_liggghts.restitution import penalty_damping
from gipsy_liggghts.spec import (
    BeamSurface,
    Contact,
    ContactModel,
    LiggghtsSpec,
    PlaneWall,
    ShellSurface,
    StlWall,
)
from gipsy_liggghts.stl import read_stl, write_stl
from gipsy_liggghts.wall_motion import check_swept, move_command, moves

__all__ = [
    "Layout",
    "build_layout",
    "setup_commands",
    "mesh_commands",
    "BEAM_MASS_FACTOR",
    "penalty_damping",
    "mean_masses",
]

# Beam spheres are atoms with a mass this many times the heaviest particle's, so that the
# effective mass of a particle-beam contact is the particle's (to 1e-15), as for a wall.
BEAM_MASS_FACTOR = 1e15


def _g(x: float) -> str:
    return repr(float(x))


@dataclass
class Layout:
    """Types, tags and generated files of one run."""

    ntypes: int
    ptype: dict[str, int]  # particle material -> type
    stype: dict[str, int]  # surface name -> type
    positions: np.ndarray  # (N, 3) all particles, tag order
    radii: np.ndarray
    masses: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    types: np.ndarray
    beam_first_tag: dict[str, int] = field(default_factory=dict)
    mesh_ids: dict[str, str] = field(default_factory=dict)  # surface name -> fix mesh id
    mesh_files: dict[str, Path] = field(default_factory=dict)

    @property
    def nparticles(self) -> int:
        """Number of particles (tags 1..nparticles)."""
        return len(self.positions)


def build_layout(spec: LiggghtsSpec, places: list[tuple[np.ndarray, np.ndarray]] | None = None) -> Layout:
    """Assign types and tags, place the packs (or take their places: (centres, radii) per pack)."""
    pmats = spec.particle_materials
    ptype = {m: i + 1 for i, m in enumerate(pmats)}
    surfaces = [*spec.walls, *spec.beams, *spec.shells]
    stype = {s.name: len(pmats) + 1 + i for i, s in enumerate(surfaces)}
    pos, rad, vel, spin, typ = [], [], [], [], []
    if spec.particles:  # the single particles as arrays, built once by the spec
        one = spec.singles
        pos.append(one["position"])
        rad.append(one["radius"])
        vel.append(one["velocity"])
        spin.append(one["spin"])
        typ.append(np.array([ptype[m] for m in pmats], dtype=np.int64)[one["material"]])
    for i, pk in enumerate(spec.packs):
        x, r = pack_positions(pk, f"packs[{i}]") if places is None else places[i]
        pos.append(x)
        rad.append(r)
        vel.append(np.tile(np.array(pk.velocity), (len(x), 1)))
        spin.append(np.zeros((len(x), 3)))
        typ.append(np.full(len(x), ptype[pk.material]))
    if pos:
        positions, radii = np.concatenate(pos), np.concatenate(rad)
        velocities, spins, types = np.concatenate(vel), np.concatenate(spin), np.concatenate(typ)
        dens = np.array([spec.materials[m].density for m in pmats])[types - 1]
        masses = sphere_mass(dens, radii)
    else:
        positions = velocities = spins = np.zeros((0, 3))
        radii = masses = np.zeros(0)
        types = np.zeros(0, int)
    return Layout(
        ntypes=len(pmats) + len(surfaces),
        ptype=ptype,
        stype=stype,
        positions=positions,
        radii=radii,
        masses=masses,
        velocities=velocities,
        spins=spins,
        types=types,
    )


def _nominal_mass(spec: LiggghtsSpec, layout: Layout, material: str) -> float:
    """The mean mass of a particle material's particles [kg] (1 without any)."""
    sel = layout.types == layout.ptype[material]
    if sel.any():
        return float(np.mean(layout.masses[sel]))
    inlets = [i for i in spec.inlets if i.material == material]  # inserted later only
    return inlets[0].mean_mass if inlets else 1.0


def mean_masses(spec: LiggghtsSpec, layout: Layout) -> dict[str, float]:
    """The mean particle mass of each particle material [kg] (the nominal mass of its contacts)."""
    return {m: _nominal_mass(spec, layout, m) for m in layout.ptype}


def _pair_table(
    spec: LiggghtsSpec, layout: Layout
) -> dict[tuple[int, int], tuple[Contact, float, float, float]]:
    """(type_i, type_j) -> (contact law, restitution, friction, effective mass) for i <= j."""
    names = {t: n for n, t in layout.ptype.items()} | {t: n for n, t in layout.stype.items()}
    out = {}
    for i in range(1, layout.ntypes + 1):
        for j in range(i, layout.ntypes + 1):
            a, b = names[i], names[j]
            if a in layout.ptype:
                c = spec.contact_for(a, b)
                ma = _nominal_mass(spec, layout, a)
                m_eff = (
                    ma * _nominal_mass(spec, layout, b) / (ma + _nominal_mass(spec, layout, b))
                    if b in layout.ptype
                    else ma
                )
            else:  # surface-surface: never in contact
                c, m_eff = Contact(ContactModel.HERTZ), 1.0
            mat_a, mat_b = spec.material_of(a), spec.material_of(b)
            e = c.restitution if c.restitution is not None else min(mat_a.restitution, mat_b.restitution)
            mu = c.friction if c.friction is not None else min(mat_a.friction, mat_b.friction)
            out[(i, j)] = (c, e, mu, m_eff)
    return out


def _matrix(layout: Layout, table: dict, value) -> str:
    n = layout.ntypes
    vals = []
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            vals.append(_g(value(table[(min(i, j), max(i, j))])))
    return f"{n} " + " ".join(vals)


def pair_model(spec: LiggghtsSpec) -> ContactModel:
    """The single pair-style law (particle-particle and particle-beam)."""
    for i in spec.particle_materials:
        for b in spec.beams:
            return spec.contact_for(i, b.name).model
        for j in spec.particle_materials:
            return spec.contact_for(i, j).model
    return ContactModel.HERTZ


def setup_commands(spec: LiggghtsSpec, layout: Layout, nprocs: int) -> list[str]:
    """Box, materials, pair style, atoms (created at their positions; sizes set by tag later)."""
    d = spec.domain
    # soft/hard_particles: LIGGGHTS otherwise refuses E outside [5e6, 1e9] Pa (the paper's grains
    # have E = 1 MPa); the spec validates E > 0 itself.
    cmds = [
        "units si",
        "soft_particles yes",
        "hard_particles yes",
        "atom_style sphere",
        "atom_modify map array sort 0 0",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
    ]
    procs = spec.processors or ((nprocs, 1, 1) if nprocs > 1 else None)
    if procs is not None:
        cmds.append("processors {} {} {}".format(*procs))
    cmds.append(
        "region gipsy_box block {} {} {} {} {} {} units box".format(
            *(_g(v) for v in (d.lo[0], d.hi[0], d.lo[1], d.hi[1], d.lo[2], d.hi[2]))
        )
    )
    cmds.append(f"create_box {layout.ntypes} gipsy_box")
    cmds.append(f"neighbor {_g(spec.skin)} bin")
    cmds.append("neigh_modify delay 0")
    btypes = [layout.stype[b.name] for b in spec.beams]
    for i, ti in enumerate(btypes):
        for tj in btypes[i:]:
            cmds.append(f"neigh_modify exclude type {ti} {tj}")
    table = _pair_table(spec, layout)
    mats = [spec.material_of(n) for n in [*layout.ptype, *layout.stype]]
    cmds.append("fix m1 all property/global youngsModulus peratomtype " + " ".join(_g(m.young) for m in mats))
    cmds.append(
        "fix m2 all property/global poissonsRatio peratomtype " + " ".join(_g(m.poisson) for m in mats)
    )
    cmds.append(
        "fix m3 all property/global coefficientRestitution peratomtypepair "
        # penalty pairs convert e into a damping; their entry is unused (LIGGGHTS needs 0.05 < e <= 1)
        + _matrix(layout, table, lambda t: t[1] if t[0].model is ContactModel.HERTZ else 0.5)
    )
    cmds.append(
        "fix m4 all property/global coefficientFriction peratomtypepair "
        + _matrix(layout, table, lambda t: t[2])
    )
    rolling = any(m.rolling_friction for m in spec.materials.values())
    if rolling:
        rmats = {n: (spec.material_of(n).rolling_friction or 0.0) for n in [*layout.ptype, *layout.stype]}
        names = [*layout.ptype, *layout.stype]
        n = layout.ntypes
        vals = [_g(min(rmats[names[i]], rmats[names[j]])) for i in range(n) for j in range(n)]
        cmds.append(
            f"fix m5 all property/global coefficientRollingFriction peratomtypepair {n} " + " ".join(vals)
        )
    penalties = [c for (c, _, _, _) in table.values() if c.model is ContactModel.PENALTY]
    if penalties:
        kmax = max(float(c.stiffness) for c in penalties)  # type: ignore[arg-type]

        def kn(t: tuple) -> float:
            return float(t[0].stiffness) if t[0].model is ContactModel.PENALTY else kmax

        def kt(t: tuple) -> float:
            c = t[0]
            if c.model is not ContactModel.PENALTY:
                return 2.0 / 7.0 * kmax
            return float(c.tangential_stiffness) if c.tangential_stiffness else 2.0 / 7.0 * float(c.stiffness)

        def gn(t: tuple) -> float:
            c, e, _, m_eff = t
            if c.model is not ContactModel.PENALTY:
                return 0.0
            return (
                float(c.damping) if c.damping is not None else penalty_damping(float(c.stiffness), e, m_eff)
            )

        cmds.append("fix m6 all property/global kn peratomtypepair " + _matrix(layout, table, kn))
        cmds.append("fix m7 all property/global kt peratomtypepair " + _matrix(layout, table, kt))
        cmds.append("fix m8 all property/global gamman_abs peratomtypepair " + _matrix(layout, table, gn))
        cmds.append("fix m9 all property/global gammat_abs peratomtypepair " + _matrix(layout, table, gn))
    cohesive = any(t[0].cohesion > 0.0 for t in table.values())
    if cohesive:
        cmds.append(cohesion_property(_matrix(layout, table, lambda t: t[0].cohesion)))
    pair_coh = cohesive and any(
        spec.contact_for(a, b).cohesion > 0.0
        for a in spec.particle_materials
        for b in (*spec.particle_materials, *(beam.name for beam in spec.beams))
    )
    cmds.append("pair_style gran " + " ".join(model_args(pair_model(spec), rolling, pair_coh)))
    cmds.append("pair_coeff * *")
    cmds.append(f"timestep {_g(spec.dt)}")
    for k in range(layout.nparticles):
        cmds.append(
            "create_atoms {} single {} {} {} units box".format(
                int(layout.types[k]), *(_g(v) for v in layout.positions[k])
            )
        )
    return cmds


def model_args(model: ContactModel, rolling: bool, cohesion: bool = False) -> tuple[str, str]:
    """The ``model ...`` arguments of pair gran / fix wall/gran, and the model settings.

    pair gran takes the settings right after the model; fix wall/gran at the end of its line.
    ``cohesion``: add ``cohesion sjkr`` (its energy densities: :func:`setup_commands`; LIGGGHTS
    reads the sub-models in the order model, tangential, cohesion, rolling_friction).
    """
    s = (
        "model hertz tangential history"
        if model is ContactModel.HERTZ
        else "model hooke/stiffness tangential history"
    )
    if cohesion:
        s += " cohesion sjkr"
    if rolling:
        s += " rolling_friction cdt"
    return s, ("absolute_damping on" if model is ContactModel.PENALTY else "")


def beam_commands(spec: LiggghtsSpec, layout: Layout, beam_positions: dict[str, np.ndarray]) -> list[str]:
    """Create each beam's spheres (after the particles, so their tags follow)."""
    cmds = []
    tag = layout.nparticles + 1
    for b in spec.beams:
        layout.beam_first_tag[b.name] = tag
        for x in beam_positions[b.name]:
            cmds.append(
                "create_atoms {} single {} {} {} units box".format(layout.stype[b.name], *(_g(v) for v in x))
            )
        tag += b.count
    return cmds


def plane_triangles(spec: LiggghtsSpec, w: PlaneWall) -> np.ndarray:
    """Two triangles spanning the domain's cross-section at the plane (inset by 1e-6 of the box)."""
    a = w.axis.value
    u, v = [k for k in range(3) if k != a]
    lo, hi = np.array(spec.domain.lo), np.array(spec.domain.hi)
    inset = 1e-6 * (hi - lo)
    lo, hi = lo + inset, hi - inset
    corners = []
    for cu, cv in ((lo[u], lo[v]), (hi[u], lo[v]), (hi[u], hi[v]), (lo[u], hi[v])):
        p = np.zeros(3)
        p[a], p[u], p[v] = w.position, cu, cv
        corners.append(p)
    c = np.array(corners)
    return np.array([[c[0], c[1], c[2]], [c[0], c[2], c[3]]])


def is_primitive(w: object) -> bool:
    """A fixed plane becomes a LIGGGHTS primitive wall (its own wall/gran fix, its own law)."""
    return isinstance(w, PlaneWall) and not moves(w)


def mesh_surfaces(spec: LiggghtsSpec) -> list:
    """Surfaces that are LIGGGHTS meshes: moving planes, STL walls and shells.

    LIGGGHTS 3.8 allows one mesh wall/gran fix, so these share one contact law.
    """
    return [s for s in (*spec.walls, *spec.shells) if not is_primitive(s)]


def _wall_model(spec: LiggghtsSpec, name: str) -> ContactModel:
    pm = spec.particle_materials
    return spec.contact_for(pm[0], name).model if pm else ContactModel.HERTZ


def _wall_cohesion(spec: LiggghtsSpec, names: list[str]) -> bool:
    """Whether any particle material has cohesion with any of the surfaces ``names``."""
    return any(spec.contact_for(p, n).cohesion > 0.0 for p in spec.particle_materials for n in names)


def mesh_commands(
    spec: LiggghtsSpec, layout: Layout, rolling: bool
) -> tuple[list[str], list[tuple[Path, np.ndarray]]]:
    """Return fix mesh/surface, wall/gran and move/mesh commands, and the STL files to write first."""
    from gipsy_cosim.errors import ConfigError

    cmds, files = [], []
    out = spec.output_dir
    for k, w in enumerate(spec.walls):
        if is_primitive(w):
            margs, settings = model_args(_wall_model(spec, w.name), rolling, _wall_cohesion(spec, [w.name]))
            plane = ("xplane", "yplane", "zplane")[w.axis.value]
            cmds.append(
                f"fix gp{k} particles wall/gran {margs} primitive type {layout.stype[w.name]} {plane} "
                f"{_g(w.position)} store_force_contact_stress yes {settings}".strip()
            )
    meshes = mesh_surfaces(spec)
    for k, s in enumerate(meshes):
        mid = f"w{k}"
        path = out / f"mesh_{mid}.stl"
        if isinstance(s, PlaneWall):
            tris = plane_triangles(spec, s)
        elif isinstance(s, StlWall):
            tris = read_stl(s.path, f"walls.{s.name}.path") * s.scale
            inside = spec.domain.contains(tris.reshape(-1, 3))
            if not inside.all():
                bad = tris.reshape(-1, 3)[~inside][0]
                raise ConfigError(
                    f"walls.{s.name}: given a vertex at {bad.tolist()}, expected every vertex inside "
                    f"the domain {list(spec.domain.lo)}..{list(spec.domain.hi)}"
                )
            check_swept(spec, s, tris)
        else:
            assert isinstance(s, ShellSurface)
            tris = s.nodes[s.triangles]
        span = float(np.ptp(tris))
        if span < 1e-4:
            raise ConfigError(
                f"{s.name}: given a mesh spanning {span:.3g} m, expected at least 1e-4 m "
                "(LIGGGHTS refuses smaller meshes in SI units)"
            )
        layout.mesh_ids[s.name] = mid
        layout.mesh_files[s.name] = path
        belt = ""
        if isinstance(s, StlWall) and any(s.belt_velocity):  # shells: the helper (gipsy_liggghts.belts)
            check_tangential(s.belt_velocity, tris, f"walls.{s.name}.belt_velocity")
            belt = " surface_vel {} {} {}".format(*(_g(x) for x in s.belt_velocity))
        cmds.append(f"fix {mid} all mesh/surface file {path} type {layout.stype[s.name]}{belt}")
        move = move_command(f"v{mid}", mid, s)
        if move is not None:
            cmds.append(move)
        files.append((path, tris))
    if meshes:
        cohesive = _wall_cohesion(spec, [s.name for s in meshes])
        margs, settings = model_args(_wall_model(spec, meshes[0].name), rolling, cohesive)
        ids = " ".join(layout.mesh_ids[s.name] for s in meshes)
        # every contact's force, lever and wall velocity: the shells' loads and the energy books
        extra = " store_force_contact_stress yes"
        cmds.append(
            f"fix gmesh particles wall/gran {margs} mesh n_meshes {len(meshes)} meshes {ids}{extra} "
            f"{settings}".strip()
        )
    return cmds, files


def write_mesh_files(files: list[tuple[Path, np.ndarray]]) -> None:
    """Write the STL files returned by :func:`mesh_commands` (rank 0, before the commands)."""
    for path, tris in files:
        write_stl(path, tris)


def beam_check(spec: LiggghtsSpec, b: BeamSurface, x: np.ndarray) -> None:
    """Beam centres must lie in the domain."""
    from gipsy_cosim.errors import ConfigError

    inside = spec.domain.contains(x)
    if not inside.all():
        k = int(np.flatnonzero(~inside)[0])
        raise ConfigError(
            f"{b.name}.surface_position: given sphere {k} at {x[k].tolist()}, expected centres inside "
            f"the domain {list(spec.domain.lo)}..{list(spec.domain.hi)}"
        )
