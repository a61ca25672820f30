# SPDX-License-Identifier: GPL-3.0-or-later
"""The validated description of a LIGGGHTS run (the contract between a scene and the engine).

Everything here is numbers, enums, numpy arrays and paths. Names (materials, surfaces) are used
only on the Python side to connect entries; they never reach a LIGGGHTS command, which the engine
generates from numbers alone. Each constructor validates its own values and raises
:class:`~gipsy_cosim.errors.ConfigError` ("given X, expected Y"); :class:`LiggghtsSpec` checks the
cross-references (unknown material, duplicate surface name, a body outside the domain...).

Units are SI throughout. Contact laws:

* ``hertz``: Hertz-Mindlin with tangential history (stick-slip), restitution by LIGGGHTS' damping
  law, Young's modulus and Poisson ratio from the two materials.
* ``penalty``: a linear spring-dashpot (LIGGGHTS ``hooke/stiffness``, ``absolute_damping on``):
  F_n = kn * overlap + damping * closing speed; ``damping`` [N s/m] if given, else derived from
  the restitution (the contact's, else the smaller of the two materials') with the pair's mean
  effective mass (:mod:`~gipsy_liggghts.restitution`), plus an optional tangential stiffness
  (default 2/7 of kn) and friction.

LIGGGHTS 3.8 has a single pair style, so every particle-particle and particle-beam contact of a
scene must use the same law (beam spheres are atoms); walls and shells may each have their own.
"""

from __future__ import annotations

import enum
import functools
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.belts import belt_faces, check_tangential
from gipsy_liggghts.wall_motion import RotateSpec, WiggleSpec, moves

_MAX_BINS = 2**31 - 1  # LIGGGHTS' MAXSMALLINT: the most neighbour bins Neighbor::setup_bins accepts

__all__ = [
    "ContactModel",
    "DragLaw",
    "Axis",
    "Material",
    "Contact",
    "ContactRule",
    "Particle",
    "BoxRegion",
    "CylinderRegion",
    "Pack",
    "PackArrangement",
    "Drag",
    "PlaneWall",
    "StlWall",
    "BeamSurface",
    "ShellSurface",
    "Domain",
    "LiggghtsSpec",
]

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")


class ContactModel(enum.Enum):
    """Normal contact law."""

    HERTZ = "hertz"
    PENALTY = "penalty"


class DragLaw(enum.Enum):
    """Drag law: ``linear`` f = -c v [c in N s/m]; ``quadratic`` f = -c |v| v [c in N s^2/m^2]."""

    LINEAR = "linear"
    QUADRATIC = "quadratic"


class LoadAverage(enum.Enum):
    """What ``contact_force``/``contact_moment`` hold after ``advance(dt)`` of n DEM steps.

    ``impulse`` (default): impulse / dt, summed as velocity Verlet applies it,
    (F_0 / 2 + F_1 + ... + F_n / 2) / n: the structure gets exactly the momentum the particles
    lose in that advance. ``end_of_step``: the mean of the end-of-step loads (F_1 + ... + F_n) / n,
    which with n = 1 is the load at the end of the advance, the value a trapezoidal (Newmark
    gamma = 1/2) structure expects at t_n+1; over a whole contact both give the same impulse.
    """

    IMPULSE = "impulse"
    END_OF_STEP = "end_of_step"


class PackArrangement(enum.Enum):
    """How a pack's spheres are placed (:mod:`~gipsy_liggghts.packing`)."""

    RANDOM = "random"
    LATTICE = "lattice"


class Axis(enum.Enum):
    """A coordinate axis."""

    X = 0
    Y = 1
    Z = 2


# ---------------------------------------------------------------------------------------- checks


def _finite(name: str, value: object) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: given {value!r}, expected a number") from None
    if isinstance(value, bool) or not math.isfinite(v):
        raise ConfigError(f"{name}: given {value!r}, expected a finite number")
    return v


def _positive(name: str, value: object) -> float:
    v = _finite(name, value)
    if v <= 0.0:
        raise ConfigError(f"{name}: given {value!r}, expected a number > 0")
    return v


def _nonneg(name: str, value: object) -> float:
    v = _finite(name, value)
    if v < 0.0:
        raise ConfigError(f"{name}: given {value!r}, expected a number >= 0")
    return v


def _interval(name: str, value: object, lo: float, hi: float, lo_open: bool = False) -> float:
    v = _finite(name, value)
    if v > hi or v < lo or (lo_open and v == lo):
        left = "(" if lo_open else "["
        raise ConfigError(f"{name}: given {value!r}, expected a number in {left}{lo}, {hi}]")
    return v


def _vec3(name: str, value: object) -> tuple[float, float, float]:
    if type(value) in (tuple, list) and len(value) == 3:  # type: ignore[arg-type]
        # the common case, without numpy (a scene may hold 10^5 to 10^6 particles)
        x, y, z = value  # type: ignore[misc]
        if type(x) is float and type(y) is float and type(z) is float and math.isfinite(x + y + z):
            return (x, y, z)
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: given {value!r}, expected 3 numbers [x, y, z]") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name}: given {value!r}, expected 3 finite numbers [x, y, z]")
    return (float(a[0]), float(a[1]), float(a[2]))


def _name(what: str, value: object) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise ConfigError(
            f"{what}: given {value!r}, expected a name of letters, digits and '_' starting with a letter"
        )
    return value


# Characters LIGGGHTS' input parser treats as plain text inside a file-name argument: no blanks
# (word split), '#' (comment), '$' (variable substitution), quotes or '&' (continuation).
_PATH = re.compile(r"^[A-Za-z0-9_./+,=@%:~-]+$")


def _command_path(what: str, value: object) -> Path:
    """A path that will appear inside generated LIGGGHTS commands (the output folder)."""
    path = Path(value).absolute()
    if not _PATH.match(str(path)):
        raise ConfigError(
            f"{what}: given {str(path)!r}, expected a path of letters, digits and ._/+,=@%:~- only "
            "(LIGGGHTS reads its mesh files from this folder and would split or substitute "
            "blanks, '#', '$', quotes or '&')"
        )
    return path


def _int(name: str, value: object, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < lo:
        raise ConfigError(f"{name}: given {value!r}, expected an integer >= {lo}")
    return int(value)


def _frozen_array(name: str, value: object, cols: int, dtype: type) -> np.ndarray:
    try:
        a = np.array(value, dtype=dtype)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: given {type(value).__name__}, expected an (n, {cols}) array") from None
    if a.ndim != 2 or a.shape[1] != cols or a.shape[0] == 0:
        raise ConfigError(f"{name}: given shape {a.shape}, expected (n, {cols}) with n >= 1")
    if dtype is float and not np.all(np.isfinite(a)):
        raise ConfigError(f"{name}: given non-finite values, expected finite numbers")
    a.setflags(write=False)
    return a


def _set(obj: object, **values: object) -> None:
    for k, v in values.items():
        object.__setattr__(obj, k, v)


# ---------------------------------------------------------------------------------------- materials


@dataclass(frozen=True)
class Material:
    """A particle or surface material: young [Pa], poisson [-], density [kg/m^3], restitution, friction."""

    young: float
    poisson: float
    density: float
    restitution: float
    friction: float
    rolling_friction: float | None = None

    def __post_init__(self) -> None:
        _set(
            self,
            young=_positive("young", self.young),
            poisson=_interval("poisson", self.poisson, 0.0, 0.4999),
            density=_positive("density", self.density),
            restitution=_interval("restitution", self.restitution, 0.05, 1.0, lo_open=True),
            friction=_nonneg("friction", self.friction),
        )
        if self.rolling_friction is not None:
            _set(self, rolling_friction=_nonneg("rolling_friction", self.rolling_friction))


@dataclass(frozen=True)
class Contact:
    """A contact law. ``restitution``/``friction`` override the materials' values when given.

    ``cohesion`` [J/m^3]: the cohesion energy density k_c of LIGGGHTS' ``cohesion sjkr`` (Hertz
    only; :mod:`~gipsy_liggghts.cohesion`), 0 for none.
    """

    model: ContactModel = ContactModel.HERTZ
    stiffness: float | None = None
    damping: float | None = None
    restitution: float | None = None
    friction: float | None = None
    tangential_stiffness: float | None = None
    cohesion: float = 0.0

    def __post_init__(self) -> None:
        _set(self, cohesion=_nonneg("cohesion", self.cohesion))
        if isinstance(self.model, str):
            try:
                _set(self, model=ContactModel(self.model))
            except ValueError:
                raise ConfigError(f"model: given {self.model!r}, expected 'hertz' or 'penalty'") from None
        if not isinstance(self.model, ContactModel):
            raise ConfigError(f"model: given {self.model!r}, expected 'hertz' or 'penalty'")
        if self.restitution is not None:
            _set(self, restitution=_interval("restitution", self.restitution, 0.0, 1.0, lo_open=True))
        if self.friction is not None:
            _set(self, friction=_nonneg("friction", self.friction))
        if self.model is ContactModel.HERTZ and self.restitution is not None:
            # LIGGGHTS' Hertz damping law requires 0.05 < e <= 1
            _interval("restitution", self.restitution, 0.05, 1.0, lo_open=True)
        if self.model is not ContactModel.HERTZ and self.cohesion > 0.0:
            raise ConfigError(
                f"cohesion: given {self.cohesion!r} for a {self.model.value} contact, expected 0 (cohesion "
                "sjkr is verified with the Hertz law only)"
            )
        if self.model is ContactModel.HERTZ:
            for key in ("stiffness", "damping", "tangential_stiffness"):
                if getattr(self, key) is not None:
                    raise ConfigError(
                        f"{key}: given {getattr(self, key)!r} for a hertz contact, expected "
                        "none (Hertz takes stiffness and damping from the materials)"
                    )
            return
        if self.stiffness is None:
            raise ConfigError("stiffness: given nothing for a penalty contact, expected kn > 0 [N/m]")
        _set(self, stiffness=_positive("stiffness", self.stiffness))
        if self.damping is not None and self.restitution is not None:
            raise ConfigError(
                f"damping: given damping {self.damping!r} and restitution {self.restitution!r},"
                " expected only one of them"
            )
        if self.damping is not None:
            _set(self, damping=_nonneg("damping", self.damping))
        if self.tangential_stiffness is not None:
            _set(self, tangential_stiffness=_positive("tangential_stiffness", self.tangential_stiffness))


@dataclass(frozen=True)
class ContactRule:
    """The contact law between two named things: particle materials or surfaces (walls, structures)."""

    between: tuple[str, str]
    contact: Contact

    def __post_init__(self) -> None:
        if isinstance(self.between, str) or len(tuple(self.between)) != 2:
            raise ConfigError(f"between: given {self.between!r}, expected two names [A, B]")
        a, b = (_name("between", n) for n in self.between)
        _set(self, between=(a, b))
        if not isinstance(self.contact, Contact):
            raise ConfigError(f"contact: given {self.contact!r}, expected a Contact")


# ---------------------------------------------------------------------------------------- particles


@dataclass(frozen=True)
class Particle:
    """One sphere: material name, radius [m], position [m], velocity [m/s], spin [rad/s]."""

    material: str
    radius: float
    position: tuple[float, float, float]
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    spin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _set(
            self,
            material=_name("material", self.material),
            radius=_positive("radius", self.radius),
            position=_vec3("position", self.position),
            velocity=_vec3("velocity", self.velocity),
            spin=_vec3("spin", self.spin),
        )


def _validate_box(box: object) -> None:
    """Check and normalise the ``lo``/``hi`` corners of a frozen box dataclass."""
    lo, hi = _vec3("lo", box.lo), _vec3("hi", box.hi)
    if not all(h > low for low, h in zip(lo, hi, strict=True)):
        raise ConfigError(f"hi: given lo {list(lo)} and hi {list(hi)}, expected hi > lo in x, y and z")
    _set(box, lo=lo, hi=hi)


@dataclass(frozen=True)
class BoxRegion:
    """An axis-aligned box [lo, hi]."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        _validate_box(self)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the bounding box (lo, hi)."""
        return np.array(self.lo), np.array(self.hi)

    def contains(self, points: np.ndarray, margin: float) -> np.ndarray:
        """Return which points lie inside, at least ``margin`` from the boundary."""
        lo, hi = self.bounds()
        return np.all((points >= lo + margin) & (points <= hi - margin), axis=1)


@dataclass(frozen=True)
class CylinderRegion:
    """A cylinder along ``axis`` through ``center`` (a point on the axis), radius, from ``lo`` to ``hi``."""

    axis: Axis
    center: tuple[float, float, float]
    radius: float
    lo: float
    hi: float

    def __post_init__(self) -> None:
        if isinstance(self.axis, str):
            try:
                _set(self, axis=Axis[self.axis.upper()])
            except KeyError:
                raise ConfigError(f"axis: given {self.axis!r}, expected 'x', 'y' or 'z'") from None
        if not isinstance(self.axis, Axis):
            raise ConfigError(f"axis: given {self.axis!r}, expected 'x', 'y' or 'z'")
        _set(
            self,
            center=_vec3("center", self.center),
            radius=_positive("radius", self.radius),
            lo=_finite("lo", self.lo),
            hi=_finite("hi", self.hi),
        )
        if self.hi <= self.lo:
            raise ConfigError(f"hi: given lo {self.lo} and hi {self.hi}, expected hi > lo")

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the bounding box (lo, hi)."""
        c = np.array(self.center)
        lo, hi = c - self.radius, c + self.radius
        lo[self.axis.value], hi[self.axis.value] = self.lo, self.hi
        return lo, hi

    def contains(self, points: np.ndarray, margin: float) -> np.ndarray:
        """Return which points lie inside, at least ``margin`` from the boundary."""
        a = self.axis.value
        d = points - np.array(self.center)
        d[:, a] = 0.0
        along = points[:, a]
        return (
            (np.linalg.norm(d, axis=1) <= self.radius - margin)
            & (along >= self.lo + margin)
            & (along <= self.hi - margin)
        )


@dataclass(frozen=True)
class Pack:
    """``count`` non-overlapping spheres placed at random (``seed``) inside a region.

    Give either ``radius`` or a discrete size distribution ``radii`` with number ``fractions``
    (summing to 1). Placement (``arrangement``): ``random`` (default), spheres moved at random
    inside the cells of a cubic lattice of spacing 2 r_max (1 + gap) + r_max / 2, or ``lattice``, at
    the sites of a cubic lattice of spacing 2 r_max (1 + gap); ``count`` cells drawn without
    replacement (:mod:`~gipsy_liggghts.packing`). The pack starts at rest unless ``velocity`` is
    given.
    """

    material: str
    count: int
    region: BoxRegion | CylinderRegion
    radius: float | None = None
    radii: tuple[float, ...] | None = None
    fractions: tuple[float, ...] | None = None
    seed: int = 12345
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gap: float = 0.05
    arrangement: PackArrangement = PackArrangement.RANDOM

    def __post_init__(self) -> None:
        try:
            _set(self, arrangement=PackArrangement(self.arrangement))
        except ValueError:
            raise ConfigError(
                f"arrangement: given {self.arrangement!r}, expected 'random' or 'lattice'"
            ) from None
        _set(
            self,
            material=_name("material", self.material),
            count=_int("count", self.count, 1),
            seed=_int("seed", self.seed, 0),
            velocity=_vec3("velocity", self.velocity),
            gap=_nonneg("gap", self.gap),
        )
        if not isinstance(self.region, (BoxRegion, CylinderRegion)):
            raise ConfigError(f"region: given {self.region!r}, expected a box or a cylinder")
        if (self.radius is None) == (self.radii is None):
            raise ConfigError(
                "radius: given "
                + ("both radius and radii" if self.radius is not None else "neither radius nor radii")
                + ", expected exactly one of them"
            )
        if self.radius is not None:
            _set(self, radius=_positive("radius", self.radius), radii=(float(self.radius),), fractions=(1.0,))
            return
        radii = tuple(_positive("radii", r) for r in self.radii)  # type: ignore[union-attr]
        if self.fractions is None or len(self.fractions) != len(radii) or not radii:
            raise ConfigError(
                f"fractions: given {self.fractions!r}, expected one number fraction per radius ({len(radii)})"
            )
        fr = tuple(_nonneg("fractions", f) for f in self.fractions)
        if abs(sum(fr) - 1.0) > 1e-9:
            raise ConfigError(f"fractions: given {list(fr)} (sum {sum(fr):.6g}), expected a sum of 1")
        _set(self, radii=radii, fractions=fr)

    @property
    def radius_max(self) -> float:
        """The largest radius of the pack [m]."""
        return max(self.radii or ())


@dataclass(frozen=True)
class Drag:
    """The paper's f_drag on every particle (see :class:`DragLaw`)."""

    law: DragLaw
    coefficient: float

    def __post_init__(self) -> None:
        if isinstance(self.law, str):
            try:
                _set(self, law=DragLaw(self.law))
            except ValueError:
                raise ConfigError(f"law: given {self.law!r}, expected 'linear' or 'quadratic'") from None
        if not isinstance(self.law, DragLaw):
            raise ConfigError(f"law: given {self.law!r}, expected 'linear' or 'quadratic'")
        _set(self, coefficient=_nonneg("coefficient", self.coefficient))


# ---------------------------------------------------------------------------------------- surfaces


def _motion_specs(w: object, rotate_allowed: bool) -> None:
    """A wall's ``rotate``/``wiggle``: their types, one motion at most, a plane's wiggle along its axis."""
    rot, wig = getattr(w, "rotate", None), getattr(w, "wiggle", None)
    if rot is not None and not isinstance(rot, RotateSpec):
        raise ConfigError(f"rotate: given {rot!r}, expected a RotateSpec")
    if wig is not None and not isinstance(wig, WiggleSpec):
        raise ConfigError(f"wiggle: given {wig!r}, expected a WiggleSpec")
    n = int(any(w.velocity)) + int(rot is not None) + int(wig is not None)
    if n > 1:
        raise ConfigError("given more than one of velocity, rotate, wiggle, expected one motion per wall")
    if rot is not None and not rotate_allowed:
        raise ConfigError("rotate: given a rotating plane, expected an STL wall (a plane spans the domain)")
    if wig is not None and isinstance(getattr(w, "axis", None), Axis):
        a = np.array(wig.amplitude)
        if np.count_nonzero(np.delete(a, w.axis.value)):
            raise ConfigError(f"wiggle: given amplitude {list(a)}, expected one along the plane's axis")


@dataclass(frozen=True)
class PlaneWall:
    """A rigid plane normal to ``axis`` at coordinate ``position``, spanning the domain's cross-section.

    It moves with the constant ``velocity`` [m/s] (rigid translation; the engine refuses an advance
    that would take it out of the domain). Built as a two-triangle mesh.
    """

    name: str
    axis: Axis
    position: float
    material: str
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: a wiggle along the axis (:mod:`.wall_motion`); a plane does not rotate
    wiggle: WiggleSpec | None = None

    def __post_init__(self) -> None:
        if isinstance(self.axis, str):
            try:
                _set(self, axis=Axis[self.axis.upper()])
            except KeyError:
                raise ConfigError(f"axis: given {self.axis!r}, expected 'x', 'y' or 'z'") from None
        if not isinstance(self.axis, Axis):
            raise ConfigError(f"axis: given {self.axis!r}, expected 'x', 'y' or 'z'")
        _set(
            self,
            name=_name("name", self.name),
            position=_finite("position", self.position),
            material=_name("material", self.material),
            velocity=_vec3("velocity", self.velocity),
        )
        _motion_specs(self, rotate_allowed=False)


@dataclass(frozen=True)
class StlWall:
    """A rigid STL surface (ASCII or binary), scaled by ``scale``, moving with ``velocity`` [m/s].

    The file is parsed and checked in Python; LIGGGHTS reads a clean copy written by the engine.
    """

    name: str
    path: Path
    material: str
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0
    #: a belt (:mod:`~gipsy_liggghts.belts`): tangential, on a wall at rest
    belt_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: a rotation or a wiggle instead of ``velocity`` (:mod:`.wall_motion`)
    rotate: RotateSpec | None = None
    wiggle: WiggleSpec | None = None

    def __post_init__(self) -> None:
        _motion_specs(self, rotate_allowed=True)
        p = Path(self.path)
        if not p.is_file():
            raise ConfigError(f"path: given {str(self.path)!r}, expected an existing STL file")
        _set(
            self,
            name=_name("name", self.name),
            path=p,
            material=_name("material", self.material),
            velocity=_vec3("velocity", self.velocity),
            scale=_positive("scale", self.scale),
            belt_velocity=_vec3("belt_velocity", self.belt_velocity),
        )
        if any(self.belt_velocity) and any(self.velocity):
            raise ConfigError(
                f"belt_velocity: given {list(self.belt_velocity)} on a wall moving at "
                f"{list(self.velocity)}, expected a wall at rest (LIGGGHTS' move/mesh resets it)"
            )


@dataclass(frozen=True, eq=False)
class BeamSurface:
    """A beam's contact surface: ``count`` spheres of ``radius`` on the rod axis, set from numpy.

    The spheres are atoms that are not integrated (their positions, velocities and spins are
    written at each exchange) and do not touch each other; coupling points = sphere centres.
    ``positions`` (count, 3) are the initial centres; without them, ``surface_position`` must be
    written before :meth:`LiggghtsEngine.initialize`.
    """

    name: str
    radius: float
    count: int
    material: str
    positions: np.ndarray | None = None

    def __post_init__(self) -> None:
        _set(
            self,
            name=_name("name", self.name),
            radius=_positive("radius", self.radius),
            count=_int("count", self.count, 1),
            material=_name("material", self.material),
        )
        if self.positions is not None:
            pos = _frozen_array("positions", self.positions, 3, float)
            if len(pos) != self.count:
                raise ConfigError(f"positions: given {len(pos)} centres, expected count = {self.count}")
            _set(self, positions=pos)


@dataclass(frozen=True, eq=False)
class ShellSurface:
    """A shell's contact triangulation: nodes (n, 3) [m] and triangles (m, 3) in a fixed global order.

    Coupling points are the nodes. Nodes are moved from numpy at each exchange; the triangles
    (0-based node indices) never change. See :func:`~gipsy_liggghts.shells.split_p2`
    for 6-node triangles. ``one_sided`` (m,), optional: the face of each triangle (0, 1, ...), which
    pushes only the particles that came to that face from the side of its normal (a shell's faces),
    or -1 for a triangle that pushes on both sides (LIGGGHTS' own rule; the default for all).
    """

    name: str
    nodes: np.ndarray
    triangles: np.ndarray
    material: str
    one_sided: np.ndarray | None = None
    #: a belt (:mod:`~gipsy_liggghts.belts`): tangential to every triangle at ``nodes``
    belt_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        nodes = _frozen_array("nodes", self.nodes, 3, float)
        tris = _frozen_array("triangles", self.triangles, 3, np.int64)
        if tris.min() < 0 or tris.max() >= len(nodes):
            raise ConfigError(
                f"triangles: given node indices {tris.min()}..{tris.max()}, expected 0..{len(nodes) - 1}"
            )
        e1 = nodes[tris[:, 1]] - nodes[tris[:, 0]]
        e2 = nodes[tris[:, 2]] - nodes[tris[:, 0]]
        area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
        scale = max(float(np.ptp(nodes, axis=0).max()), 1e-300)
        bad = np.flatnonzero(area <= 1e-12 * scale * scale)
        if bad.size:
            raise ConfigError(
                f"triangles: given degenerate triangle(s) {bad[:5].tolist()} (zero area), "
                "expected triangles of positive area"
            )
        sides = None
        if self.one_sided is not None:
            sides = np.array(self.one_sided, dtype=np.int64).ravel()
            if sides.shape != (len(tris),) or sides.min() < -1 or sides.max() > 7:
                raise ConfigError(
                    f"one_sided: given {sides.shape[0]} values in {sides.min()}..{sides.max()}, "
                    f"expected one face number in -1..7 per triangle ({len(tris)})"
                )
            sides.setflags(write=False)
        _set(
            self,
            name=_name("name", self.name),
            nodes=nodes,
            triangles=tris,
            material=_name("material", self.material),
            one_sided=sides,
            belt_velocity=_vec3("belt_velocity", self.belt_velocity),
        )
        check_tangential(self.belt_velocity, nodes[tris], "belt_velocity", belt_faces(sides, len(tris)))


# ---------------------------------------------------------------------------------------- the run


@dataclass(frozen=True)
class Domain:
    """The DEM box [lo, hi] (fixed boundaries). It must hold every shape the structures can take."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        _validate_box(self)

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Return which points lie at least ``margin`` inside the box."""
        p = np.atleast_2d(points)
        return np.all((p >= np.array(self.lo) + margin) & (p <= np.array(self.hi) - margin), axis=1)


Wall = PlaneWall | StlWall


@dataclass(frozen=True, eq=False)
class LiggghtsSpec:
    """Everything the engine needs. Validated as a whole on construction.

    ``dt`` is the DEM step [s]; ``skin`` the neighbour skin [m] (default: the largest particle
    radius); ``load_average``: see :class:`LoadAverage`; ``interpolate`` (default True) moves
    beam spheres and shell nodes linearly from their previous to their newly written positions
    over the DEM steps of one ``advance``. ``log_every`` [DEM steps]: ``log.liggghts`` gets only
    the runs that reach a multiple of it (the output frames), not one banner per ``advance``
    (0: every run, LIGGGHTS' default).
    ``contacts`` lists laws between two particle materials or a particle material and a surface
    name; pairs not listed use Hertz with the materials' values (restitution and friction: the
    smaller of the two materials').
    """

    domain: Domain
    dt: float
    output_dir: Path
    materials: Mapping[str, Material]
    particles: Sequence[Particle] = ()
    packs: Sequence[Pack] = ()
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    drag: Drag | None = None
    walls: Sequence[Wall] = ()
    beams: Sequence[BeamSurface] = ()
    shells: Sequence[ShellSurface] = ()
    contacts: Sequence[ContactRule] = ()
    skin: float | None = None
    interpolate: bool = True
    processors: tuple[int, int, int] | None = None
    timestep_check: bool = True
    load_average: LoadAverage = LoadAverage.IMPULSE
    log_every: int = 0
    inlets: Sequence = ()  # gipsy_liggghts.inlets.InletSpec
    outlets: Sequence = ()  # gipsy_liggghts.inlets.OutletSpec
    _surfaces: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.domain, Domain):
            raise ConfigError(f"domain: given {self.domain!r}, expected a Domain")
        _set(
            self,
            dt=_positive("dt", self.dt),
            output_dir=_command_path("output_dir", self.output_dir),
            gravity=_vec3("gravity", self.gravity),
            particles=tuple(self.particles),
            packs=tuple(self.packs),
            walls=tuple(self.walls),
            beams=tuple(self.beams),
            shells=tuple(self.shells),
            contacts=tuple(self.contacts),
            inlets=tuple(self.inlets),
            outlets=tuple(self.outlets),
            interpolate=bool(self.interpolate),
            log_every=_int("log_every", self.log_every, 0),
        )
        try:
            _set(self, load_average=LoadAverage(self.load_average))
        except ValueError:
            raise ConfigError(
                f"load_average: given {self.load_average!r}, expected 'impulse' or 'end_of_step'"
            ) from None
        mats = dict(self.materials)
        for k, m in mats.items():
            _name("materials", k)
            if not isinstance(m, Material):
                raise ConfigError(f"materials.{k}: given {m!r}, expected a Material")
        _set(self, materials=mats)
        if self.drag is not None and not isinstance(self.drag, Drag):
            raise ConfigError(f"drag: given {self.drag!r}, expected a Drag")
        if self.processors is not None:
            _set(self, processors=tuple(_int("processors", p, 1) for p in self.processors))
            if len(self.processors) != 3:
                raise ConfigError(f"processors: given {self.processors!r}, expected 3 integers")
        if not self.particles and not self.packs and not self.inlets:
            raise ConfigError(
                "particles: given no particles and no packs, expected at least one (a scene "
                "without particles needs no DEM engine)"
            )
        self._check_references()
        self._check_geometry()
        if self.skin is None:
            _set(self, skin=self.radius_max if self.radius_max > 0 else min(self.extent) * 0.01)
        else:
            _set(self, skin=_positive("skin", self.skin))
        self._check_bins()

    def _check_bins(self) -> None:
        """Refuse a domain for which LIGGGHTS' neighbour binning would abort the process.

        LIGGGHTS' ``Neighbor::setup_bins`` (``neighbor bin``) makes bins of half the neighbour
        cutoff ``c = 2 r_max + skin`` (the largest pair cutoff plus the skin; r_max over the
        particles and the beam spheres) over each rank's part of the domain, extended by the ghost
        cutoff (about c, i.e. 2 bins) and one bin on each side, and ends the whole process
        (``Error::one``: "Too many neighbor bins") when their product exceeds 2^31 - 1. The
        estimate here is that of one rank (the whole domain), the largest any rank can need.
        """
        r_max = max([self.radius_max, *(b.radius for b in self.beams)])
        cut = 2.0 * r_max + float(self.skin)  # type: ignore[arg-type]
        per = [math.floor(e / (0.5 * cut)) + 7 for e in self.extent]
        total = per[0] * per[1] * per[2]
        if total > _MAX_BINS:
            raise ConfigError(
                f"given a domain of {' x '.join(f'{e:.3g}' for e in self.extent)} m for a neighbour "
                f"cutoff of {cut:.3g} m (2 x largest radius {r_max:.3g} m + skin {self.skin:.3g} m), "
                f"expected at most {_MAX_BINS} neighbour bins of {0.5 * cut:.3g} m (LIGGGHTS' limit; this "
                f"needs about {total:.3g}): make the domain smaller, or the particles larger",
                "domain",
            )

    # ------------------------------------------------------------------ cross-checks
    def _check_references(self) -> None:
        def known(where: str, name: str) -> None:
            if name not in self.materials:
                raise ConfigError(
                    f"{where}: given material {name!r}, expected one of {sorted(self.materials)}"
                )

        if not all(type(p) is Particle for p in self.particles):
            i = next(i for i, p in enumerate(self.particles) if not isinstance(p, Particle))
            raise ConfigError(f"particles[{i}]: given {self.particles[i]!r}, expected a Particle")
        if not {p.material for p in self.particles} <= set(self.materials):
            for i, p in enumerate(self.particles):
                known(f"particles[{i}].material", p.material)
        for i, p in enumerate(self.packs):
            if not isinstance(p, Pack):
                raise ConfigError(f"packs[{i}]: given {p!r}, expected a Pack")
            known(f"packs[{i}].material", p.material)
        for i, p in enumerate(self.inlets):
            known(f"inlets[{i}].material", p.material)
        surfaces: dict[str, object] = {}
        for kind, items, cls in (
            ("walls", self.walls, (PlaneWall, StlWall)),
            ("beams", self.beams, BeamSurface),
            ("shells", self.shells, ShellSurface),
        ):
            for i, s in enumerate(items):
                if not isinstance(s, cls):
                    raise ConfigError(f"{kind}[{i}]: given {s!r}, expected a {kind[:-1]} surface")
                known(f"{kind}[{i}].material", s.material)
                if s.name in surfaces or s.name in self.particle_materials:
                    raise ConfigError(
                        f"{kind}[{i}].name: given {s.name!r} twice, expected unique surface names "
                        "(different from the particles' material names)"
                    )
                surfaces[s.name] = s
        self._surfaces.clear()
        self._surfaces.update(surfaces)
        pmats = set(self.particle_materials)
        seen: set[frozenset[str]] = set()
        for i, rule in enumerate(self.contacts):
            if not isinstance(rule, ContactRule):
                raise ConfigError(f"contacts[{i}]: given {rule!r}, expected a ContactRule")
            a, b = rule.between
            if a not in pmats and b not in pmats:
                raise ConfigError(
                    f"contacts[{i}].between: given {[a, b]}, expected at least one particle material "
                    f"(particles use {sorted(pmats)})"
                )
            other = b if a in pmats else a
            if other not in pmats and other not in surfaces:
                raise ConfigError(
                    f"contacts[{i}].between: given {other!r}, expected a particle material "
                    f"{sorted(pmats)} or a surface {sorted(surfaces)}"
                )
            key = frozenset((a, b))
            if key in seen:
                raise ConfigError(f"contacts[{i}].between: given {[a, b]} twice, expected each pair once")
            seen.add(key)
        # LIGGGHTS 3.8 has one pair style: particle-particle and particle-beam laws must agree.
        models = {}
        n_particles = len(self.particles) + sum(p.count for p in (*self.packs, *self.inlets))
        for i in pmats:
            for j in pmats:
                if n_particles > 1:
                    models[f"{i}-{j}"] = self.contact_for(i, j).model
            for beam in self.beams:
                models[f"{i}-{beam.name}"] = self.contact_for(i, beam.name).model
        self._check_models(models)

    def _check_models(self, models: dict) -> None:
        """LIGGGHTS 3.8: one pair style; one mesh wall fix; one law per primitive plane."""
        if len(set(models.values())) > 1:
            detail = ", ".join(f"{k}: {v.value}" for k, v in sorted(models.items()))
            raise ConfigError(
                f"contacts: given {detail}, expected one contact model for all particle-particle "
                "and particle-beam pairs (LIGGGHTS has a single pair style; beam spheres are atoms)"
            )
        pmats = self.particle_materials
        meshes = [
            s for s in (*self.walls, *self.shells) if not (isinstance(s, PlaneWall) and not moves(s))
        ]
        mesh_models = {f"{p}-{s.name}": self.contact_for(p, s.name).model for p in pmats for s in meshes}
        if len(set(mesh_models.values())) > 1:
            detail = ", ".join(f"{k}: {v.value}" for k, v in sorted(mesh_models.items()))
            raise ConfigError(
                f"contacts: given {detail}, expected one contact model for all mesh surfaces (moving "
                "planes, STL walls, shells): LIGGGHTS 3.8 allows a single mesh wall fix; fixed planes may "
                "differ"
            )
        for w in self.walls:
            if isinstance(w, PlaneWall) and not moves(w):
                wm = {self.contact_for(p, w.name).model for p in pmats}
                if len(wm) > 1:
                    raise ConfigError(
                        f"contacts: given several contact models for plane {w.name!r}, expected one "
                        "(one LIGGGHTS wall fix per plane)"
                    )

    def _check_geometry(self) -> None:
        x, r = self.singles["position"], self.singles["radius"]
        lo, hi = np.array(self.domain.lo), np.array(self.domain.hi)
        out = np.flatnonzero(~np.all((x >= lo + r[:, None]) & (x <= hi - r[:, None]), axis=1))
        if out.size:
            i = int(out[0])
            p = self.particles[i]
            raise ConfigError(
                f"particles[{i}].position: given {list(p.position)} with radius {p.radius}, "
                f"expected a sphere inside the domain {list(self.domain.lo)}..{list(self.domain.hi)}"
            )
        for i, pk in enumerate(self.packs):
            lo, hi = pk.region.bounds()
            if not (self.domain.contains(lo)[0] and self.domain.contains(hi)[0]):
                raise ConfigError(
                    f"packs[{i}].region: given bounds {lo.tolist()}..{hi.tolist()}, "
                    f"expected a region inside the domain {list(self.domain.lo)}..{list(self.domain.hi)}"
                )
        for i, w in enumerate(self.walls):
            if isinstance(w, PlaneWall):
                a = w.axis.value
                if not self.domain.lo[a] < w.position < self.domain.hi[a]:
                    raise ConfigError(
                        f"walls[{i}].position: given {w.position}, expected a value strictly between "
                        f"{self.domain.lo[a]} and {self.domain.hi[a]} (the domain along {w.axis.name})"
                    )
        for i, s in enumerate(self.shells):
            out = ~self.domain.contains(s.nodes)
            if out.any():
                k = int(np.flatnonzero(out)[0])
                raise ConfigError(
                    f"shells[{i}].nodes: given node {k} at {s.nodes[k].tolist()}, expected all nodes "
                    f"inside the domain {list(self.domain.lo)}..{list(self.domain.hi)}"
                )

    # ------------------------------------------------------------------ queries
    @property
    def extent(self) -> tuple[float, float, float]:
        """Edge lengths of the domain [m]."""
        return tuple(h - lo for lo, h in zip(self.domain.lo, self.domain.hi, strict=True))  # type: ignore[return-value]

    @functools.cached_property
    def singles(self) -> dict[str, np.ndarray]:
        """The single particles as read-only arrays, built once.

        ``position``, ``velocity``, ``spin`` (n, 3), ``radius`` (n,) and ``material`` (n,) (the
        index in :attr:`particle_materials`).
        """
        ps = self.particles
        index = {m: k for k, m in enumerate(self.particle_materials)}
        out = {
            "position": np.array([p.position for p in ps], dtype=float).reshape(-1, 3),
            "velocity": np.array([p.velocity for p in ps], dtype=float).reshape(-1, 3),
            "spin": np.array([p.spin for p in ps], dtype=float).reshape(-1, 3),
            "radius": np.array([p.radius for p in ps], dtype=float),
            "material": np.array([index[p.material] for p in ps], dtype=np.int64),
        }
        for a in out.values():
            a.setflags(write=False)
        return out

    @functools.cached_property
    def particle_materials(self) -> tuple[str, ...]:
        """The materials used by particles, in first-use order (each becomes one atom type)."""
        seen = dict.fromkeys(p.material for p in self.particles)
        seen.update(dict.fromkeys(p.material for p in self.packs))
        seen.update(dict.fromkeys(p.material for p in self.inlets))
        return tuple(seen)

    @property
    def surfaces(self) -> dict[str, PlaneWall | StlWall | BeamSurface | ShellSurface]:
        """All surfaces by name (walls, beams, shells)."""
        return dict(self._surfaces)

    @property
    def radius_max(self) -> float:
        """The largest particle radius [m] (0 without particles)."""
        radii = [pk.radius_max for pk in (*self.packs, *self.inlets)]
        if self.particles:
            radii.append(float(self.singles["radius"].max()))
        return max(radii, default=0.0)

    def contact_for(self, a: str, b: str) -> Contact:
        """The contact law between a particle material ``a`` and a particle material or surface ``b``."""
        for rule in self.contacts:
            if frozenset(rule.between) == frozenset((a, b)):
                return rule.contact
        return Contact(ContactModel.HERTZ)

    def material_of(self, name: str) -> Material:
        """The material of a surface name or of a particle material name."""
        if name in self._surfaces:
            return self.materials[self._surfaces[name].material]  # type: ignore[attr-defined]
        return self.materials[name]
