# SPDX-License-Identifier: GPL-3.0-or-later
"""The plain, validated description of a beam (what the scene's ``structures: - kind: beam`` maps to).

Every class is a frozen dataclass that checks its values at construction and raises
:class:`gipsy_cosim.errors.ConfigError` ("given X, expected Y", with the path inside the spec).
Names follow the scene format (issue 6): ``geometry: {start, end}`` or ``{polyline}``,
``section: {shape: circle, radius}`` or ``{shape: rectangle, width, height}``,
``elements: {count, nodes: 2|3}``, ``material: {young, poisson, density}``, ``damping``,
``integrator``, ``supports: [{at: start|end, fix: ...}]``, ``loads: [{at, force, moment, ramp}]``.
SI units throughout.

:class:`SectionSpec.properties` gives the section's stiffnesses: ``EA``, ``GA2 = GA3 = k G A`` with
Cowper's shear coefficient (circle ``6(1+nu)/(7+6nu)``, rectangle ``10(1+nu)/(12+11nu)``), ``GJ``
(circle: polar ``pi r^4/2``; rectangle: the series approximation
``a b^3 (1/3 - 0.21 (b/a)(1 - b^4/(12 a^4)))``, a >= b, within 0.5 % of Saint-Venant's value), ``EI2``,
``EI3`` (about the section axes e2, e3; the rectangle's ``width`` lies along e2) and the inertias
per length ``rhoA``, ``rhoI = rho (I2, I3)``, ``rhoIp = rho (I2 + I3)``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.prescribed import check_motion

__all__ = [
    "GeometrySpec",
    "SectionSpec",
    "SectionProperties",
    "ElementsSpec",
    "MaterialSpec",
    "DampingSpec",
    "IntegratorSpec",
    "SupportSpec",
    "LoadSpec",
    "BeamSpec",
    "DOF_NAMES",
]

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")


def _finite(value, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"given {value!r}, expected a finite number", path)
    return float(value)


def _positive(value, path: str) -> float:
    v = _finite(value, path)
    if v <= 0:
        raise ConfigError(f"given {value!r}, expected a number > 0", path)
    return v


def _vec3(value, path: str) -> tuple[float, float, float]:
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != 3:
        raise ConfigError(f"given {value!r}, expected a list of 3 numbers", path)
    return tuple(_finite(v, f"{path}[{i}]") for i, v in enumerate(value))  # type: ignore[return-value]


def _ramp(value, path: str) -> float | None:
    if value is None:
        return None
    return _positive(value, path)


@dataclass(frozen=True)
class GeometrySpec:
    """A straight axis (``start``, ``end``) or a ``polyline`` of at least 2 distinct points [m].

    ``orientation`` (optional) is a vector not parallel to any segment: the section axis e2 is its
    component normal to the axis. By default, per element, z (or x for elements within about
    25 degrees of z).
    """

    start: tuple[float, float, float] | None = None
    end: tuple[float, float, float] | None = None
    polyline: tuple[tuple[float, float, float], ...] | None = None
    orientation: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        p = "geometry"
        if self.polyline is not None:
            if self.start is not None or self.end is not None:
                raise ConfigError("given both polyline and start/end, expected one of them", p)
            if (
                isinstance(self.polyline, str)
                or not isinstance(self.polyline, Sequence)
                or len(self.polyline) < 2
            ):
                raise ConfigError(f"given {self.polyline!r}, expected a list of >= 2 points", f"{p}.polyline")
            pts = tuple(_vec3(q, f"{p}.polyline[{i}]") for i, q in enumerate(self.polyline))
        else:
            if self.start is None or self.end is None:
                raise ConfigError("given no polyline and no start/end, expected start and end", p)
            pts = (_vec3(self.start, f"{p}.start"), _vec3(self.end, f"{p}.end"))
        seg = np.diff(np.array(pts), axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        if np.any(lengths <= 1e-12 * max(1.0, float(np.abs(pts).max()))):
            i = int(np.argmin(lengths))
            raise ConfigError(f"given segment {i} of zero length, expected distinct points", p)
        object.__setattr__(self, "polyline", pts)
        object.__setattr__(self, "start", pts[0])
        object.__setattr__(self, "end", pts[-1])
        if self.orientation is not None:
            o = np.array(_vec3(self.orientation, f"{p}.orientation"))
            t = seg / lengths[:, None]
            if np.linalg.norm(o) == 0 or np.any(
                np.linalg.norm(np.cross(t, o), axis=1) < 1e-6 * np.linalg.norm(o)
            ):
                raise ConfigError(
                    f"given orientation {self.orientation!r}, expected a vector not parallel to any segment",
                    f"{p}.orientation",
                )
            object.__setattr__(self, "orientation", tuple(float(x) for x in o))

    @property
    def points(self) -> np.ndarray:
        """The polyline's points, (m, 3)."""
        return np.array(self.polyline, dtype=float)

    @property
    def length(self) -> float:
        """The axis length [m]."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())


@dataclass(frozen=True)
class SectionProperties:
    """Section stiffnesses and inertias per unit length (see the module docstring)."""

    EA: float
    GA2: float
    GA3: float
    GJ: float
    EI2: float
    EI3: float
    rhoA: float
    rhoI2: float
    rhoI3: float
    area: float


@dataclass(frozen=True)
class SectionSpec:
    """``shape: circle`` with ``radius``, or ``shape: rectangle`` with ``width`` (along e2), ``height``."""

    shape: Literal["circle", "rectangle"] = "circle"
    radius: float | None = None
    width: float | None = None
    height: float | None = None
    shear_coefficient: float | None = None

    def __post_init__(self) -> None:
        p = "section"
        if self.shape == "circle":
            _positive(self.radius, f"{p}.radius")
            if self.width is not None or self.height is not None:
                raise ConfigError("given width/height for a circle, expected only radius", p)
        elif self.shape == "rectangle":
            _positive(self.width, f"{p}.width")
            _positive(self.height, f"{p}.height")
            if self.radius is not None:
                raise ConfigError("given radius for a rectangle, expected width and height", p)
        else:
            raise ConfigError(f"given shape {self.shape!r}, expected circle or rectangle", f"{p}.shape")
        if self.shear_coefficient is not None:
            _positive(self.shear_coefficient, f"{p}.shear_coefficient")

    def properties(self, E: float, nu: float, rho: float) -> SectionProperties:
        """Stiffnesses from E, nu and inertias from rho (see the module docstring)."""
        G = E / (2 * (1 + nu))
        if self.shape == "circle":
            r = float(self.radius)  # type: ignore[arg-type]
            A = math.pi * r * r
            I2 = I3 = math.pi * r**4 / 4
            J = 2 * I2
            k = 6 * (1 + nu) / (7 + 6 * nu)
        else:
            b, h = float(self.width), float(self.height)  # type: ignore[arg-type]
            A = b * h
            I2, I3 = b * h**3 / 12, h * b**3 / 12
            a, c = max(b, h), min(b, h)
            J = a * c**3 * (1 / 3 - 0.21 * (c / a) * (1 - c**4 / (12 * a**4)))
            k = 10 * (1 + nu) / (12 + 11 * nu)
        if self.shear_coefficient is not None:
            k = float(self.shear_coefficient)
        return SectionProperties(
            EA=E * A,
            GA2=k * G * A,
            GA3=k * G * A,
            GJ=G * J,
            EI2=E * I2,
            EI3=E * I3,
            rhoA=rho * A,
            rhoI2=rho * I2,
            rhoI3=rho * I3,
            area=A,
        )


@dataclass(frozen=True)
class ElementsSpec:
    """``count`` elements of ``nodes`` = 2 (linear) or 3 (quadratic) nodes."""

    count: int = 10
    nodes: Literal[2, 3] = 3

    def __post_init__(self) -> None:
        if isinstance(self.count, bool) or not isinstance(self.count, numbers.Integral) or self.count < 1:
            raise ConfigError(f"given {self.count!r}, expected an integer >= 1", "elements.count")
        if isinstance(self.nodes, bool) or self.nodes not in (2, 3):
            raise ConfigError(f"given {self.nodes!r}, expected 2 or 3", "elements.nodes")
        object.__setattr__(self, "count", int(self.count))
        object.__setattr__(self, "nodes", int(self.nodes))


@dataclass(frozen=True)
class MaterialSpec:
    """Isotropic elastic material: ``young`` [Pa], ``poisson`` [-], ``density`` [kg/m^3]."""

    young: float
    poisson: float
    density: float

    def __post_init__(self) -> None:
        _positive(self.young, "material.young")
        nu = _finite(self.poisson, "material.poisson")
        if not -1 < nu < 0.5:
            raise ConfigError(f"given {nu!r}, expected -1 < poisson < 0.5", "material.poisson")
        _positive(self.density, "material.density")


@dataclass(frozen=True)
class DampingSpec:
    """Rayleigh damping ``alpha M + beta K`` (``alpha`` [1/s], ``beta`` [s])."""

    alpha: float = 0.0
    beta: float = 0.0

    def __post_init__(self) -> None:
        for n in ("alpha", "beta"):
            if _finite(getattr(self, n), f"damping.{n}") < 0:
                raise ConfigError(f"given {getattr(self, n)!r}, expected a number >= 0", f"damping.{n}")


@dataclass(frozen=True)
class IntegratorSpec:
    """How a beam is integrated in time.

    ``kind``: newmark (``beta``, ``gamma``), generalized_alpha (``rho_inf``) or static (load
    stepping, the scene time being the load parameter); ``solver``: newton, modified or linear
    (the linear model always uses linear); ``tolerance`` for Newton (increment and energy).
    """

    kind: Literal["newmark", "generalized_alpha", "static"] = "newmark"
    beta: float = 0.25
    gamma: float = 0.5
    rho_inf: float = 0.9
    solver: Literal["newton", "modified", "linear"] = "newton"
    tolerance: float = 1e-8
    max_iterations: int = 30
    #: static only: load control (:class:`~.load_control.LoadControlSpec`); None: fixed steps
    control: object = None

    def __post_init__(self) -> None:
        p = "integrator"
        if self.kind not in ("newmark", "generalized_alpha", "static"):
            raise ConfigError(
                f"given {self.kind!r}, expected newmark, generalized_alpha or static", f"{p}.kind"
            )
        if self.solver not in ("newton", "modified", "linear"):
            raise ConfigError(f"given {self.solver!r}, expected newton, modified or linear", f"{p}.solver")
        b, g, r = (_finite(getattr(self, n), f"{p}.{n}") for n in ("beta", "gamma", "rho_inf"))
        if not 0 < b <= 1:
            raise ConfigError(f"given {b!r}, expected 0 < beta <= 1", f"{p}.beta")
        if not 0 < g <= 1.5:
            raise ConfigError(f"given {g!r}, expected 0 < gamma <= 1.5", f"{p}.gamma")
        if not 0 <= r <= 1:
            raise ConfigError(f"given {r!r}, expected 0 <= rho_inf <= 1", f"{p}.rho_inf")
        _positive(self.tolerance, f"{p}.tolerance")
        if (
            isinstance(self.max_iterations, bool)
            or not isinstance(self.max_iterations, int)
            or self.max_iterations < 1
        ):
            raise ConfigError(
                f"given {self.max_iterations!r}, expected an integer >= 1", f"{p}.max_iterations"
            )


@dataclass(frozen=True)
class SupportSpec:
    """A support (clamp, pin, prescribed motion) at one end of the axis.

    At ``at`` (start|end): ``fix`` all | translations | rotations | a list of dof names
    (ux uy uz rx ry rz). Fixed dofs follow ``displacement`` [m] / ``rotation`` [rad, a rotation
    vector about a fixed axis], times a ramp ``min(t/ramp, 1)`` if ``ramp`` is given (prescribed
    motion); both default to zero (a clamp or a pin). ``motion``: ``(dof name, time function)``
    pairs (:class:`~.prescribed.TimeFunction`) of fixed dofs that follow the function instead
    (:mod:`.prescribed`); their ``displacement``/``rotation`` entries must be zero.
    """

    at: Literal["start", "end"] = "start"
    fix: str | tuple[str, ...] = "all"
    displacement: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ramp: float | None = None
    motion: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        p = "supports"
        if self.at not in ("start", "end"):
            raise ConfigError(f"given {self.at!r}, expected start or end", f"{p}.at")
        named = {"all": DOF_NAMES, "translations": DOF_NAMES[:3], "rotations": DOF_NAMES[3:]}
        if isinstance(self.fix, str):
            if self.fix not in named:
                raise ConfigError(
                    f"given {self.fix!r}, expected all, translations, rotations or a list of "
                    f"{', '.join(DOF_NAMES)}",
                    f"{p}.fix",
                )
            dofs = named[self.fix]
        else:
            dofs = tuple(self.fix)
            bad = [d for d in dofs if d not in DOF_NAMES]
            if bad or not dofs:
                raise ConfigError(
                    f"given {self.fix!r}, expected dof names among {', '.join(DOF_NAMES)}", f"{p}.fix"
                )
        object.__setattr__(self, "fix", tuple(dict.fromkeys(dofs)))
        object.__setattr__(self, "displacement", _vec3(self.displacement, f"{p}.displacement"))
        object.__setattr__(self, "rotation", _vec3(self.rotation, f"{p}.rotation"))
        object.__setattr__(self, "ramp", _ramp(self.ramp, f"{p}.ramp"))
        moving = check_motion(self.motion, self.fix, self.displacement + self.rotation, p)
        object.__setattr__(self, "motion", moving)

    @property
    def dof_indices(self) -> tuple[int, ...]:
        """Indices (0..5) of the fixed dofs."""
        return tuple(DOF_NAMES.index(d) for d in self.fix)


@dataclass(frozen=True)
class LoadSpec:
    """A point or distributed load.

    A point ``force`` [N] / ``moment`` [N m] at ``at`` (start|end), or a ``distributed``
    force per length [N/m] along the whole axis (``at`` omitted); times ``min(t/ramp, 1)`` if
    ``ramp`` is given. Point moments act as spatial (fixed-axis) moments.
    """

    at: Literal["start", "end"] | None = "end"
    force: tuple[float, float, float] | None = None
    moment: tuple[float, float, float] | None = None
    distributed: tuple[float, float, float] | None = None
    ramp: float | None = None

    def __post_init__(self) -> None:
        p = "loads"
        if self.distributed is not None:
            if self.force is not None or self.moment is not None:
                raise ConfigError("given distributed with force/moment, expected separate loads", p)
            object.__setattr__(self, "distributed", _vec3(self.distributed, f"{p}.distributed"))
            object.__setattr__(self, "at", None)
        else:
            if self.at not in ("start", "end"):
                raise ConfigError(f"given {self.at!r}, expected start or end", f"{p}.at")
            if self.force is None and self.moment is None:
                raise ConfigError("given no force, moment or distributed, expected one of them", p)
            if self.force is not None:
                object.__setattr__(self, "force", _vec3(self.force, f"{p}.force"))
            if self.moment is not None:
                object.__setattr__(self, "moment", _vec3(self.moment, f"{p}.moment"))
        object.__setattr__(self, "ramp", _ramp(self.ramp, f"{p}.ramp"))


def ramp_factor(ramp: float | None, t: float) -> float:
    """``min(t/ramp, 1)`` (1 without a ramp)."""
    return 1.0 if ramp is None else min(max(t, 0.0) / ramp, 1.0)


@dataclass(frozen=True)
class BeamSpec:
    """A whole beam: ``model`` nonlinear (Simo-Reissner), linear (small displacements) or auto.

    ``auto`` runs the linear model until the largest nodal rotation passes ``switch_rotation``
    [rad], then the nonlinear one (:class:`~.beam_auto.AutoBeamStructure`); a
    :class:`~.beam_model.BeamModel` built from an ``auto`` spec is the linear model.

    ``gravity`` [m/s^2] acts on the beam's mass. ``coupling_points`` are arc-length parameters
    [m] in [0, L] of the contact-sphere centres (default: the FE nodes, in axis order).
    """

    name: str
    geometry: GeometrySpec
    section: SectionSpec
    material: MaterialSpec
    elements: ElementsSpec = field(default_factory=ElementsSpec)
    model: Literal["nonlinear", "linear", "auto"] = "nonlinear"
    damping: DampingSpec = field(default_factory=DampingSpec)
    integrator: IntegratorSpec = field(default_factory=IntegratorSpec)
    supports: tuple[SupportSpec, ...] = ()
    loads: tuple[LoadSpec, ...] = ()
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    coupling_points: tuple[float, ...] | None = None
    switch_rotation: float = 0.1

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ConfigError(f"given {self.name!r}, expected a name of letters, digits and _", "name")
        for n, cls in (
            ("geometry", GeometrySpec),
            ("section", SectionSpec),
            ("material", MaterialSpec),
            ("elements", ElementsSpec),
            ("damping", DampingSpec),
            ("integrator", IntegratorSpec),
        ):
            if not isinstance(getattr(self, n), cls):
                raise ConfigError(f"given {type(getattr(self, n)).__name__}, expected {cls.__name__}", n)
        if self.model not in ("nonlinear", "linear", "auto"):
            raise ConfigError(f"given {self.model!r}, expected nonlinear, linear or auto", "model")
        if not 0 < _positive(self.switch_rotation, "switch_rotation") <= np.pi:
            raise ConfigError(
                f"given {self.switch_rotation!r}, expected 0 < switch_rotation <= pi", "switch_rotation"
            )
        object.__setattr__(self, "supports", tuple(self.supports))
        object.__setattr__(self, "loads", tuple(self.loads))
        for i, s in enumerate(self.supports):
            if not isinstance(s, SupportSpec):
                raise ConfigError(f"given {s!r}, expected a SupportSpec", f"supports[{i}]")
        for i, ld in enumerate(self.loads):
            if not isinstance(ld, LoadSpec):
                raise ConfigError(f"given {ld!r}, expected a LoadSpec", f"loads[{i}]")
        object.__setattr__(self, "gravity", _vec3(self.gravity, "gravity"))
        if self.coupling_points is not None:
            L = self.geometry.length
            s = np.array([_finite(v, f"coupling_points[{i}]") for i, v in enumerate(self.coupling_points)])
            if s.size == 0 or np.any(s < -1e-12 * L) or np.any(s > L * (1 + 1e-12)):
                raise ConfigError(
                    f"given {list(self.coupling_points)!r}, expected arc lengths in [0, {L:g}]",
                    "coupling_points",
                )
            object.__setattr__(self, "coupling_points", tuple(float(v) for v in np.clip(s, 0, L)))
