# SPDX-License-Identifier: GPL-3.0-or-later
"""The pydantic models of the scene's sections (the whole scene: :mod:`.document`).

Every model forbids unknown keys (with a did-you-mean) and checks what needs only its own keys;
checks that span sections are in :mod:`.checks`. A check that names a key below its model raises
:class:`~.errors.SceneError` with that relative path (``damping``, ``supports[1]``).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import (
    BeforeValidator,
    Discriminator,
    Field,
    Tag,
    field_validator,
    model_validator,
)

from gipsy_cosim.scene.base import SizeDistribution, Strict, _check_box
from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.motion import DofMotion, MotionDof, motion_problem
from gipsy_cosim.scene.types import (
    Box,
    Density,
    Duration,
    Length,
    Modulus,
    Name,
    NoBool,
    NonNegative,
    Positive,
    Real,
    Stiffness,
    Vec3,
)
from gipsy_cosim.scene.wall_motion import Rotate, Wiggle, check_one_motion, check_plane_motion

__all__ = [
    "MAX_BEAM_ELEMENTS",
    "Strict",
    "Time",
    "Output",
    "Material",
    "SingleParticle",
    "SizeDistribution",
    "BoxRegion",
    "CylinderRegion",
    "Pack",
    "ParticleEntry",
    "PlaneWall",
    "MeshWall",
    "WallEntry",
    "Drag",
    "Dem",
    "StructureMaterial",
    "Rayleigh",
    "LoadControl",
    "Integrator",
    "Newton",
    "Ramp",
    "Dof",
    "Place",
    "Support",
    "Load",
    "CircleSection",
    "RectangleSection",
    "Section",
    "LineGeometry",
    "Elements",
    "StructureBase",
    "BeamContact",
    "Beam",
    "ShellGeometry",
    "Shell",
    "Contact",
    "Relaxation",
    "Multirate",
    "Monitor",
    "Coupling",
    "Study",
    "Measure",
]


# --------------------------------------------------------------------------- time and output
class Time(Strict):
    """``time``: the coupling (structural) step and the end time [s]."""

    dt: Duration
    end: Duration

    @model_validator(mode="after")
    def _end_after_dt(self) -> Time:
        if self.end < self.dt:
            raise ValueError(f"given end = {self.end:g} s < dt = {self.dt:g} s, expected end >= dt")
        return self


class Output(Strict):
    """``output``: where results go, and the output interval ``every`` [s] (a multiple of dt).

    ``paraview``: ``vtkhdf`` (or true; the default) one VTKHDF time series per object,
    ``vtu`` the older VTU file per frame with a ``.pvd`` collection, ``none`` (or false) no files.
    """

    dir: str = "results"
    every: Duration | None = None
    paraview: Literal["vtkhdf", "vtu", "none"] = "vtkhdf"

    @field_validator("paraview", mode="before")
    @classmethod
    def _paraview(cls, v: Any) -> Any:
        if isinstance(v, bool):
            return "vtkhdf" if v else "none"
        if v not in ("vtkhdf", "vtu", "none"):
            raise ValueError(f"given {v!r}, expected vtkhdf, vtu or none (or true, false)")
        return v

    @property
    def paraview_format(self) -> str:
        """``vtkhdf``, ``vtu`` or ``none``."""
        return self.paraview


# --------------------------------------------------------------------------- DEM
class Material(Strict):
    """A particle material."""

    young: Modulus
    poisson: Annotated[float, NoBool, Field(gt=-1.0, lt=0.5)]
    density: Density
    restitution: Annotated[float, NoBool, Field(gt=0.0, le=1.0)] = 1.0
    friction: NonNegative = 0.0
    rolling_friction: NonNegative = 0.0


class SingleParticle(Strict):
    """One particle with its initial state."""

    material: Name
    radius: Length
    position: Vec3
    velocity: Vec3 = (0.0, 0.0, 0.0)
    spin: Vec3 = (0.0, 0.0, 0.0)


class BoxRegion(Strict):
    """An axis-aligned box ``[[x0,y0,z0],[x1,y1,z1]]``."""

    box: Box

    @field_validator("box")
    @classmethod
    def _box(cls, v: Box) -> Box:
        return _check_box(v, "box")


class CylinderRegion(Strict):
    """A cylinder with its axis along x, y or z."""

    axis: Literal["x", "y", "z"] = "z"
    center: Vec3
    radius: Length
    length: Length


def _region_kind(v: Any) -> str:
    if isinstance(v, dict):
        return "region_box" if "box" in v else "region_cylinder"
    return "region_box" if isinstance(v, BoxRegion) else "region_cylinder"


class Pack(Strict):
    """A pack of ``count`` particles filling a region."""

    material: Name
    radius: Length | None = None
    distribution: SizeDistribution | None = None
    count: Annotated[int, NoBool, Field(ge=1, le=10_000_000)]
    region: Annotated[
        Annotated[BoxRegion, Tag("region_box")] | Annotated[CylinderRegion, Tag("region_cylinder")],
        Discriminator(_region_kind),
    ]
    velocity: Vec3 = (0.0, 0.0, 0.0)
    seed: Annotated[int, NoBool, Field(ge=1, lt=2**31)] = 12345
    #: ``random``: jittered in the cells of a lattice (no two spheres stacked exactly); ``lattice``:
    #: at the sites of a cubic lattice (docs/scenes_and_results.md, "Packs")
    arrangement: Literal["random", "lattice"] = "random"

    @model_validator(mode="after")
    def _size(self) -> Pack:
        if (self.radius is None) == (self.distribution is None):
            raise ValueError("given both or neither of radius and distribution, expected exactly one")
        return self

    @property
    def max_radius(self) -> float:
        """Largest radius of the pack."""
        return self.radius if self.radius is not None else self.distribution.max


def _particle_kind(v: Any) -> str:
    if isinstance(v, dict):
        return "particle_pack" if ("count" in v or "region" in v) else "particle_single"
    return "particle_pack" if isinstance(v, Pack) else "particle_single"


ParticleEntry = Annotated[
    Annotated[SingleParticle, Tag("particle_single")] | Annotated[Pack, Tag("particle_pack")],
    Discriminator(_particle_kind),
]


class PlaneWall(Strict):
    """An infinite plane through ``point`` with unit ``normal`` (pointing into the particles' side)."""

    plane: Literal[True] = True
    point: Vec3
    normal: Vec3
    material: Name | None = None
    velocity: Vec3 = (0.0, 0.0, 0.0)
    #: refused (:mod:`gipsy_cosim.scene.belts`): a belt is a mesh wall or a shell
    surface_velocity: Vec3 | None = None
    #: refused (a plane spans the domain): :mod:`.wall_motion`
    rotate: Rotate | None = None
    wiggle: Wiggle | None = None

    @field_validator("normal")
    @classmethod
    def _unit(cls, v: Vec3) -> Vec3:
        n = math.sqrt(sum(c * c for c in v))
        if n == 0.0:
            raise ValueError("given normal [0, 0, 0], expected a non-zero vector")
        return tuple(c / n for c in v)

    @model_validator(mode="after")
    def _motion(self) -> PlaneWall:
        check_plane_motion(self)
        return self


class MeshWall(Strict):
    """A rigid triangle mesh read from a file (STL)."""

    mesh: str
    material: Name | None = None
    velocity: Vec3 = (0.0, 0.0, 0.0)
    scale: Positive = 1.0
    #: a belt: the tangential velocity [m/s] of its surface (:mod:`gipsy_cosim.scene.belts`)
    surface_velocity: Vec3 | None = None
    rotate: Rotate | None = None  # :mod:`.wall_motion`
    wiggle: Wiggle | None = None

    @model_validator(mode="after")
    def _motion(self) -> MeshWall:
        check_one_motion(self)
        return self


def _wall_kind(v: Any) -> str:
    if isinstance(v, dict):
        return "wall_mesh" if "mesh" in v else "wall_plane"
    return "wall_mesh" if isinstance(v, MeshWall) else "wall_plane"


WallEntry = Annotated[
    Annotated[PlaneWall, Tag("wall_plane")] | Annotated[MeshWall, Tag("wall_mesh")],
    Discriminator(_wall_kind),
]


class Drag(Strict):
    """The paper's f_drag = -c v (linear) or -c |v| v (quadratic)."""

    law: Literal["linear", "quadratic"] = "linear"
    coefficient: NonNegative


class Dem(Strict):
    """``dem``: the particle side."""

    engine: Name = "liggghts"  # a registered DEM engine (gipsy_cosim.registry)
    domain: Box
    gravity: Vec3 = (0.0, 0.0, 0.0)
    materials: dict[Name, Material] = Field(default_factory=dict)
    particles: list[ParticleEntry] = Field(default_factory=list)
    walls: list[WallEntry] = Field(default_factory=list)
    drag: Drag | None = None
    skin: Length | None = None
    inlets: list[Inlet] = Field(default_factory=list)  # noqa: F821 (gipsy_cosim.scene.flows)
    outlets: list[Outlet] = Field(default_factory=list)  # noqa: F821

    @field_validator("domain")
    @classmethod
    def _domain(cls, v: Box) -> Box:
        return _check_box(v, "domain")


# --------------------------------------------------------------------------- structures
class StructureMaterial(Strict):
    """Isotropic linear-elastic material of a structure."""

    young: Modulus
    poisson: Annotated[float, NoBool, Field(ge=0.0, lt=0.5)]
    density: Density


class Rayleigh(Strict):
    """Rayleigh damping C = mass * M + stiffness * K."""

    mass: NonNegative = 0.0
    stiffness: NonNegative = 0.0


class LoadControl(Strict):
    """``integrator.control``: how ``scheme: static`` follows the load path.

    ``load`` (default): each step of ``time.dt`` raises the load parameter (the ramps' time) by dt
    in sub-steps; a sub-step whose Newton solve fails is halved and retried, down to
    ``dt / 2**max_cutbacks``; after ``grow_after`` sub-steps in a row that converged in at most
    ``easy_iterations`` iterations the sub-step doubles, up to dt.

    ``arc_length``: Crisfield's arc-length method; the load factor lambda on every load of the
    structure (its loads and gravity, ramps not allowed) is an unknown of each step, found on a
    sphere (``shape: spherical``) or cylinder (``cylindrical``: displacements only) of radius dl
    about the last converged state. Each coupling step is one arc-length step; dl starts where the
    first step's predictor raises lambda by ``initial``, is halved (at most ``max_cutbacks`` times)
    when a step fails, doubles after ``grow_after`` easy steps, up to ``max_ratio`` x its start.
    """

    method: Literal["load", "arc_length"] = "load"
    max_cutbacks: Annotated[int, NoBool, Field(ge=0, le=30)] = 8
    grow_after: Annotated[int, NoBool, Field(ge=1, le=1000)] = 3
    easy_iterations: Annotated[int, NoBool, Field(ge=1, le=1000)] = 5
    initial: Annotated[float, NoBool, Field(gt=0.0, le=1e6, allow_inf_nan=False)] = 0.1
    shape: Literal["cylindrical", "spherical"] = "cylindrical"
    max_ratio: Annotated[float, NoBool, Field(ge=1.0, le=1e6, allow_inf_nan=False)] = 4.0


class Integrator(Strict):
    """Implicit time integrator of a structure; ``control`` for ``scheme: static`` only."""

    scheme: Literal["newmark", "generalized_alpha", "static"] = "newmark"
    beta: Annotated[float, NoBool, Field(gt=0.0, le=0.5)] = 0.25
    gamma: Annotated[float, NoBool, Field(ge=0.5, le=1.0)] = 0.5
    rho_inf: Annotated[float, NoBool, Field(ge=0.0, le=1.0)] = 1.0
    control: LoadControl = Field(default_factory=LoadControl)

    @model_validator(mode="before")
    @classmethod
    def _control_static(cls, data: Any) -> Any:
        if isinstance(data, dict) and "control" in data and data.get("scheme", "newmark") != "static":
            scheme = data.get("scheme", "newmark")
            raise SceneError("control", f"given control with scheme {scheme}, expected scheme: static")
        return data


class Newton(Strict):
    """Newton loop settings of a nonlinear structure."""

    tolerance: Positive = 1e-8
    max_iterations: Annotated[int, NoBool, Field(ge=1, le=1000)] = 25
    modified: bool = False


class Ramp(Strict):
    """A linear ramp of a load from 0 at t = 0 to full at t = ``until``."""

    until: Duration


Dof = Literal["ux", "uy", "uz", "rx", "ry", "rz"]


class Place(Strict):
    """A selection of nodes: ``at`` (beams), ``box`` or ``group`` (a mesh group); exactly one.

    A group selects the mesh's own entities (the nodes, edges or cells of the group), so two
    coincident nodes of a slit belong to the group of their own edge only; a box selects by
    coordinates (everything inside it, coincident nodes alike).
    """

    at: Literal["start", "end"] | None = None
    box: Box | None = None
    group: Name | None = None

    def _whole(self) -> bool:
        """Whether an entry without a place means the whole structure (distributed loads)."""
        return False

    @model_validator(mode="after")
    def _one(self) -> Place:
        given = [k for k in ("at", "box", "group") if getattr(self, k) is not None]
        if len(given) > 1 or (not given and not self._whole()):
            raise ValueError(f"given {given or 'no place'}, expected exactly one of at, box, group")
        if self.box is not None:
            _check_box(self.box, "box")
        return self


_DOFS = ("ux", "uy", "uz", "rx", "ry", "rz")


def _check_fix(v: Any) -> Any:
    if isinstance(v, str):
        if v not in ("all", "translations", "rotations"):
            raise ValueError(
                f"given {v!r}, expected all, translations, rotations or a list of {', '.join(_DOFS)}"
            )
    elif isinstance(v, list):
        bad = [d for d in v if d not in _DOFS]
        if bad or not v:
            raise ValueError(f"given {v!r}, expected a non-empty list of {', '.join(_DOFS)}")
    else:
        raise ValueError(f"given {v!r}, expected all, translations, rotations or a list of dofs")
    return v


class Support(Place):
    """A support: ``fix`` all, translations, rotations, or a list of dofs; ``value`` for prescribed motion."""

    fix: Annotated[Literal["all", "translations", "rotations"] | list[Dof], BeforeValidator(_check_fix)] = (
        "all"
    )
    #: prescribed motion of fixed dofs (:mod:`.motion`); None: the fixed dofs stay at zero
    motion: dict[MotionDof, DofMotion] | None = None

    @model_validator(mode="after")
    def _motion_rules(self) -> Support:
        if self.motion:
            fix = self.fix if isinstance(self.fix, str) else "[" + ", ".join(self.fix) + "]"
            bad = motion_problem(tuple(self.motion), self.dofs(), fix)
            if bad is not None:
                raise SceneError(*bad)
        return self

    def dofs(self) -> tuple[str, ...]:
        """The fixed dofs as names."""
        if self.fix == "all":
            return ("ux", "uy", "uz", "rx", "ry", "rz")
        if self.fix == "translations":
            return ("ux", "uy", "uz")
        if self.fix == "rotations":
            return ("rx", "ry", "rz")
        return tuple(self.fix)


class Load(Place):
    """A load at a place; optional ramp.

    ``force`` [N] and ``moment`` [N m] (totals on the place), ``pressure`` [Pa] (a shell, along
    its normal), ``traction`` [Pa = N/m^2] (a shell, force per unit reference area in a fixed
    direction), ``line_load`` [N/m] (a beam, force per unit reference length in a fixed direction,
    along the whole axis). A traction without a place acts on the whole shell.
    """

    force: Vec3 | None = None
    moment: Vec3 | None = None
    pressure: Real | None = None
    traction: Vec3 | None = None
    line_load: Vec3 | None = None
    ramp: Ramp | None = None

    def _whole(self) -> bool:
        spread = self.traction is not None or self.line_load is not None
        return spread and self.force is None and self.moment is None and self.pressure is None

    @model_validator(mode="after")
    def _some(self) -> Load:
        kinds = ("force", "moment", "pressure", "traction", "line_load")
        if all(getattr(self, k) is None for k in kinds):
            raise ValueError(f"given no load, expected at least one of {', '.join(kinds)}")
        if self.line_load is not None:
            other = [k for k in kinds[:4] if getattr(self, k) is not None]
            if other or self.at is not None or self.box is not None or self.group is not None:
                given = other + [k for k in ("at", "box", "group") if getattr(self, k) is not None]
                raise ValueError(
                    f"given line_load with {', '.join(given)}, expected line_load alone "
                    "(it acts along the whole beam; a point load is a separate entry)"
                )
        return self


class CircleSection(Strict):
    """A solid circular cross-section."""

    shape: Literal["circle"]
    radius: Length


class RectangleSection(Strict):
    """A solid rectangular cross-section; ``width`` along the section's first axis."""

    shape: Literal["rectangle"]
    width: Length
    height: Length
    contact_radius: Length | None = None


Section = Annotated[CircleSection | RectangleSection, Field(discriminator="shape")]


class LineGeometry(Strict):
    """A straight beam axis from ``start`` to ``end``, or a ``polyline`` of points."""

    start: Vec3 | None = None
    end: Vec3 | None = None
    polyline: list[Vec3] | None = None

    @model_validator(mode="after")
    def _one(self) -> LineGeometry:
        straight = self.start is not None or self.end is not None
        if straight and self.polyline is not None:
            raise ValueError("given both start/end and polyline, expected one of them")
        if straight and (self.start is None or self.end is None):
            raise ValueError("given only one of start and end, expected both")
        if not straight and self.polyline is None:
            raise ValueError("given no geometry, expected start and end, or a polyline")
        pts = self.points()
        if len(pts) < 2:
            raise ValueError(f"given a polyline of {len(pts)} point, expected at least 2")
        # the beam engine's own tolerance: a segment shorter than 1e-12 of the coordinates is none
        tiny = 1e-12 * max(1.0, max(abs(c) for p in pts for c in p))
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            if math.dist(a, b) <= tiny:
                raise ValueError(
                    f"given two equal consecutive points {list(a)} and {list(b)}, expected distinct points"
                )
        return self

    def points(self) -> list[Vec3]:
        """The axis points, start to end."""
        return list(self.polyline) if self.polyline is not None else [self.start, self.end]

    @property
    def length(self) -> float:
        """Length of the axis [m]."""
        pts = self.points()
        return sum(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))


#: Most elements of one beam (20 001 nodes with 3-node elements).
MAX_BEAM_ELEMENTS = 10_000


class Elements(Strict):
    """Beam discretization: element count (at most :data:`MAX_BEAM_ELEMENTS`) and nodes per element."""

    count: Annotated[int, NoBool, Field(ge=1, le=MAX_BEAM_ELEMENTS)]
    nodes: Literal[2, 3] = 3


class StructureBase(Strict):
    """Keys common to beams and shells."""

    name: Name
    #: auto: linear until the largest nodal rotation passes ``switch_rotation`` [rad], then nonlinear
    model: Literal["nonlinear", "linear", "auto"] = "nonlinear"
    switch_rotation: Annotated[float, NoBool, Field(gt=0, le=math.pi, allow_inf_nan=False)] = 0.1
    material: StructureMaterial
    #: Rayleigh damping of the dynamic schemes; a static beam refuses it, a static shell ignores it
    damping: Rayleigh = Field(default_factory=Rayleigh)
    integrator: Integrator = Field(default_factory=Integrator)
    newton: Newton = Field(default_factory=Newton)
    supports: list[Support] = Field(default_factory=list)
    loads: list[Load] = Field(default_factory=list)
    #: true: the DEM section's gravity (none without a DEM section); false: none; [gx, gy, gz]
    #: [m/s^2]: this acceleration of gravity on the structure's mass, with or without a DEM section
    gravity: bool | Vec3 = True
    #: a shell as a belt: the tangential velocity [m/s] of its contact surface, on top of its own
    #: motion (:mod:`gipsy_cosim.scene.belts`); refused on a beam
    surface_velocity: Vec3 | None = None
    #: under MPI: auto (replicated up to gipsy_cosim.partition.AUTO_POINTS coupling points),
    #: replicated (the whole structure on every rank), distributed (partitioned over the ranks)
    partition: Literal["auto", "replicated", "distributed"] = "auto"

    @model_validator(mode="after")
    def _arc_length_loads(self) -> StructureBase:
        if self.integrator.scheme == "static" and self.integrator.control.method == "arc_length":
            if self.model != "nonlinear":
                raise SceneError(
                    "integrator.control.method",
                    f"given arc_length with model {self.model}, expected model: nonlinear (a linear "
                    "path has no limit point to follow)",
                )
            for j, ld in enumerate(self.loads):
                if ld.ramp is not None:
                    raise SceneError(
                        f"loads[{j}].ramp",
                        f"given ramp until {ld.ramp.until:g} with control.method arc_length, expected no "
                        "ramp (the path following finds the load factor on every load)",
                    )
            if not self.loads and self.gravity is False:
                raise SceneError("loads", "given no load with control.method arc_length, expected loads")
        return self

    def gravity_vector(self, dem: Dem | None) -> tuple[float, float, float] | None:
        """The acceleration of gravity on this structure [m/s^2], or None when it has none."""
        if self.gravity is True:
            g = None if dem is None else tuple(dem.gravity)
        elif self.gravity is False:
            g = None
        else:
            g = tuple(float(c) for c in self.gravity)
        return g if g is not None and any(g) else None


class BeamContact(Strict):
    """``structures[i].contact`` of a beam: its chain of contact spheres.

    The spheres (radius: the section's contact radius R) are centred on the axis at equal arc-length
    spacing of at most ``spacing`` [m]. By default they sit at the FE nodes when those are at most R
    apart, else at a spacing of at most R. Between two spheres d apart the chain is thinner:
    a particle of radius r reaches ``(R + r) - sqrt((R + r)^2 - d^2 / 4)`` nearer the axis than over a
    sphere, 0.134 R for a small particle at d = R (0.034 R at d = R / 2), and passes through once
    d >= 2 (R + r), which the scene refuses for its smallest particle.
    """

    spacing: Length | None = None

    def chain(self, length: float, radius: float, nodes: int) -> tuple[int, float]:
        """(number of spheres, their spacing) on an axis of ``length`` with ``nodes`` FE nodes.

        The FE nodes themselves when no spacing is asked and they are at most ``radius`` apart.
        """
        node_d = length / max(nodes - 1, 1)
        if self.spacing is None and node_d <= radius * (1 + 1e-9):
            return nodes, node_d
        want = self.spacing if self.spacing is not None else radius
        n = max(1, math.ceil(length / want - 1e-9))
        return n + 1, length / n


class Beam(StructureBase):
    """A geometrically exact rod; its contact surface is a chain of spheres on its axis."""

    kind: Literal["beam"]
    geometry: LineGeometry
    section: Section
    elements: Elements
    contact: BeamContact = Field(default_factory=BeamContact)

    @property
    def n_nodes(self) -> int:
        """The number of FE nodes on the axis."""
        return self.elements.count * (self.elements.nodes - 1) + 1

    @property
    def length(self) -> float:
        """The axis length [m]."""
        pts = self.geometry.points()
        return float(sum(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True)))

    @model_validator(mode="after")
    def _places(self) -> Beam:
        for key, items in (("supports", self.supports), ("loads", self.loads)):
            for j, s in enumerate(items):
                if s.at is None and not s._whole():
                    what = "box" if s.box is not None else f"group {s.group!r}"
                    raise SceneError(
                        f"{key}[{j}]", f"given {what} on a beam, expected at: start or at: end"
                    )
        for j, ld in enumerate(self.loads):
            if ld.pressure is not None:
                raise SceneError(
                    f"loads[{j}].pressure",
                    f"given pressure {ld.pressure:g} on a beam, expected force, moment or line_load",
                )
            if ld.traction is not None:
                raise SceneError(
                    f"loads[{j}].traction",
                    f"given traction {list(ld.traction)} on a beam, expected line_load (force per length)",
                )
        return self

    @model_validator(mode="after")
    def _elements_follow_the_axis(self) -> Beam:
        segments = len(self.geometry.points()) - 1
        if self.elements.count < segments:
            raise SceneError(
                "elements.count",
                f"given {self.elements.count} elements for a polyline of {segments} segments, expected at "
                f"least {segments} (one per segment: an element cannot follow a kink)",
            )
        return self

    @model_validator(mode="after")
    def _static_undamped(self) -> Beam:
        d = self.damping
        if self.integrator.scheme == "static" and (d.mass > 0 or d.stiffness > 0):
            raise SceneError(
                "damping",
                f"given damping (mass {d.mass:g}, stiffness {d.stiffness:g}) with integrator.scheme static, "
                "expected no damping (a static beam has no velocities to damp)",
            )
        return self

    @property
    def contact_radius(self) -> float:
        """Radius of the contact spheres [m]."""
        s = self.section
        if isinstance(s, CircleSection):
            return s.radius
        return s.contact_radius if s.contact_radius is not None else 0.5 * max(s.width, s.height)


_SHELL_GEOMETRIES = {
    "rectangle": ("origin", "u", "v", "divisions"),
    "plate": ("length", "width", "divisions"),
    "cylinder": ("radius", "length", "angle", "divisions"),
    "hemisphere": ("radius", "hole", "divisions"),
    "chute": ("length", "width", "wall", "divisions"),
}


class ShellGeometry(Strict):
    """A generated shell surface: ``kind`` and its parameters (meshed with 6-node triangles).

    rectangle: ``origin`` plus edge vectors ``u``, ``v``; plate: ``length``, ``width`` (in the xy
    plane from the origin); cylinder: ``radius``, ``length``, ``angle`` [deg]; hemisphere: ``radius``,
    ``hole`` [deg]; chute: ``length``, ``width``, ``wall``. ``divisions``: [n1, n2] (hemisphere: n).
    """

    kind: Literal["rectangle", "plate", "cylinder", "hemisphere", "chute"] = "rectangle"
    origin: Vec3 | None = None
    u: Vec3 | None = None
    v: Vec3 | None = None
    length: Length | None = None
    width: Length | None = None
    radius: Length | None = None
    angle: Annotated[float, NoBool, Field(gt=0.0, le=360.0)] | None = None
    hole: Annotated[float, NoBool, Field(ge=0.0, lt=90.0)] | None = None
    wall: Length | None = None
    divisions: (
        Annotated[int, NoBool, Field(ge=1, le=2000)]
        | tuple[Annotated[int, NoBool, Field(ge=1, le=2000)], Annotated[int, NoBool, Field(ge=1, le=2000)]]
    )

    @model_validator(mode="after")
    def _params(self) -> ShellGeometry:
        need = _SHELL_GEOMETRIES[self.kind]
        given = {
            k
            for k in ("origin", "u", "v", "length", "width", "radius", "angle", "hole", "wall")
            if getattr(self, k) is not None
        } | {"divisions"}
        missing = [k for k in need if k not in given]
        extra = sorted(given - set(need))
        if missing or extra:
            raise ValueError(f"given {sorted(given)} for a {self.kind}, expected exactly {list(need)}")
        two = self.kind != "hemisphere"
        if two != isinstance(self.divisions, tuple):
            raise ValueError(
                f"given divisions {self.divisions!r}, expected {'[n1, n2]' if two else 'one integer n'}"
            )
        return self

    def params(self) -> dict[str, Any]:
        """The parameters of this kind, by name."""
        return {k: getattr(self, k) for k in _SHELL_GEOMETRIES[self.kind]}


class Shell(StructureBase):
    """A shell on a 6-node triangle mesh, read from ``mesh`` or generated from ``geometry``.

    ``contact_side``: the faces particles touch, offset by half the thickness from the mid-surface:
    ``top`` (the side the mesh normal points to), ``bottom``, ``both`` (default), or ``mid`` (the
    mid-surface itself, as a surface of no thickness).
    """

    kind: Literal["shell"]
    mesh: str | None = None
    geometry: ShellGeometry | None = None
    thickness: Length
    #: factor of the drilling (in-plane rotation) penalty stiffness ``drilling * E t^3 / h^2``
    drilling: Annotated[float, NoBool, Field(gt=0.0, le=1e6, allow_inf_nan=False)] = 1.0
    #: enrich the displacement with the cubic bubble (P2 + B3)
    bubble: bool = False
    #: how the membrane, shear and drilling energies are integrated: psri (partial selective
    #: reduced integration), mitc (tied membrane and shear strains), reduced (three points) or
    #: full (six points); tests/shell/README.md
    locking: Literal["psri", "mitc", "reduced", "full"] = "psri"
    contact_side: Literal["both", "top", "bottom", "mid"] = "both"

    @model_validator(mode="after")
    def _source(self) -> Shell:
        if (self.mesh is None) == (self.geometry is None):
            raise ValueError("given both or neither of mesh and geometry, expected exactly one")
        for key, items in (("supports", self.supports), ("loads", self.loads)):
            for j, s in enumerate(items):
                if s.at is not None:
                    raise SceneError(f"{key}[{j}].at", f"given at: {s.at} on a shell, expected box or group")
        for j, ld in enumerate(self.loads):
            if ld.line_load is not None:
                raise SceneError(
                    f"loads[{j}].line_load",
                    f"given line_load {list(ld.line_load)} on a shell, expected traction (force per area) "
                    "or force (a total along the boundary edges of the place)",
                )
        if self.locking == "mitc" and self.model != "linear":
            raise SceneError(
                "locking",
                f"given locking: mitc with model: {self.model}, expected model: linear (the tied strains "
                "are verified for the linear model only; use psri for a nonlinear shell)",
            )
        return self


# --------------------------------------------------------------------------- contact and coupling
class Contact(Strict):
    """A contact law between a particle material and a structure (or another material).

    Normal damping, one rule for both models: the contact's ``restitution`` if given, else the
    smaller restitution of the two materials. ``hertz`` turns it into LIGGGHTS' Hertz damping;
    ``penalty`` into the linear spring-dashpot's absolute damping 2 zeta sqrt(k m_eff) with
    e = exp(-zeta pi / sqrt(1 - zeta^2)) for the pair's mean effective mass, unless ``damping``
    [N s/m] is given (then it is used as is; giving both is an error).

    Between two structures (beams; ``[A, A]``: a beam with itself) the contact is the coupling
    core's (:mod:`gipsy_cosim.structure_contact`): no restitution, and ``exclude`` [m] (self-contact
    only; default 4 contact radii) the arc length within which a beam's spheres do not touch.
    """

    between: tuple[Name, Name]
    model: Literal["hertz", "penalty"]
    stiffness: Stiffness | None = None
    damping: NonNegative | None = None
    restitution: Annotated[float, NoBool, Field(gt=0.0, le=1.0)] | None = None
    friction: NonNegative = 0.0
    exclude: Length | None = None
    #: LIGGGHTS' simplified JKR cohesion ``cohesion sjkr`` [J/m^3 = Pa]: an attraction k_c A of the
    #: contact area A (:mod:`gipsy_cosim.scene.cohesion`); 0: none
    cohesion_energy_density: NonNegative = 0.0

    @model_validator(mode="after")
    def _stiffness(self) -> Contact:
        if self.model == "penalty" and self.stiffness is None:
            raise ValueError("given model: penalty without stiffness, expected stiffness in N/m")
        if self.model == "hertz" and self.stiffness is not None:
            raise ValueError(
                f"given stiffness {self.stiffness:g} with model: hertz, expected no stiffness "
                "(Hertz stiffness follows from the materials)"
            )
        if self.model == "hertz" and self.damping is not None:
            raise SceneError(
                "damping",
                f"given damping {self.damping:g} with model: hertz, expected no damping (Hertz damping "
                "follows from the restitution: give restitution here or in the materials)",
            )
        if self.model == "hertz" and self.restitution is not None and self.restitution <= 0.05:
            raise SceneError(
                "restitution",
                f"given {self.restitution:g} with model: hertz, expected a number in (0.05, 1] "
                "(LIGGGHTS' Hertz damping law)",
            )
        if self.damping is not None and self.restitution is not None:
            raise SceneError(
                "damping",
                f"given damping {self.damping:g} N s/m and restitution {self.restitution:g} (the "
                "restitution key of the same entry), expected only one of them (each sets the normal "
                "damping of this contact)",
            )
        return self


class Relaxation(Strict):
    """Under-relaxation or quasi-Newton acceleration of the interface force.

    Of each iterate (iterations > 1), or, with one iteration and ``constant``, of the lagged load
    in time (explicit relaxation). ``iqn-ils`` (:mod:`gipsy_cosim.acceleration`) needs
    ``iterations > 1``.
    """

    method: Literal["none", "constant", "aitken", "iqn-ils"] = "none"
    #: constant and the first factor of Aitken and of IQN-ILS (before it has any column)
    factor: Annotated[float, NoBool, Field(gt=0.0, le=1.0)] = 0.5
    max_factor: Annotated[float, NoBool, Field(gt=0.0, le=2.0)] = 1.0
    #: IQN-ILS: past coupling steps whose secant columns are reused (0: this step's only)
    reuse: Annotated[int, NoBool, Field(ge=0, le=100)] = 8
    #: IQN-ILS: QR filter of nearly dependent columns (preCICE's QR1, QR2) and its limit
    filter: Literal["QR1", "QR2", "none"] = "QR2"
    epsilon: Annotated[float, NoBool, Field(gt=0.0, lt=1.0)] = 1e-2
    #: first iterate of each step (iterations > 1): the last DEM load, or its linear extrapolation
    predictor: Literal["none", "linear"] = "none"

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any) -> Any:
        if isinstance(data, str):
            return {"method": data}
        if isinstance(data, int | float) and not isinstance(data, bool):
            return {"method": "constant", "factor": data}
        return data


class Multirate(Strict):
    """``coupling.multirate``: structure macro-steps of up to ``max_ratio`` coupling steps.

    While no particle can reach any structure within the next ``max_ratio`` coupling steps and no
    contact load is on them, each structure takes one step of k H (k <= max_ratio, cut so that a
    macro-step ends on every output frame, checkpoint and the end) and the DEM advances k H in its
    own steps with the structures frozen. Absent: every step is a single coupling step.
    """

    max_ratio: Annotated[int, NoBool, Field(ge=2, le=10_000)]
    safety: Annotated[float, NoBool, Field(ge=1.0, le=100.0)] = 2.0  # factor on the reach distance


class Monitor(Strict):
    """``coupling.monitor``: when the run monitor warns of and stops on energy growth.

    Both are fractions of the energy the system can have (its mechanical energy at the first
    frame plus the magnitude of the external work so far) that the coupling injected
    (:mod:`gipsy_cosim.stability`): a warning once from ``warn_growth``, a stop past ``max_growth``.
    """

    warn_growth: Annotated[float, NoBool, Field(gt=0, le=10.0, allow_inf_nan=False)] = 0.03
    max_growth: Annotated[float, NoBool, Field(gt=0, le=10.0, allow_inf_nan=False)] = 0.25

    @model_validator(mode="after")
    def _ordered(self) -> Monitor:
        if self.warn_growth > self.max_growth:
            raise ValueError(
                f"given warn_growth {self.warn_growth:g} above max_growth {self.max_growth:g}, "
                "expected warn_growth <= max_growth"
            )
        return self


class Coupling(Strict):
    """``coupling``: the staggered scheme and its options."""

    scheme: Literal["staggered"] = "staggered"
    substeps: Annotated[int, NoBool, Field(ge=1, le=100_000)] = 1
    iterations: Annotated[int, NoBool, Field(ge=1, le=1000)] = 1
    tolerance: Positive = 1e-6
    relaxation: Relaxation = Field(default_factory=Relaxation)
    sleep: bool = True
    # What the DEM hands the structures for a coupling step: the impulse / dt of the interval,
    # which a Newmark structure takes as the mean load of its step (gipsy_dolfinx.mean_loads:
    # momentum and work as the DEM books them), or the load at the end of the step, which it takes
    # at t_n+1 (with one DEM step per coupling step the same loads: the Verlet step's impulse / dt
    # is the mean of its end loads).
    dem_loads: Literal["impulse", "end_of_step"] = "impulse"
    multirate: Multirate | None = None
    monitor: Monitor = Field(default_factory=Monitor)


# --------------------------------------------------------------------------- study
class Measure(Strict):
    """``study.measures[i]``: one error measure of a study (:mod:`gipsy_cosim.measures`).

    ``quantity``: ``tip`` (the displacement of the reference's most displaced node),
    ``interface_force`` (the structure's total contact force), ``particle_velocity`` (every
    particle's, or ``particle``'s), ``energy`` (the audit's ``term``, default ``injected``) or
    ``probe`` (``/probes/PROBE/FIELD`` of results.h5). ``norm``: ``max`` (largest difference over
    the window / the reference's largest magnitude), ``rms``, ``final`` (at the window's end) or
    ``peak`` (difference of the peak magnitudes) or ``mean`` (difference of the time means over
    the window, for chaotic histories). ``window: [t0, t1]`` [s], default the whole run.
    """

    name: Name
    quantity: Literal["tip", "interface_force", "particle_velocity", "energy", "probe"]
    norm: Literal["max", "rms", "final", "peak", "mean"] = "max"
    window: tuple[NonNegative, NonNegative] | None = None
    structure: Name | None = None
    particle: Annotated[int, NoBool, Field(ge=1)] | None = None
    term: str = "injected"
    probe: Name | None = None
    field: Literal["displacement", "velocity", "rotation", "position"] = "displacement"

    @model_validator(mode="after")
    def _check(self) -> Measure:
        if self.window is not None and not self.window[0] < self.window[1]:
            raise ValueError(f"window: given {list(self.window)}, expected [t0, t1] with t0 < t1")
        if (self.quantity == "probe") != (self.probe is not None):
            raise ValueError("given quantity and probe, expected probe: NAME exactly with quantity: probe")
        return self


class Study(Strict):
    """``study``: settings to compare (run by ``gipsy study`` and ``gipsy tune``; ``gipsy run`` ignores it).

    ``vary`` maps a ``--set`` key path to its values, the finest first. ``design``: ``one_at_a_time``
    (the reference takes every key at its first value, each other run changes one key to one of its
    other values), ``full`` (every combination) or ``lhs`` (a Latin hypercube of ``samples``
    combinations, drawn with ``seed``). ``set`` holds overrides applied to every run of the study
    (e.g. a shorter ``time.end``). ``measures``: the error measures (default: ``outputs``, the
    three classic ones); ``marked``: named settings (lists of overrides) run beside and marked in
    the table and the plot (e.g. the paper's). ``wrong_above``: the error above which a finished
    point of a stability map counts as wrong.
    """

    vary: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)
    set: list[str] = Field(default_factory=list)
    design: Literal["one_at_a_time", "full", "lhs"] = "one_at_a_time"
    samples: Annotated[int, NoBool, Field(ge=1, le=10000)] = 10
    seed: Annotated[int, NoBool, Field(ge=0)] = 0
    outputs: list[Literal["tip", "peak_force", "rebound"]] = Field(
        default_factory=lambda: ["tip", "peak_force", "rebound"]
    )
    measures: list[Measure] = Field(default_factory=list)
    marked: dict[Name, list[str]] = Field(default_factory=dict)
    wrong_above: Annotated[float, NoBool, Field(gt=0.0, allow_inf_nan=False)] = 0.1
    structure: Name | None = None  # whose tip and contact force are compared (default: the first)




# the particle flows (their own file) use the models above; Dem refers to them
from gipsy_cosim.scene.flows import Inlet, Outlet  # noqa: E402

Dem.model_rebuild()
