# SPDX-License-Identifier: GPL-3.0-or-later
"""The DEM time-step check, done before the first step: the one place that judges the DEM step.

Limits, for the smallest particle of each material and each contact it can actually make (two
particles of one material only if the scene has at least two; particles of two materials if both
exist; a particle and each surface):

* Rayleigh time (materials with a Hertz contact): dt_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766),
  G = E / (2 (1 + nu)). dt > dt_R is an error (a dense pack is unstable); dt > 0.2 dt_R is a
  warning (LIGGGHTS' guideline).
* Hertz contact duration at the fastest speed the scene can reach (initial speeds, and free fall
  across the domain): fewer than 10 steps per contact is a warning.
* Penalty contacts (linear spring kn, effective mass m, omega = sqrt(kn / m)): omega dt > 0.5 is an
  error (the contact resolved, not only stable: a quarter of the explicit stability limit
  omega dt < 2, about 6 steps per contact duration pi / omega); fewer than 10 steps per contact
  duration is a warning.

* Cohesion (``cohesion sjkr``, Hertz pairs): the attraction softens a contact at a given overlap,
  so the limits above stand; it makes contacts rest at a deeper overlap, whose Hertz stiffness k_0
  gives omega_0 = sqrt(k_0 / m): omega_0 dt > 0.5 is an error, fewer than 10 steps per pi / omega_0
  a warning (derivation: :mod:`~gipsy_liggghts.cohesion`).

Effective masses: m / 2 between two particles of one material, m1 m2 / (m1 + m2) between two
materials, m against a surface (walls and structures are far heavier).

Each limit is one :class:`TimestepLimit`; its :meth:`~TimestepLimit.message` says
"dt = X s exceeds <the limit Y s and what it is> by <margin> (<pair>, <where>): use dt <= Y s".
Only limits that dt exceeds are ever said; ``where`` (given by the caller that knows the scene)
names the pair as the scene does and the entry its law comes from.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import sphere_mass
from gipsy_liggghts.cohesion import EQUAL_SPHERES, WALL, cohesion_limit_values
from gipsy_liggghts.spec import ContactModel, LiggghtsSpec

__all__ = [
    "TimestepLimit",
    "timestep_limits",
    "check_timestep",
    "rayleigh_time",
    "cohesion_limits",
    "hertz_duration",
    "STEPS_PER_CONTACT",
    "PENALTY_OMEGA_DT",
]

STEPS_PER_CONTACT = 10
#: The largest omega dt of a penalty contact (omega = sqrt(k / m)).
PENALTY_OMEGA_DT = 0.5

#: The pair of a limit as the scene names it, and the YAML path the limit comes from (its pair's
#: contact entry, or its material), e.g. "glass-dem.walls[0], dem.materials.glass".
Where = Callable[["TimestepLimit"], str]


def _margin(dt: float, limit: float) -> str:
    ratio = dt / limit
    return f"a factor {ratio:.3g}" if ratio >= 2.0 else f"{100.0 * (ratio - 1.0):.2g} %"


@dataclass(frozen=True)
class TimestepLimit:
    """One limit on the DEM step: dt > ``limit`` [s] is an error if ``fatal``, else a warning.

    ``what`` names the limit with its value and how it follows from the pair ("the contact limit
    1.4e-05 s for penalty ..."); ``pair`` is (particle material, partner); ``fix`` is advice added
    after "use dt <= limit"; ``of_material``: the limit is the particle material's own (Rayleigh
    time), brought in by ``pair``'s Hertz law.
    """

    pair: tuple[str, str]
    limit: float
    fatal: bool
    what: str
    fix: str = ""
    of_material: bool = False

    def exceeded(self, dt: float) -> bool:
        """Whether dt is above this limit."""
        return dt > self.limit

    def message(self, dt: float, origin: str = "") -> str:
        """The one line that says dt exceeds this limit, by how much, for which pair, from where.

        ``origin``: the pair and the YAML path of its law (default: the pair's spec names).
        """
        origin = origin or f"{self.pair[0]}-{self.pair[1]}"
        fix = f" ({self.fix})" if self.fix else ""
        return (
            f"dt = {dt:.3g} s exceeds {self.what} by {_margin(dt, self.limit)} ({origin}): "
            f"use dt <= {self.limit:.3g} s{fix}"
        )


def rayleigh_time(radius: float, young: float, poisson: float, density: float) -> float:
    """The Rayleigh wave time of a sphere [s]."""
    shear = young / (2.0 * (1.0 + poisson))
    return math.pi * radius * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


def hertz_duration(m_eff: float, r_eff: float, y_eff: float, speed: float) -> float:
    """Duration of an elastic Hertz impact [s]: 2.9432 (15 m / (16 E sqrt(R)))^(2/5) v^(-1/5)."""
    return 2.9432 * (15.0 * m_eff / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4 * speed**-0.2


def _population(spec: LiggghtsSpec) -> tuple[dict[str, float], dict[str, int]]:
    """The smallest radius and the number of particles of each particle material."""
    radii: dict[str, float] = {}
    counts: dict[str, int] = {}
    if spec.particles:  # the single particles' arrays (built once by the spec)
        one = spec.singles
        for k, m in enumerate(spec.particle_materials):
            sel = one["material"] == k
            if sel.any():
                radii[m] = float(one["radius"][sel].min())
                counts[m] = int(np.count_nonzero(sel))
    for pk in (*spec.packs, *spec.inlets):
        radii[pk.material] = min(radii.get(pk.material, math.inf), min(pk.radii or ()))
        counts[pk.material] = counts.get(pk.material, 0) + pk.count
    return radii, counts


def _max_speed(spec: LiggghtsSpec) -> float:
    v = []
    if spec.particles:
        with np.errstate(over="ignore"):  # |v| beyond floating point is inf (refused later, said once)
            v.append(float(np.linalg.norm(spec.singles["velocity"], axis=1).max()))
    v += [float(np.linalg.norm(pk.velocity)) for pk in (*spec.packs, *spec.inlets)]
    g = float(np.linalg.norm(spec.gravity))
    return max(v + [0.0]) + math.sqrt(2.0 * g * max(spec.extent))


def _penalty(pair: tuple[str, str], k: float, m_eff: float) -> list[TimestepLimit]:
    hard = PENALTY_OMEGA_DT * math.sqrt(m_eff / k)
    duration = math.pi * math.sqrt(m_eff / k)
    law = f"penalty {k:.3g} N/m and effective mass {m_eff:.3g} kg"
    return [
        TimestepLimit(
            pair,
            hard,
            True,
            f"the contact limit {hard:.3g} s for {law} (omega dt <= {PENALTY_OMEGA_DT:g}, a quarter of the "
            "explicit stability limit 2 sqrt(m/k))",
            f"better <= {duration / STEPS_PER_CONTACT:.2g} s, {STEPS_PER_CONTACT} steps per contact",
        ),
        TimestepLimit(
            pair,
            duration / STEPS_PER_CONTACT,
            False,
            f"the limit {duration / STEPS_PER_CONTACT:.3g} s = the contact duration pi sqrt(m/k) = "
            f"{duration:.3g} s over {STEPS_PER_CONTACT} steps for {law}",
        ),
    ]


def cohesion_limits(
    pair: tuple[str, str], k_c: float, m_eff: float, r_eff: float, y_eff: float, wall: bool
) -> list[TimestepLimit]:
    """The limits of a cohesive Hertz pair at its resting overlap (:mod:`~gipsy_liggghts.cohesion`)."""
    hard, soft = cohesion_limit_values(m_eff, r_eff, y_eff, k_c, WALL if wall else EQUAL_SPHERES)
    law = (
        f"cohesion {k_c:.3g} J/m^3, the Hertz stiffness at the resting overlap, effective mass "
        f"{m_eff:.3g} kg"
    )
    return [
        TimestepLimit(
            pair,
            hard,
            True,
            f"the cohesive contact limit {hard:.3g} s for {law} (omega_0 dt <= {PENALTY_OMEGA_DT:g})",
            f"better <= {soft:.2g} s, {STEPS_PER_CONTACT} steps per pi / omega_0",
        ),
        TimestepLimit(
            pair,
            soft,
            False,
            f"the limit {soft:.3g} s = pi / omega_0 over {STEPS_PER_CONTACT} steps for {law}",
        ),
    ]


def timestep_limits(spec: LiggghtsSpec) -> list[TimestepLimit]:
    """All limits of the contacts the spec's particles can make."""
    out = []
    speed = max(_max_speed(spec), 1e-3)
    smallest, counts = _population(spec)
    masses = {mat: sphere_mass(spec.materials[mat].density, r) for mat, r in smallest.items()}
    for i, (mat, r) in enumerate(smallest.items()):
        m = spec.materials[mat]
        mass = masses[mat]
        partners: list[tuple[str, float, float]] = []  # (other, its radius, m_eff)
        if counts[mat] > 1:
            partners.append((mat, r, 0.5 * mass))
        for other in list(smallest)[i + 1 :]:  # each pair of particle materials once
            partners.append((other, smallest[other], mass * masses[other] / (mass + masses[other])))
        for s in spec.surfaces.values():
            partners.append((s.name, getattr(s, "radius", math.inf), mass))
        hertz_pair = None
        for other, r_other, m_eff in partners:
            c = spec.contact_for(mat, other)
            if c.model is ContactModel.PENALTY:
                out += _penalty((mat, other), float(c.stiffness), m_eff)  # type: ignore[arg-type]
                continue
            hertz_pair = hertz_pair or (mat, other)
            o = spec.material_of(other)
            y_eff = 1.0 / ((1 - m.poisson**2) / m.young + (1 - o.poisson**2) / o.young)
            r_eff = 1.0 / (1.0 / r + (0.0 if math.isinf(r_other) else 1.0 / r_other))
            if c.cohesion > 0.0:  # the overlap cohesive contacts rest at (gipsy_liggghts.cohesion)
                out += cohesion_limits((mat, other), c.cohesion, m_eff, r_eff, y_eff, math.isinf(r_other))
            t_h = hertz_duration(m_eff, r_eff, y_eff, speed)
            if math.isfinite(t_h) and t_h > 0.0:  # not for speeds beyond floating point
                out.append(
                    TimestepLimit(
                        (mat, other),
                        t_h / STEPS_PER_CONTACT,
                        False,
                        f"the limit {t_h / STEPS_PER_CONTACT:.3g} s = the Hertz contact duration {t_h:.3g} s "
                        f"at {speed:.3g} m/s over {STEPS_PER_CONTACT} steps",
                    )
                )
        if hertz_pair is not None:
            t_r = rayleigh_time(r, m.young, m.poisson, m.density)
            of = f"of material {mat} (radius {r:.3g} m)"
            out.append(
                TimestepLimit(
                    hertz_pair,
                    t_r,
                    True,
                    f"the Rayleigh time {t_r:.3g} s {of}",
                    f"better <= {0.2 * t_r:.2g} s, 20 % of it",
                    of_material=True,
                )
            )
            out.append(
                TimestepLimit(
                    hertz_pair,
                    0.2 * t_r,
                    False,
                    f"the limit {0.2 * t_r:.3g} s = 20 % of the Rayleigh time {t_r:.3g} s {of}",
                    of_material=True,
                )
            )
    return out


def check_timestep(spec: LiggghtsSpec, where: Where | None = None) -> list[TimestepLimit]:
    """Raise ConfigError for the first fatal limit dt exceeds; warn (RuntimeWarning) for the others.

    ``where`` names a limit's pair and its YAML path in the messages (see :data:`Where`).
    """
    limits = timestep_limits(spec)
    path = where or (lambda lim: "")
    for lim in limits:
        if lim.fatal and lim.exceeded(spec.dt):
            raise ConfigError(lim.message(spec.dt, path(lim)))
    for lim in limits:
        if lim.exceeded(spec.dt):
            warnings.warn(lim.message(spec.dt, path(lim)), RuntimeWarning, stacklevel=2)
    return limits
