# SPDX-License-Identifier: GPL-3.0-or-later
"""The DEM time-step check, done before the first step.

Limits, for the smallest particle of each material and each contact it can make:

* Rayleigh time (Hertz contacts): dt_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)).
  dt > dt_R is an error (a dense pack is unstable); dt > 0.2 dt_R is a warning (LIGGGHTS' guideline).
* Hertz contact duration at the fastest speed the scene can reach (initial speeds, and free fall
  across the domain): fewer than 10 steps per contact is a warning.
* Penalty contacts (linear spring kn, effective mass m, omega = sqrt(kn / m)): omega dt > 0.5 is an
  error (the contact resolved, not only stable: a quarter of the explicit stability limit
  omega dt < 2, about 6 steps per contact duration pi / omega); fewer than 10 steps per contact
  duration is a warning.

Effective masses: m / 2 between two particles of one material, m1 m2 / (m1 + m2) between two
materials, m against a surface (walls and structures are far heavier).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import sphere_mass
from gipsy_liggghts.spec import ContactModel, LiggghtsSpec

__all__ = ["TimestepLimit", "timestep_limits", "check_timestep", "rayleigh_time", "hertz_duration"]

STEPS_PER_CONTACT = 10
#: The largest omega dt of a penalty contact (omega = sqrt(k / m)).
PENALTY_OMEGA_DT = 0.5


@dataclass(frozen=True)
class TimestepLimit:
    """One limit: ``error`` above ``hard`` (None: no hard limit), a warning above ``soft``."""

    what: str
    hard: float | None
    soft: float
    fix: str


def rayleigh_time(radius: float, young: float, poisson: float, density: float) -> float:
    """The Rayleigh wave time of a sphere [s]."""
    shear = young / (2.0 * (1.0 + poisson))
    return math.pi * radius * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


def hertz_duration(m_eff: float, r_eff: float, y_eff: float, speed: float) -> float:
    """Duration of an elastic Hertz impact [s]: 2.9432 (15 m / (16 E sqrt(R)))^(2/5) v^(-1/5)."""
    return 2.9432 * (15.0 * m_eff / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4 * speed**-0.2


def _smallest(spec: LiggghtsSpec) -> dict[str, float]:
    radii: dict[str, float] = {}
    for p in spec.particles:
        radii[p.material] = min(radii.get(p.material, math.inf), p.radius)
    for pk in spec.packs:
        radii[pk.material] = min(radii.get(pk.material, math.inf), min(pk.radii or ()))
    return radii


def _max_speed(spec: LiggghtsSpec) -> float:
    v = [float(np.linalg.norm(p.velocity)) for p in spec.particles]
    v += [float(np.linalg.norm(pk.velocity)) for pk in spec.packs]
    g = float(np.linalg.norm(spec.gravity))
    return max(v + [0.0]) + math.sqrt(2.0 * g * max(spec.extent))


def timestep_limits(spec: LiggghtsSpec, beam_radius_default: float = 0.0) -> list[TimestepLimit]:
    """All limits that apply to a spec."""
    out = []
    speed = max(_max_speed(spec), 1e-3)
    smallest = _smallest(spec)
    masses = {mat: sphere_mass(spec.materials[mat].density, r) for mat, r in smallest.items()}
    for i, (mat, r) in enumerate(smallest.items()):
        m = spec.materials[mat]
        mass = masses[mat]
        partners: list[tuple[str, float, float]] = [(mat, r, 0.5 * mass)]  # (other, its radius, m_eff)
        for other in list(smallest)[i + 1 :]:  # each pair of particle materials once
            partners.append((other, smallest[other], mass * masses[other] / (mass + masses[other])))
        for s in spec.surfaces.values():
            partners.append((s.name, getattr(s, "radius", math.inf), mass))
        t_r = rayleigh_time(r, m.young, m.poisson, m.density)
        any_hertz = False
        for other, r_other, m_eff in partners:
            c = spec.contact_for(mat, other)
            if c.model is ContactModel.PENALTY:
                k = float(c.stiffness)  # type: ignore[arg-type]
                hard = PENALTY_OMEGA_DT * math.sqrt(m_eff / k)
                soft = math.pi * math.sqrt(m_eff / k) / STEPS_PER_CONTACT
                out.append(
                    TimestepLimit(
                        f"the contact limit {hard:.3g} s for penalty {k:.3g} N/m and effective mass "
                        f"{m_eff:.3g} kg ({mat}-{other}; omega dt <= {PENALTY_OMEGA_DT:g}, a quarter of "
                        "the explicit stability limit 2 sqrt(m/k))",
                        hard,
                        soft,
                        f"use dt <= {hard:.3g} s, better <= {soft:.2g} s "
                        f"({STEPS_PER_CONTACT} steps per contact duration pi sqrt(m/k))",
                    )
                )
                continue
            any_hertz = True
            o = spec.material_of(other)
            y_eff = 1.0 / ((1 - m.poisson**2) / m.young + (1 - o.poisson**2) / o.young)
            r_eff = 1.0 / (1.0 / r + (0.0 if math.isinf(r_other) else 1.0 / r_other))
            t_h = hertz_duration(m_eff, r_eff, y_eff, speed)
            out.append(
                TimestepLimit(
                    f"the Hertz contact duration {t_h:.3g} s / {STEPS_PER_CONTACT} at {speed:.3g} m/s "
                    f"({mat}-{other})",
                    None,
                    t_h / STEPS_PER_CONTACT,
                    f"use dt <= {t_h / STEPS_PER_CONTACT:.2g} s",
                )
            )
        if any_hertz:
            out.append(
                TimestepLimit(
                    f"the Rayleigh time {t_r:.3g} s of material {mat} (radius {r:.3g} m)",
                    t_r,
                    0.2 * t_r,
                    f"use dt <= {0.2 * t_r:.2g} s (20 % of the Rayleigh time)",
                )
            )
    return out


def check_timestep(spec: LiggghtsSpec) -> list[TimestepLimit]:
    """Raise ConfigError if dt exceeds a hard limit; warn (RuntimeWarning) above a soft one."""
    limits = timestep_limits(spec)
    for lim in limits:
        if lim.hard is not None and spec.dt > lim.hard:
            raise ConfigError(f"dt = {spec.dt:.3g} s exceeds {lim.what}; {lim.fix}")
    for lim in limits:
        if spec.dt > lim.soft:
            warnings.warn(
                f"dt = {spec.dt:.3g} s is above {lim.what}: {lim.fix}", RuntimeWarning, stacklevel=2
            )
    return limits
