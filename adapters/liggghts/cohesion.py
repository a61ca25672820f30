# SPDX-License-Identifier: GPL-3.0-or-later
"""Cohesion: LIGGGHTS 3.8's simplified JKR model (``cohesion sjkr``), its closed forms and limits.

The law (LIGGGHTS ``cohesion_model_sjkr.h``): while two surfaces overlap by delta, an attraction
F_c = k_c A pulls them together, k_c the pair's cohesion energy density [J/m^3 = N/m^2]
(``fix property/global cohesionEnergyDensity peratomtypepair``) and A the area of the overlap's
cross-section: against a wall (plane, mesh, shell) the circle the wall cuts from the sphere,
A = pi (R^2 - r^2) = pi (2 R delta - delta^2) (r = R - delta the centre's distance to the wall);
between two spheres the circle where their surfaces meet,
A = pi ((r^2 - (R1 - R2)^2) ((R1 + R2)^2 - r^2)) / (4 r^2), which for equal spheres is
pi (R delta - delta^2 / 4). Both are A = pi (2 R* delta - c delta^2) with R* the Hertz radius
(R against a wall, R / 2 between equal spheres) and c = 1 or 1/4. There is no attraction before
contact (range zero) and none after separation.

Pull-off (:func:`pull_off`): with the Hertz force (4/3) E* sqrt(R*) delta^(3/2), the net attraction
f(delta) = k_c pi (2 R* delta - c delta^2) - (4/3) E* sqrt(R*) delta^(3/2) is 0 at delta = 0, rises
(the Hertz term is smaller at small overlaps) to its largest value at delta*, where
f' = 2 pi k_c (R* - c delta) - 2 E* sqrt(R*) sqrt(delta) = 0, a quadratic in s = sqrt(delta):

    pi k_c c s^2 + E* sqrt(R*) s - pi k_c R* = 0,
    s* = (sqrt(E*^2 R* + 4 pi^2 k_c^2 c R*) - E* sqrt(R*)) / (2 pi k_c c),

and falls beyond. A contact holds a steady pull Q (away from the surface) at the overlap of the
stable branch delta > delta* where f(delta) = Q, if Q <= F_off = f(delta*); a larger pull has no
equilibrium and the particle leaves.

Time step (:func:`cohesion_limits`): the attraction's stiffness dF_c/d delta = 2 pi k_c (R* - c delta)
is subtracted from the Hertz stiffness, so at a given overlap the contact is softer, not stiffer:
the explicit bound and the Rayleigh time (a material's wave speed) are unchanged. What cohesion
changes is the overlap contacts sit at: with no load they rest where f = 0,
s0 = (sqrt((4/3)^2 E*^2 R* + 8 pi^2 k_c^2 c R*) - (4/3) E* sqrt(R*)) / (2 pi k_c c), about
3 pi k_c sqrt(R*) / (2 E*), where the Hertz stiffness is k_0 = 2 E* sqrt(R*) s0 (about 3 pi k_c R*),
stiffer than a gentle impact's, however slow the particles. Hence two limits per cohesive pair,
with omega_0 = sqrt(k_0 / m_eff) (an upper bound of the net stiffness's frequency there): omega_0
dt <= 0.5 (fatal, the rule of penalty contacts) and 10 steps per pi / omega_0 (a warning).
"""

from __future__ import annotations

import math

__all__ = [
    "WALL",
    "EQUAL_SPHERES",
    "pull_off",
    "rest_overlap",
    "net_attraction",
    "cohesion_property",
    "cohesion_limit_values",
]

#: The c of A = pi (2 R* delta - c delta^2): a sphere against a wall; two spheres of one radius.
WALL = 1.0
EQUAL_SPHERES = 0.25


def net_attraction(delta: float, r_eff: float, y_eff: float, k_c: float, c: float) -> float:
    """f(delta) = k_c A(delta) - Hertz(delta) [N]: the pull a contact holds at overlap delta."""
    area = math.pi * (2.0 * r_eff * delta - c * delta * delta)
    return k_c * area - 4.0 / 3.0 * y_eff * math.sqrt(r_eff) * delta**1.5


def pull_off(r_eff: float, y_eff: float, k_c: float, c: float) -> tuple[float, float]:
    """The pull-off force F_off [N] and the overlap delta* [m] where it acts (module docstring)."""
    a, b = math.pi * k_c * c, y_eff * math.sqrt(r_eff)
    s = (math.sqrt(b * b + 4.0 * a * math.pi * k_c * r_eff) - b) / (2.0 * a)
    delta = s * s
    return net_attraction(delta, r_eff, y_eff, k_c, c), delta


def rest_overlap(r_eff: float, y_eff: float, k_c: float, c: float) -> float:
    """The overlap [m] at which a cohesive contact rests under no load (f = 0, delta > 0)."""
    a, b = math.pi * k_c * c, 4.0 / 3.0 * y_eff * math.sqrt(r_eff)
    s = (math.sqrt(b * b + 8.0 * a * math.pi * k_c * r_eff) - b) / (2.0 * a)
    return s * s


def cohesion_limit_values(
    m_eff: float, r_eff: float, y_eff: float, k_c: float, c: float
) -> tuple[float, float]:
    """(the fatal limit 0.5 / omega_0, the warning limit pi / omega_0 / 10) [s] of a cohesive pair."""
    k0 = 2.0 * y_eff * math.sqrt(r_eff * rest_overlap(r_eff, y_eff, k_c, c))
    omega = math.sqrt(k0 / m_eff)
    return 0.5 / omega, math.pi / omega / 10.0


def cohesion_property(matrix: str) -> str:
    """The LIGGGHTS command of the pair table ``matrix`` ("n k11 k12 ..."), from numbers only."""
    return "fix m10 all property/global cohesionEnergyDensity peratomtypepair " + matrix
