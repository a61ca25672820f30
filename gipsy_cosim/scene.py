# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene format: a YAML file in SI units, validated with pydantic before any engine starts.

The section and key names are fixed (see ``cases/rod_impact/case.yaml`` for a full example)::

    name, time: {dt, end}, output: {dir, every}
    dem: {engine: liggghts, domain, gravity, materials: {NAME: {...}}, particles: [...], walls: [...]}
    structures: [{name, kind: beam|shell, model, material, damping, integrator, supports, loads, ...}]
    contact: [{between: [MATERIAL, STRUCTURE|MATERIAL], model: hertz|penalty, stiffness, damping, friction}]
    coupling: {scheme: staggered, substeps, iterations, tolerance, relaxation}

Every model forbids unknown keys (with a did-you-mean) and every error is a
:class:`~gipsy_cosim.errors.ConfigError` that names the YAML path, the value given and what was
expected. Names (materials, structures) are restricted to ``[A-Za-z][A-Za-z0-9_]*`` so that no
user string can ever carry a LIGGGHTS command; engines receive numbers and enums only.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from gipsy_cosim.errors import ConfigError

__all__ = [
    "Scene",
    "load_scene",
    "parse_scene",
    "apply_overrides",
    "scene_to_yaml",
    "format_path",
    "MAX_NAME",
]

MAX_NAME = 32
NAME_PATTERN = rf"^[A-Za-z][A-Za-z0-9_]{{0,{MAX_NAME - 1}}}$"


def _no_bool(v: Any) -> Any:
    if isinstance(v, bool):
        raise ValueError(f"given {str(v).lower()}, expected a number")
    return v


NoBool = BeforeValidator(_no_bool)
Name = Annotated[str, Field(pattern=NAME_PATTERN)]
Pos = Annotated[float, NoBool, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, NoBool, Field(ge=0, allow_inf_nan=False)]
Real = Annotated[float, NoBool, Field(allow_inf_nan=False)]


def _n_items(n: int, what: str) -> Any:
    def check(v: Any) -> Any:
        if not isinstance(v, list | tuple) or len(v) != n:
            raise ValueError(f"given {_short(v)}, expected {what}")
        return v

    return BeforeValidator(check)


Vec3 = Annotated[tuple[Real, Real, Real], _n_items(3, "a list of 3 numbers [x, y, z]")]
Box = Annotated[tuple[Vec3, Vec3], _n_items(2, "two corners [[x0, y0, z0], [x1, y1, z1]]")]


class Strict(BaseModel):
    """Base of every scene model: unknown keys are errors, with a did-you-mean."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _unknown_keys(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        known = set(cls.model_fields)
        for key in data:
            if key not in known:
                close = difflib.get_close_matches(str(key), sorted(known), n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                text = f"given unknown key {str(key)!r}{hint} (expected one of: {', '.join(sorted(known))})"
                raise PydanticCustomError(
                    "unknown_key", text.replace("{", "(").replace("}", ")"), {"key": str(key)}
                )
        return data


def _check_box(box: Box, what: str) -> Box:
    lo, hi = box
    if not all(a < b for a, b in zip(lo, hi, strict=True)):
        raise ValueError(f"given {what} {list(lo)} .. {list(hi)}, expected min < max in x, y and z")
    return box


# --------------------------------------------------------------------------- time and output
class Time(Strict):
    """``time``: the coupling (structural) step and the end time [s]."""

    dt: Pos
    end: Pos

    @model_validator(mode="after")
    def _end_after_dt(self) -> Time:
        if self.end < self.dt:
            raise ValueError(f"given end = {self.end:g} s < dt = {self.dt:g} s, expected end >= dt")
        return self


class Output(Strict):
    """``output``: where results go, and the output interval ``every`` [s] (a multiple of dt)."""

    dir: str = "results"
    every: Pos | None = None
    paraview: bool = True


# --------------------------------------------------------------------------- DEM
class Material(Strict):
    """A particle material."""

    young: Pos
    poisson: Annotated[float, NoBool, Field(gt=-1.0, lt=0.5)]
    density: Pos
    restitution: Annotated[float, NoBool, Field(gt=0.0, le=1.0)] = 1.0
    friction: NonNeg = 0.0
    rolling_friction: NonNeg = 0.0


class SingleParticle(Strict):
    """One particle with its initial state."""

    material: Name
    radius: Pos
    position: Vec3
    velocity: Vec3 = (0.0, 0.0, 0.0)
    spin: Vec3 = (0.0, 0.0, 0.0)


class SizeDistribution(Strict):
    """Radii uniformly distributed in [min, max]."""

    kind: Literal["uniform"] = "uniform"
    min: Pos
    max: Pos

    @model_validator(mode="after")
    def _ordered(self) -> SizeDistribution:
        if self.max < self.min:
            raise ValueError(f"given min = {self.min:g} > max = {self.max:g}, expected min <= max")
        return self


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
    radius: Pos
    length: Pos


def _region_kind(v: Any) -> str:
    if isinstance(v, dict):
        return "region_box" if "box" in v else "region_cylinder"
    return "region_box" if isinstance(v, BoxRegion) else "region_cylinder"


class Pack(Strict):
    """A pack of ``count`` particles filling a region."""

    material: Name
    radius: Pos | None = None
    distribution: SizeDistribution | None = None
    count: Annotated[int, NoBool, Field(ge=1, le=10_000_000)]
    region: Annotated[
        Annotated[BoxRegion, Tag("region_box")] | Annotated[CylinderRegion, Tag("region_cylinder")],
        Discriminator(_region_kind),
    ]
    velocity: Vec3 = (0.0, 0.0, 0.0)
    seed: Annotated[int, NoBool, Field(ge=1, lt=2**31)] = 12345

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

    @field_validator("normal")
    @classmethod
    def _unit(cls, v: Vec3) -> Vec3:
        n = math.sqrt(sum(c * c for c in v))
        if n == 0.0:
            raise ValueError("given normal [0, 0, 0], expected a non-zero vector")
        return tuple(c / n for c in v)


class MeshWall(Strict):
    """A rigid triangle mesh read from a file (STL)."""

    mesh: str
    material: Name | None = None
    velocity: Vec3 = (0.0, 0.0, 0.0)
    scale: Pos = 1.0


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
    coefficient: NonNeg


class Dem(Strict):
    """``dem``: the particle side."""

    engine: Name = "liggghts"  # a registered DEM engine (gipsy_cosim.registry)
    domain: Box
    gravity: Vec3 = (0.0, 0.0, 0.0)
    materials: dict[Name, Material] = Field(default_factory=dict)
    particles: list[ParticleEntry] = Field(default_factory=list)
    walls: list[WallEntry] = Field(default_factory=list)
    drag: Drag | None = None
    skin: Pos | None = None

    @field_validator("domain")
    @classmethod
    def _domain(cls, v: Box) -> Box:
        return _check_box(v, "domain")


# --------------------------------------------------------------------------- structures
class StructureMaterial(Strict):
    """Isotropic linear-elastic material of a structure."""

    young: Pos
    poisson: Annotated[float, NoBool, Field(ge=0.0, lt=0.5)]
    density: Pos


class Rayleigh(Strict):
    """Rayleigh damping C = mass * M + stiffness * K."""

    mass: NonNeg = 0.0
    stiffness: NonNeg = 0.0


class Integrator(Strict):
    """Implicit time integrator of a structure."""

    scheme: Literal["newmark", "generalized_alpha", "static"] = "newmark"
    beta: Annotated[float, NoBool, Field(gt=0.0, le=0.5)] = 0.25
    gamma: Annotated[float, NoBool, Field(ge=0.5, le=1.0)] = 0.5
    rho_inf: Annotated[float, NoBool, Field(ge=0.0, le=1.0)] = 1.0


class Newton(Strict):
    """Newton loop settings of a nonlinear structure."""

    tolerance: Pos = 1e-8
    max_iterations: Annotated[int, NoBool, Field(ge=1, le=1000)] = 25
    modified: bool = False


class Ramp(Strict):
    """A linear ramp of a load from 0 at t = 0 to full at t = ``until``."""

    until: Pos


Dof = Literal["ux", "uy", "uz", "rx", "ry", "rz"]


class Place(Strict):
    """A selection of nodes: ``at`` (beams), ``box`` or ``group`` (gmsh physical group); exactly one."""

    at: Literal["start", "end"] | None = None
    box: Box | None = None
    group: Name | None = None

    @model_validator(mode="after")
    def _one(self) -> Place:
        given = [k for k in ("at", "box", "group") if getattr(self, k) is not None]
        if len(given) != 1:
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
    """A load at a place: ``force`` [N], ``moment`` [N m] or ``pressure`` [Pa]; optional ramp."""

    force: Vec3 | None = None
    moment: Vec3 | None = None
    pressure: Real | None = None
    ramp: Ramp | None = None

    @model_validator(mode="after")
    def _some(self) -> Load:
        if self.force is None and self.moment is None and self.pressure is None:
            raise ValueError("given no force, moment or pressure, expected at least one")
        return self


class CircleSection(Strict):
    """A solid circular cross-section."""

    shape: Literal["circle"]
    radius: Pos


class RectangleSection(Strict):
    """A solid rectangular cross-section; ``width`` along the section's first axis."""

    shape: Literal["rectangle"]
    width: Pos
    height: Pos
    contact_radius: Pos | None = None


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
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            if math.dist(a, b) == 0.0:
                raise ValueError(f"given two equal consecutive points {list(a)}, expected distinct points")
        return self

    def points(self) -> list[Vec3]:
        """The axis points, start to end."""
        return list(self.polyline) if self.polyline is not None else [self.start, self.end]

    @property
    def length(self) -> float:
        """Length of the axis [m]."""
        pts = self.points()
        return sum(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))


class Elements(Strict):
    """Beam discretization: element count and nodes per element."""

    count: Annotated[int, NoBool, Field(ge=1, le=100_000)]
    nodes: Literal[2, 3] = 3


class StructureBase(Strict):
    """Keys common to beams and shells."""

    name: Name
    #: auto: linear until the largest nodal rotation passes ``switch_rotation`` [rad], then nonlinear
    model: Literal["nonlinear", "linear", "auto"] = "nonlinear"
    switch_rotation: Annotated[float, NoBool, Field(gt=0, le=math.pi, allow_inf_nan=False)] = 0.1
    material: StructureMaterial
    damping: Rayleigh = Field(default_factory=Rayleigh)
    integrator: Integrator = Field(default_factory=Integrator)
    newton: Newton = Field(default_factory=Newton)
    supports: list[Support] = Field(default_factory=list)
    loads: list[Load] = Field(default_factory=list)
    gravity: bool = True


class Beam(StructureBase):
    """A geometrically exact rod; its contact surface is a chain of spheres on its axis."""

    kind: Literal["beam"]
    geometry: LineGeometry
    section: Section
    elements: Elements

    @model_validator(mode="after")
    def _places(self) -> Beam:
        for i, s in enumerate(self.supports + self.loads):
            if s.group is not None:
                raise ValueError(f"given group {s.group!r} on a beam (entry {i}), expected at or box")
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
    length: Pos | None = None
    width: Pos | None = None
    radius: Pos | None = None
    angle: Annotated[float, NoBool, Field(gt=0.0, le=360.0)] | None = None
    hole: Annotated[float, NoBool, Field(ge=0.0, lt=90.0)] | None = None
    wall: Pos | None = None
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
    """A shell on a 6-node triangle mesh, read from ``mesh`` or generated from ``geometry``."""

    kind: Literal["shell"]
    mesh: str | None = None
    geometry: ShellGeometry | None = None
    thickness: Pos

    @model_validator(mode="after")
    def _source(self) -> Shell:
        if (self.mesh is None) == (self.geometry is None):
            raise ValueError("given both or neither of mesh and geometry, expected exactly one")
        for i, s in enumerate(self.supports + self.loads):
            if s.at is not None:
                raise ValueError(f"given at: {s.at} on a shell (entry {i}), expected box or group")
        return self


Structure = Annotated[Beam | Shell, Field(discriminator="kind")]


# --------------------------------------------------------------------------- contact and coupling
class Contact(Strict):
    """A contact law between a particle material and a structure (or another material)."""

    between: tuple[Name, Name]
    model: Literal["hertz", "penalty"]
    stiffness: Pos | None = None
    damping: NonNeg = 0.0
    friction: NonNeg = 0.0

    @model_validator(mode="after")
    def _stiffness(self) -> Contact:
        if self.model == "penalty" and self.stiffness is None:
            raise ValueError("given model: penalty without stiffness, expected stiffness in N/m")
        if self.model == "hertz" and self.stiffness is not None:
            raise ValueError(
                f"given stiffness {self.stiffness:g} with model: hertz, expected no stiffness "
                "(Hertz stiffness follows from the materials)"
            )
        return self


class Relaxation(Strict):
    """Under-relaxation of the interface force.

    Of each iterate (iterations > 1), or, with one iteration and ``constant``, of the lagged load
    in time (explicit relaxation).
    """

    method: Literal["none", "constant", "aitken"] = "none"
    factor: Annotated[float, NoBool, Field(gt=0.0, le=1.0)] = 0.5
    max_factor: Annotated[float, NoBool, Field(gt=0.0, le=2.0)] = 1.0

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


class Coupling(Strict):
    """``coupling``: the staggered scheme and its options."""

    scheme: Literal["staggered"] = "staggered"
    substeps: Annotated[int, NoBool, Field(ge=1, le=100_000)] = 1
    iterations: Annotated[int, NoBool, Field(ge=1, le=1000)] = 1
    tolerance: Pos = 1e-6
    relaxation: Relaxation = Field(default_factory=Relaxation)
    sleep: bool = True
    # What the DEM hands the structures for a coupling step: the impulse / dt of the interval
    # (momentum exact per step), or the load at the end of the step, which is what a trapezoidal
    # (Newmark gamma = 1/2) structure expects at t_n+1 and, with one DEM step per coupling step,
    # also passes the momentum exactly (the structure's trapezoid is the particles' Verlet sum).
    dem_loads: Literal["impulse", "end_of_step"] = "impulse"
    multirate: Multirate | None = None


# --------------------------------------------------------------------------- study
class Study(Strict):
    """``study``: fidelity settings to compare (run by ``gipsy study``, ignored by ``gipsy run``).

    ``vary`` maps a ``--set`` key path to its values, the finest first; the reference run takes
    every key at its first value, and each other run changes one key to one of its other values.
    ``set`` holds overrides applied to every run of the study (e.g. a shorter ``time.end``).
    """

    vary: dict[str, Annotated[list[Any], Field(min_length=1)]] = Field(default_factory=dict)
    set: list[str] = Field(default_factory=list)
    outputs: list[Literal["tip", "peak_force", "rebound"]] = Field(
        default_factory=lambda: ["tip", "peak_force", "rebound"]
    )
    structure: Name | None = None  # whose tip and contact force are compared (default: the first)


# --------------------------------------------------------------------------- the scene
class Scene(Strict):
    """A complete scene."""

    name: Name
    time: Time
    output: Output = Field(default_factory=Output)
    dem: Dem | None = None
    structures: list[Structure] = Field(default_factory=list)
    contact: list[Contact] = Field(default_factory=list)
    coupling: Coupling = Field(default_factory=Coupling)
    study: Study | None = None

    @model_validator(mode="after")
    def _cross(self) -> Scene:
        _check_scene(self)
        return self

    # Convenience ---------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of coupling steps."""
        return max(1, round(self.time.end / self.time.dt))

    @property
    def output_every(self) -> int:
        """Output interval in coupling steps."""
        if self.output.every is None:
            return max(1, self.n_steps // 100)
        return max(1, round(self.output.every / self.time.dt))

    @property
    def dem_dt(self) -> float:
        """The DEM time step [s] (coupling step over substeps)."""
        return self.time.dt / self.coupling.substeps

    def structure(self, name: str) -> Beam | Shell:
        """The structure called ``name``."""
        for s in self.structures:
            if s.name == name:
                return s
        raise KeyError(name)

    def contact_for(self, a: str, b: str) -> Contact | None:
        """The contact entry between ``a`` and ``b`` (in either order), if any."""
        for c in self.contact:
            if set(c.between) == {a, b} and (a != b or c.between == (a, b)):
                return c
        return None


class _SceneError(ValueError):
    """A cross-section error with its own path (converted into a ConfigError by :func:`parse_scene`)."""

    def __init__(self, path: str, message: str) -> None:
        self.path = path
        super().__init__(message)


def _inside(p: Vec3, r: float, box: Box) -> bool:
    lo, hi = box
    return all(lo[i] + r <= p[i] <= hi[i] - r for i in range(3))


def _check_scene(s: Scene) -> None:
    """Checks that span sections; each raises :class:`_SceneError` with the offending path."""
    names = [st.name for st in s.structures]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise _SceneError(f"structures[{i}].name", f"given {n!r} twice, expected unique names")
    if s.dem is None and not s.structures:
        raise _SceneError("", "given neither dem nor structures, expected at least one of them")
    if s.coupling.iterations == 1 and s.coupling.relaxation.method == "aitken":
        raise _SceneError(
            "coupling.relaxation.method",
            "given 'aitken' with iterations: 1, expected iterations > 1 (Aitken needs two iterates) "
            "or 'constant' (explicit relaxation of the lagged load)",
        )
    steps = s.time.end / s.time.dt
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise _SceneError(
            "time.end", f"given end = {s.time.end:g} s, expected a multiple of dt = {s.time.dt:g} s"
        )
    if s.output.every is not None:
        k = s.output.every / s.time.dt
        if k < 1 - 1e-9 or abs(k - round(k)) > 1e-6 * max(1.0, k):
            raise _SceneError(
                "output.every",
                f"given {s.output.every:g} s, expected a positive multiple of dt = {s.time.dt:g} s",
            )
    materials = set(s.dem.materials) if s.dem else set()
    overlap = materials & set(names)
    if overlap:
        n = sorted(overlap)[0]
        raise _SceneError(
            "structures", f"given the name {n!r} for a material and a structure, expected distinct"
        )
    if s.dem is not None:
        _check_dem(s.dem)
        for i, st in enumerate(s.structures):
            if isinstance(st, Beam):
                for p in st.geometry.points():
                    if not _inside(p, st.contact_radius, s.dem.domain):
                        raise _SceneError(
                            f"structures[{i}].geometry",
                            f"given axis point {list(p)} with contact radius {st.contact_radius:g}, "
                            f"expected it inside dem.domain {[list(c) for c in s.dem.domain]}",
                        )
            elif st.geometry is not None and st.geometry.kind == "rectangle":
                g = st.geometry
                for a in (0.0, 1.0):
                    for b in (0.0, 1.0):
                        p = tuple(g.origin[k] + a * g.u[k] + b * g.v[k] for k in range(3))
                        if not _inside(p, 0.0, s.dem.domain):
                            raise _SceneError(
                                f"structures[{i}].geometry",
                                f"given corner {list(p)}, expected it inside dem.domain",
                            )
        for st in s.structures:
            if not isinstance(st, Beam):
                continue
            pts = st.geometry.points()
            for j, p in enumerate(s.dem.particles):
                if not isinstance(p, SingleParticle):
                    continue
                d = min(_segment_distance(p.position, a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
                if d < p.radius + st.contact_radius:
                    raise _SceneError(
                        f"dem.particles[{j}].position",
                        f"given {list(p.position)}, {d:.4g} m from the axis of structure {st.name!r}; "
                        f"expected a start outside its contact surface (distance >= "
                        f"{p.radius + st.contact_radius:g} m)",
                    )
    for i, c in enumerate(s.contact):
        a, b = c.between
        if a not in materials:
            hint = _hint(a, materials)
            raise _SceneError(
                f"contact[{i}].between[0]",
                f"given {a!r}, expected a dem material{hint} (known: {sorted(materials) or 'none'})",
            )
        if b not in materials and b not in names:
            hint = _hint(b, materials | set(names))
            raise _SceneError(
                f"contact[{i}].between[1]",
                f"given {b!r}, expected a structure or material{hint} "
                f"(known: {sorted(materials | set(names)) or 'none'})",
            )
        for j, d in enumerate(s.contact[:i]):
            if set(d.between) == {a, b}:
                raise _SceneError(f"contact[{i}].between", f"given {[a, b]} again (also contact[{j}])")
    if s.dem is not None and s.dem.particles:
        used = {p.material for p in s.dem.particles}
        for st in s.structures:
            for m in sorted(used):
                if s.contact_for(m, st.name) is None:
                    raise _SceneError(
                        "contact",
                        f"given no contact between material {m!r} and structure {st.name!r}, "
                        f"expected an entry 'between: [{m}, {st.name}]'",
                    )
        _check_dt(s)
    if s.coupling.dem_loads == "end_of_step" and s.coupling.substeps != 1:
        raise _SceneError(
            "coupling.dem_loads",
            f"given end_of_step with {s.coupling.substeps} sub-steps, expected impulse (end_of_step is exact "
            "only with one DEM step per coupling step)",
        )
    if s.dem is None and s.coupling.substeps != 1:
        raise _SceneError("coupling.substeps", f"given {s.coupling.substeps} without dem, expected 1")


def _segment_distance(p: Vec3, a: Vec3, b: Vec3) -> float:
    """Distance from point p to the segment a-b."""
    ab = [b[k] - a[k] for k in range(3)]
    ap = [p[k] - a[k] for k in range(3)]
    den = sum(c * c for c in ab)
    t = 0.0 if den == 0.0 else max(0.0, min(1.0, sum(ab[k] * ap[k] for k in range(3)) / den))
    return math.dist(p, [a[k] + t * ab[k] for k in range(3)])


def _hint(v: str, options: set[str]) -> str:
    close = difflib.get_close_matches(v, sorted(options), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def _check_dem(d: Dem) -> None:
    if not d.particles:
        raise _SceneError(
            "dem.particles",
            "given no particles, expected at least one entry (a scene without particles has no dem section)",
        )
    for i, p in enumerate(d.particles):
        if p.material not in d.materials:
            raise _SceneError(
                f"dem.particles[{i}].material",
                f"given {p.material!r}, expected one of dem.materials{_hint(p.material, set(d.materials))} "
                f"(known: {sorted(d.materials) or 'none'})",
            )
        if isinstance(p, SingleParticle):
            if not _inside(p.position, p.radius, d.domain):
                raise _SceneError(
                    f"dem.particles[{i}].position",
                    f"given {list(p.position)} with radius {p.radius:g}, expected the particle "
                    f"inside dem.domain {[list(c) for c in d.domain]}",
                )
        else:
            reg = p.region
            if isinstance(reg, BoxRegion):
                lo, hi = reg.box
                ok = _inside(lo, 0.0, d.domain) and _inside(hi, 0.0, d.domain)
            else:
                ax = "xyz".index(reg.axis)
                ok = all(
                    d.domain[0][k] <= reg.center[k] - (reg.length / 2 if k == ax else reg.radius)
                    and reg.center[k] + (reg.length / 2 if k == ax else reg.radius) <= d.domain[1][k]
                    for k in range(3)
                )
            if not ok:
                raise _SceneError(
                    f"dem.particles[{i}].region", "given a region, expected it inside dem.domain"
                )
    singles = [(i, p) for i, p in enumerate(d.particles) if isinstance(p, SingleParticle)]
    for a in range(len(singles)):
        for b in range(a):
            (i, p), (j, q) = singles[a], singles[b]
            if math.dist(p.position, q.position) < p.radius + q.radius:
                raise _SceneError(
                    f"dem.particles[{i}].position",
                    f"given {list(p.position)}, overlapping dem.particles[{j}]; expected a centre distance "
                    f">= {p.radius + q.radius:g} m",
                )
    for i, w in enumerate(d.walls):
        if w.material is not None and w.material not in d.materials:
            raise _SceneError(
                f"dem.walls[{i}].material", f"given {w.material!r}, expected one of dem.materials"
            )


def _check_dt(s: Scene) -> None:
    """Explicit-integration limit of the penalty contacts: the DEM step must resolve the contact."""
    assert s.dem is not None
    for i, c in enumerate(s.contact):
        if c.model != "penalty":
            continue
        masses = []
        for p in s.dem.particles:
            if p.material in c.between:
                rmin = p.radius if p.radius is not None else p.distribution.min  # type: ignore[union-attr]
                masses.append(s.dem.materials[p.material].density * 4.0 / 3.0 * math.pi * rmin**3)
        if not masses:
            continue
        m = min(masses)
        if c.between[0] in s.dem.materials and c.between[1] in s.dem.materials:
            m = 0.5 * m
        omega = math.sqrt(c.stiffness / m)
        # Central differences are stable for omega*dt < 2; we ask omega*dt <= 0.5 (>= 2*pi/0.5 ~ 12 steps
        # per contact period), so that the contact duration and rebound are resolved, not just stable.
        limit = 0.5 / omega
        if s.dem_dt > limit:
            raise _SceneError(
                "time.dt",
                f"given DEM dt = {s.dem_dt:g} s (time.dt / coupling.substeps), which exceeds the contact "
                f"limit {limit:.3g} s for penalty {c.stiffness:g} N/m (contact[{i}]) and particle mass "
                f"{m:.3g} kg; expected dt <= {limit:.3g} s or more coupling.substeps",
            )


# --------------------------------------------------------------------------- errors
_TAGS = {
    "particle_single",
    "particle_pack",
    "wall_plane",
    "wall_mesh",
    "region_box",
    "region_cylinder",
    "beam",
    "shell",
    "circle",
    "rectangle",
    "BoxRegion",
    "CylinderRegion",
    "tuple[Name, Name]",
}


def format_path(loc: tuple[Any, ...]) -> str:
    """``('structures', 0, 'elements', 'count')`` -> ``structures[0].elements.count``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif (
            part in _TAGS
            or part == "[key]"
            or (isinstance(part, str) and part.startswith(("function-", "literal[")))
        ):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


def _expected(err: dict[str, Any]) -> str:
    t, ctx = err["type"], err.get("ctx") or {}
    table = {
        "greater_than": lambda: f"a number > {ctx.get('gt')}",
        "greater_than_equal": lambda: f"a number >= {ctx.get('ge')}",
        "less_than": lambda: f"a number < {ctx.get('lt')}",
        "less_than_equal": lambda: f"a number <= {ctx.get('le')}",
        "float_type": lambda: "a number",
        "float_parsing": lambda: "a number",
        "finite_number": lambda: "a finite number",
        "int_type": lambda: "an integer",
        "int_parsing": lambda: "an integer",
        "int_from_float": lambda: "an integer",
        "bool_type": lambda: "true or false",
        "bool_parsing": lambda: "true or false",
        "string_type": lambda: "a string",
        "literal_error": lambda: f"one of {ctx.get('expected')}",
        "string_pattern_mismatch": lambda: (
            f"a name of at most {MAX_NAME} letters, digits or '_', starting with a letter"
        ),
        "tuple_type": lambda: "a list",
        "list_type": lambda: "a list",
        "dict_type": lambda: "a mapping (key: value)",
        "model_type": lambda: "a mapping (key: value)",
        "model_attributes_type": lambda: "a mapping (key: value)",
        "too_short": lambda: f"a list of {ctx.get('min_length', '?')} items" if t == "too_short" else "",
        "too_long": lambda: f"a list of at most {ctx.get('max_length', '?')} items",
        "union_tag_invalid": lambda: f"one of {ctx.get('expected_tags')}",
        "union_tag_not_found": lambda: f"the key {ctx.get('discriminator')}",
    }
    f = table.get(t)
    return f() if f else err["msg"]


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _convert(exc: ValidationError) -> ConfigError:
    """Turn pydantic's first error into a ConfigError (the others are listed after it)."""
    msgs: list[tuple[str, str]] = []
    for err in exc.errors():
        path = format_path(err["loc"])
        t = err["type"]
        if t == "unknown_key":
            key = err["ctx"]["key"]
            path = f"{path}.{key}" if path else key
            msg = err["msg"]
        elif t == "union_tag_invalid":
            key = str(err["ctx"].get("discriminator", "")).strip("'")
            path = f"{path}.{key}" if key else path
            msg = f"given {_short(err['ctx'].get('tag'))}, expected one of {err['ctx'].get('expected_tags')}"
        elif t == "missing":
            msg = "missing, expected this key"
        elif t == "value_error":
            inner = err.get("ctx", {}).get("error")
            if isinstance(inner, _SceneError):
                path = inner.path
                msg = str(inner)
            else:
                msg = err["msg"].removeprefix("Value error, ")
        else:
            msg = f"given {_short(err['input'])}, expected {_expected(err)}"
        msgs.append((path, msg))
    path, msg = msgs[0]
    extra = len({m for m in msgs}) - 1
    if extra > 0:
        msg += (
            f" (and {extra} more error{'s' if extra > 1 else ''}: "
            + "; ".join(f"{p}: {m}" for p, m in msgs[1:4])
            + (" ..." if extra > 3 else "")
            + ")"
        )
    return ConfigError(msg, path or "scene")


# --------------------------------------------------------------------------- loading
def _parse_value(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``key.path=value`` overrides (values parsed as YAML) to the raw scene mapping.

    A list is indexed by position (``structures.0.elements.count``) or by an item's ``name``
    (``structures.rod.elements.count``).
    """
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"given {item!r}, expected key.path=value", "--set")
        key, _, text = item.partition("=")
        parts = [p for p in key.strip().split(".") if p]
        if not parts:
            raise ConfigError(f"given {item!r}, expected a non-empty key path", "--set")
        node: Any = data
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                idx = _list_index(node, part, where)
                if last:
                    node[idx] = _parse_value(text)
                else:
                    node = node[idx]
            elif isinstance(node, dict):
                if last:
                    node[part] = _parse_value(text)
                else:
                    if node.get(part) is None:
                        node[part] = {}
                    node = node[part]
            else:
                raise ConfigError(f"given {item!r}: {where} is a value, expected a section", "--set")
    return data


def _list_index(node: list[Any], part: str, where: str) -> int:
    if part.lstrip("-").isdigit():
        idx = int(part)
        if not -len(node) <= idx < len(node):
            raise ConfigError(f"given index {idx}, expected 0..{len(node) - 1}", f"--set {where}")
        return idx
    for i, v in enumerate(node):
        if isinstance(v, dict) and v.get("name") == part:
            return i
    raise ConfigError(f"given {part!r}, expected a list index or the name of an item", f"--set {where}")


def parse_scene(data: Any, base_dir: Path | None = None) -> Scene:
    """Validate a raw mapping into a :class:`Scene`; raise :class:`ConfigError` on the first problem."""
    if not isinstance(data, dict):
        raise ConfigError(f"given {_short(data)}, expected a mapping of sections", "scene")
    try:
        scene = Scene.model_validate(data)
    except ValidationError as exc:
        raise _convert(exc) from None
    except _SceneError as exc:  # pragma: no cover - pydantic wraps it, kept for safety
        raise ConfigError(str(exc), exc.path or "scene") from None
    if base_dir is not None:
        _check_files(scene, base_dir)
    return scene


def _check_files(scene: Scene, base: Path) -> None:
    for i, st in enumerate(scene.structures):
        if isinstance(st, Shell) and st.mesh is not None and not (base / st.mesh).is_file():
            raise ConfigError(f"given {st.mesh!r}, expected an existing mesh file", f"structures[{i}].mesh")
    if scene.dem is not None:
        for i, w in enumerate(scene.dem.walls):
            if isinstance(w, MeshWall) and not (base / w.mesh).is_file():
                raise ConfigError(f"given {w.mesh!r}, expected an existing STL file", f"dem.walls[{i}].mesh")


def load_scene(path: str | Path, overrides: list[str] | None = None) -> tuple[Scene, dict[str, Any]]:
    """Read, override and validate a scene file. Returns the scene and the raw mapping as run."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"given {str(path)!r}, expected an existing scene file", "scene")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown place"
        raise ConfigError(f"YAML syntax error at {where}: {getattr(exc, 'problem', exc)}", str(p)) from None
    except UnicodeDecodeError:
        raise ConfigError("given a binary file, expected YAML text", str(p)) from None
    if data is None:
        data = {}
    if isinstance(data, dict) and overrides:
        data = apply_overrides(data, overrides)
    return parse_scene(data, base_dir=p.parent), data


def scene_to_yaml(data: dict[str, Any]) -> str:
    """The raw scene mapping as YAML text (stored in results.h5 as it was run)."""
    return yaml.safe_dump(data, sort_keys=False)
