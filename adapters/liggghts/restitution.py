# SPDX-License-Identifier: GPL-3.0-or-later
"""Normal damping from the coefficient of restitution, and the check that a scene says one thing.

The rule (documented in docs/scenes_and_results.md, "Contact damping"): every contact's normal
damping follows from a restitution e, the contact entry's ``restitution`` if given, else the
smaller of the two materials' (a structure's surface has e = 1, so the particle's counts).

* ``hertz``: LIGGGHTS' Hertz damping law takes e directly.
* ``penalty`` (linear spring k, absolute damping c): c = 2 zeta sqrt(k m_eff) with
  e = exp(-zeta pi / sqrt(1 - zeta^2)) for the mean effective mass of the pair (a particle's
  mass against a surface, m_a m_b / (m_a + m_b) between particles); unless the entry gives
  ``damping`` [N s/m], which is then used as is. With absolute damping, a particle lighter than
  the mean rebounds with a smaller e, a heavier one with a larger e.

:func:`restitution_warnings` says so when an entry's ``damping`` contradicts a restitution the
scene states for one of its materials (by more than :data:`E_TOLERANCE`).
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["penalty_damping", "penalty_restitution", "restitution_warnings", "E_TOLERANCE"]

#: Largest difference between a material's stated restitution and the one a penalty entry's own
#: damping gives before :func:`restitution_warnings` speaks (the mean-mass e is itself only a
#: nominal value: a pack's particles of 0.8..1.2 times the mean radius spread e by more).
E_TOLERANCE = 0.05


def penalty_damping(stiffness: float, restitution: float, m_eff: float) -> float:
    """Absolute damping [N s/m] giving a linear spring-dashpot impact the restitution e."""
    if restitution >= 1.0:
        return 0.0
    ln = math.log(restitution)
    zeta = -ln / math.sqrt(math.pi**2 + ln**2)
    return 2.0 * zeta * math.sqrt(stiffness * m_eff)


def penalty_restitution(stiffness: float, damping: float, m_eff: float) -> float:
    """The restitution of a linear spring-dashpot impact, e = exp(-zeta pi / sqrt(1 - zeta^2)).

    zeta = c / (2 sqrt(k m)); 0 at or beyond critical damping (zeta >= 1: no rebound).
    """
    zeta = damping / (2.0 * math.sqrt(stiffness * m_eff))
    if zeta >= 1.0:
        return 0.0
    return math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))


def restitution_warnings(scene: Any, mean_mass: dict[str, float]) -> list[str]:
    """One line per penalty entry whose ``damping`` contradicts a material's stated restitution.

    ``mean_mass``: the mean particle mass [kg] of each particle material. A material's
    ``restitution`` counts as stated when the scene gives it (not the default 1).
    """
    d = scene.dem
    out = []
    for i, c in enumerate(scene.contact):
        if c.model != "penalty" or c.damping is None:
            continue
        a, b = c.between
        if a not in mean_mass:
            a, b = b, a
        if a not in mean_mass:
            continue
        m_eff = mean_mass[a]
        if b in mean_mass:
            m_eff = mean_mass[a] * mean_mass[b] / (mean_mass[a] + mean_mass[b])
        e = penalty_restitution(float(c.stiffness), c.damping, m_eff)
        for name in dict.fromkeys((a, b)):
            mat = d.materials.get(name)
            if mat is None or "restitution" not in mat.model_fields_set:
                continue
            if abs(mat.restitution - e) > E_TOLERANCE:
                out.append(
                    f"contact[{i}].damping: given {c.damping:g} N s/m, which gives {a}-{b} "
                    f"(penalty {float(c.stiffness):g} N/m, mean effective mass {m_eff:.3g} kg) a "
                    f"restitution {e:.3g}, but dem.materials.{name}.restitution is "
                    f"{mat.restitution:g}; the damping is used (drop it to get e = "
                    f"{mat.restitution:g}, or give contact[{i}].restitution instead)"
                )
    return out
