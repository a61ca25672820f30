# SPDX-License-Identifier: GPL-3.0-or-later
"""The shell's settings as plain, validated, frozen Python values.

The names follow the scene YAML (``structures: [{kind: shell, ...}]``): ``mesh`` (a file) or
``geometry`` (generated), ``thickness``, ``material: {young, poisson, density}``,
``damping: {mass, stiffness}``, ``integrator: {scheme, beta, gamma, rho_inf}``,
``newton: {tolerance, max_iterations, modified}``, ``supports: [{box | group, fix}]``,
``loads: [{box | group, force, moment, pressure, traction, ramp: {until}}]``,
``model: nonlinear | linear | auto`` (:mod:`.shell_auto`).
Every check raises :class:`~gipsy_cosim.errors.ConfigError` saying what was given and expected,
before any engine object is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.prescribed import check_motion

__all__ = [
    "ShellMaterial",
    "ShellDamping",
    "ShellIntegrator",
    "ShellNewton",
    "ShellSupport",
    "ShellLoad",
    "ShellGeometry",
    "ShellSpec",
    "DOF_NAMES",
    "LOCKING",
]

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
#: treatments of shear and membrane locking (:func:`.shell_forms.shell_forms`)
LOCKING = ("psri", "mitc", "reduced", "full")
_GEOMETRIES = {
    "rectangle": ("origin", "u", "v", "divisions"),
    "plate": ("length", "width", "divisions"),
    "cylinder": ("radius", "length", "angle", "divisions"),
    "hemisphere": ("radius", "hole", "divisions"),
    "chute": ("length", "width", "wall", "divisions"),
}


def _num(name: str, v: Any, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ConfigError(f"given {name}={v!r}, expected a finite number")
    if positive and v <= 0:
        raise ConfigError(f"given {name}={v!r}, expected a number > 0")
    if nonneg and v < 0:
        raise ConfigError(f"given {name}={v!r}, expected a number >= 0")
    return float(v)


def _vec3(name: str, v: Any) -> tuple[float, float, float]:
    try:
        vals = tuple(v)
    except TypeError:
        vals = ()
    if len(vals) != 3:
        raise ConfigError(f"given {name}={v!r}, expected three numbers [x, y, z]")
    return tuple(_num(f"{name}[{i}]", x) for i, x in enumerate(vals))  # type: ignore[return-value]


@dataclass(frozen=True)
class ShellMaterial:
    """Isotropic linear elasticity: Young's modulus [Pa], Poisson's ratio, density [kg/m^3]."""

    young: float
    poisson: float
    density: float

    def __post_init__(self) -> None:
        _num("material.young", self.young, positive=True)
        _num("material.density", self.density, positive=True)
        p = _num("material.poisson", self.poisson)
        if not (0.0 <= p < 0.5):
            raise ConfigError(f"given material.poisson={p!r}, expected 0 <= poisson < 0.5")


@dataclass(frozen=True)
class ShellDamping:
    """Rayleigh damping ``C = mass M + stiffness K`` [1/s, s]."""

    mass: float = 0.0
    stiffness: float = 0.0

    def __post_init__(self) -> None:
        _num("damping.mass", self.mass, nonneg=True)
        _num("damping.stiffness", self.stiffness, nonneg=True)


@dataclass(frozen=True)
class ShellIntegrator:
    """``scheme``: newmark, generalized_alpha or quasi_static (load stepping, no inertia)."""

    scheme: str = "newmark"
    beta: float = 0.25
    gamma: float = 0.5
    rho_inf: float = 1.0
    #: quasi_static only: load control (:class:`~.load_control.LoadControlSpec`); None: fixed steps
    control: Any = None

    def __post_init__(self) -> None:
        if self.scheme not in ("newmark", "generalized_alpha", "quasi_static"):
            raise ConfigError(
                f"given integrator.scheme={self.scheme!r}, "
                "expected newmark, generalized_alpha or quasi_static"
            )
        b, g, r = (_num(f"integrator.{k}", getattr(self, k)) for k in ("beta", "gamma", "rho_inf"))
        if not (0 < b <= 0.5):
            raise ConfigError(f"given integrator.beta={b!r}, expected 0 < beta <= 0.5")
        if not (0.5 <= g <= 1.0):
            raise ConfigError(f"given integrator.gamma={g!r}, expected 0.5 <= gamma <= 1")
        if not (0.0 <= r <= 1.0):
            raise ConfigError(f"given integrator.rho_inf={r!r}, expected 0 <= rho_inf <= 1")


@dataclass(frozen=True)
class ShellNewton:
    """Newton settings: tolerance on the increment and energy norms, iterations, modified Newton."""

    tolerance: float = 1e-8
    max_iterations: int = 25
    modified: bool = False

    def __post_init__(self) -> None:
        _num("newton.tolerance", self.tolerance, positive=True)
        if (
            isinstance(self.max_iterations, bool)
            or not isinstance(self.max_iterations, int)
            or self.max_iterations < 1
        ):
            raise ConfigError(
                f"given newton.max_iterations={self.max_iterations!r}, expected an integer >= 1"
            )
        if not isinstance(self.modified, bool):
            raise ConfigError(f"given newton.modified={self.modified!r}, expected true or false")


def _check_place(kind: str, box, group) -> None:
    if (box is None) == (group is None):
        raise ConfigError(
            f"given a {kind} with {'both' if box is not None else 'neither'} box and group, "
            "expected exactly one of box, group"
        )
    if box is not None:
        try:
            lo, hi = box
        except (TypeError, ValueError):
            raise ConfigError(f"given box={box!r}, expected [[x0, y0, z0], [x1, y1, z1]]") from None
        lo, hi = _vec3("box[0]", lo), _vec3("box[1]", hi)
        if any(a > b for a, b in zip(lo, hi, strict=True)):
            raise ConfigError(f"given box={box!r}, expected its first corner <= its second corner")
    elif not isinstance(group, str) or not group:
        raise ConfigError(f"given group={group!r}, expected the name of a mesh group")


@dataclass(frozen=True)
class ShellSupport:
    """Fix ``all``, ``translations``, ``rotations`` or a list of dofs (ux uy uz rx ry rz) at a place.

    ``motion``: ``(dof name, time function)`` pairs of fixed dofs that follow the function instead
    of staying at zero (:mod:`.prescribed`).
    """

    box: tuple | None = None
    group: str | None = None
    fix: str | tuple[str, ...] = "all"
    motion: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        _check_place("support", self.box, self.group)
        names = tuple(DOF_NAMES[k] for k in self.dofs())
        object.__setattr__(self, "motion", check_motion(self.motion, names, (0.0,) * 6, "support"))

    def dofs(self) -> tuple[int, ...]:
        """Indices (0..5) of the fixed components of (u, theta)."""
        if self.fix == "all":
            return (0, 1, 2, 3, 4, 5)
        if self.fix == "translations":
            return (0, 1, 2)
        if self.fix == "rotations":
            return (3, 4, 5)
        if isinstance(self.fix, str):
            raise ConfigError(
                f"given fix={self.fix!r}, expected all, translations, rotations or a list of dofs"
            )
        bad = [d for d in self.fix if d not in DOF_NAMES]
        if bad or not self.fix:
            raise ConfigError(f"given fix={list(self.fix)!r}, expected dofs among {', '.join(DOF_NAMES)}")
        return tuple(sorted({DOF_NAMES.index(d) for d in self.fix}))


@dataclass(frozen=True)
class ShellLoad:
    """A load at a place.

    ``force`` [N] / ``moment`` [N m] is the total on the place: a uniform line load along the
    boundary edges inside the place, or shared equally by its nodes if it holds no boundary edge.
    ``pressure`` [Pa] acts on the cells of the place along the normal of the mesh's orientation
    (a follower load in the nonlinear model). ``traction`` [Pa] is a force per unit reference area
    in a fixed direction on the cells of the place (the whole shell when the place is omitted).
    ``ramp_until`` [s]: linear ramp from t = 0.
    """

    box: tuple | None = None
    group: str | None = None
    force: tuple[float, float, float] | None = None
    moment: tuple[float, float, float] | None = None
    pressure: float | None = None
    ramp_until: float | None = None
    traction: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        only_traction = self.force is None and self.moment is None and self.pressure is None
        if not (only_traction and self.box is None and self.group is None):
            _check_place("load", self.box, self.group)
        if only_traction and self.traction is None:
            raise ConfigError(
                "given a load with no force, moment, pressure or traction, expected at least one"
            )
        if self.traction is not None:
            _vec3("traction", self.traction)
        if self.force is not None:
            _vec3("force", self.force)
        if self.moment is not None:
            _vec3("moment", self.moment)
        if self.pressure is not None:
            _num("pressure", self.pressure)
        if self.ramp_until is not None:
            _num("ramp.until", self.ramp_until, positive=True)

    def factor(self, t: float) -> float:
        """The ramp factor at time ``t``."""
        if self.ramp_until is None:
            return 1.0
        return min(max(t / self.ramp_until, 0.0), 1.0)


@dataclass(frozen=True)
class ShellGeometry:
    """A generated surface: ``kind`` and its parameters (see :mod:`.shell_mesh`).

    rectangle: origin, u, v (edge vectors), divisions (nx, ny); plate: length, width, divisions;
    cylinder: radius, length, angle [deg], divisions; hemisphere: radius, hole [deg], divisions (n);
    chute: length, width, wall, divisions (nx, n per profile segment).
    """

    kind: str
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in _GEOMETRIES:
            raise ConfigError(f"given geometry kind {self.kind!r}, expected one of {', '.join(_GEOMETRIES)}")
        need = _GEOMETRIES[self.kind]
        missing = [k for k in need if k not in self.params]
        extra = [k for k in self.params if k not in need]
        if missing or extra:
            raise ConfigError(f"given {self.kind} keys {sorted(self.params)}, expected {list(need)}")

    def build(self):
        """The :class:`~.shell_mesh.SurfaceMesh` (validated by the generator)."""
        from gipsy_dolfinx import shell_mesh as sm

        p = self.params
        div = p["divisions"]
        divs = (div, div) if isinstance(div, int) else tuple(div)
        if len(divs) != 2 or any(isinstance(d, bool) or not isinstance(d, int) or d < 1 for d in divs):
            raise ConfigError(f"given divisions={div!r}, expected two integers >= 1")
        if self.kind == "rectangle":
            return sm.parallelogram(
                _vec3("origin", p["origin"]), _vec3("u", p["u"]), _vec3("v", p["v"]), *divs
            )
        if self.kind == "plate":
            return sm.plate(_num("length", p["length"]), _num("width", p["width"]), *divs)
        if self.kind == "cylinder":
            return sm.cylinder_panel(
                _num("radius", p["radius"]), _num("length", p["length"]), _num("angle", p["angle"]), *divs
            )
        if self.kind == "hemisphere":
            return sm.hemisphere(_num("radius", p["radius"]), _num("hole", p["hole"]), divs[0])
        return sm.chute(
            _num("length", p["length"]), _num("width", p["width"]), _num("wall", p["wall"]), *divs
        )


@dataclass(frozen=True)
class ShellSpec:
    """Everything a shell needs, validated on construction.

    Exactly one of ``mesh`` (a file: gmsh .msh or any meshio format of 6-node triangles),
    ``geometry`` (:class:`ShellGeometry`) or ``surface`` (a ready
    :class:`~.shell_mesh.SurfaceMesh`, for programs and tests).
    ``gravity`` [m/s^2] is the acceleration of gravity acting on the shell's mass, or None.
    ``drilling``: factor of the drilling stiffness ``E t^3 / h^2`` (h the cell size): a penalty on
    the in-plane rotation's difference from the membrane's own rotation, which only makes the
    rotation about the normal determinate (default 1).
    ``bubble``: enrich the displacement with the cubic bubble (P2 + B3); off by default. With PSRI
    it removes most of the membrane locking of the P2 triangle in bending-dominated curved shells
    (8 x 8 quarter meshes: the pinched cylinder goes from -32 % to +2.5 % of the reference, the
    pinched hemisphere, 16 x 16, from -12 % to -3.4 %; tests/shell/README.md), so use it there.
    It is off by default because its modes are held only by PSRI's fully integrated fraction
    t^2/h^2: under a distributed load on a curved shell in a membrane state they show as nodal
    oscillations (an inflated cylinder of R/t = 100 with 8 cells over 90 degrees: 1.5 % radius
    error between vertex and mid-side nodes, 0.9 % with 16, 0.3 % with 32; without the bubble
    4e-5), and it adds three unknowns per cell.
    ``locking``: the integration of the membrane, shear and drilling energies (:data:`LOCKING`):
    ``psri`` (default, Arnold-Brezzi partial selective reduced integration), ``mitc`` (assumed,
    tied membrane and shear strains, :mod:`.shell_assumed_strain`: the most accurate on coarse and
    distorted meshes, e.g. the 8 x 8 distorted pinched hemisphere -4.8 % against -62 % with PSRI +
    bubble; dearer nonlinear kernels, hence not the default), ``reduced`` (all
    three-point: the bubble's modes are free, +7.6 % on the 16 x 16 pinched cylinder) or ``full``
    (six points: locks; a reference for comparisons).
    """

    name: str
    thickness: float
    material: ShellMaterial
    mesh: str | None = None
    geometry: ShellGeometry | None = None
    surface: Any = None
    model: str = "nonlinear"
    damping: ShellDamping = field(default_factory=ShellDamping)
    integrator: ShellIntegrator = field(default_factory=ShellIntegrator)
    newton: ShellNewton = field(default_factory=ShellNewton)
    supports: tuple[ShellSupport, ...] = ()
    loads: tuple[ShellLoad, ...] = ()
    gravity: tuple[float, float, float] | None = None
    drilling: float = 1.0
    bubble: bool = False
    locking: str = "psri"
    #: model auto: switch to nonlinear when the largest nodal rotation passes this [rad]
    switch_rotation: float = 0.1
    #: the faces particles touch: top, bottom, both (offset by t/2, :mod:`.shell_faces`) or mid
    #: (the mid-surface; the coupling points are then the nodes). Scenes default to both.
    contact_side: str = "mid"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"given name={self.name!r}, expected a non-empty string")
        _num("thickness", self.thickness, positive=True)
        _num("drilling", self.drilling, positive=True)
        sources = [k for k in ("mesh", "geometry", "surface") if getattr(self, k) is not None]
        if len(sources) != 1:
            raise ConfigError(
                f"given {sources or 'no mesh'}, expected exactly one of mesh, geometry, surface"
            )
        if not isinstance(self.bubble, bool):
            raise ConfigError(f"given bubble={self.bubble!r}, expected true or false")
        if self.locking not in LOCKING:
            raise ConfigError(f"given locking={self.locking!r}, expected one of {', '.join(LOCKING)}")
        if self.model not in ("nonlinear", "linear", "auto"):
            raise ConfigError(f"given model={self.model!r}, expected nonlinear or linear, or auto")
        if not (isinstance(self.switch_rotation, int | float) and 0 < self.switch_rotation <= math.pi):
            raise ConfigError(f"given switch_rotation={self.switch_rotation!r}, expected 0 < value <= pi")
        if not isinstance(self.material, ShellMaterial):
            raise ConfigError(f"given material={self.material!r}, expected a ShellMaterial")
        if self.contact_side not in ("both", "top", "bottom", "mid"):
            raise ConfigError(
                f"given contact_side={self.contact_side!r}, expected top, bottom, both or mid"
            )
        if self.gravity is not None:
            _vec3("gravity", self.gravity)
        for s in self.supports:
            if not isinstance(s, ShellSupport):
                raise ConfigError(f"given support {s!r}, expected a ShellSupport")
        for ld in self.loads:
            if not isinstance(ld, ShellLoad):
                raise ConfigError(f"given load {ld!r}, expected a ShellLoad")

    def surface_mesh(self):
        """The serial :class:`~.shell_mesh.SurfaceMesh` (reads or generates it)."""
        from gipsy_dolfinx import shell_mesh as sm

        if self.surface is not None:
            return self.surface
        if self.geometry is not None:
            return self.geometry.build()
        return sm.read_mesh(self.mesh)
