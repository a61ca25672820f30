# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks of cohesion (``contact[i].cohesion_energy_density``), run when a scene is parsed.

Cohesion is a key of the existing pair rules (``contact:``), so a pair is named, and given once,
exactly as for its contact law; unknown materials and repeated pairs are refused there
(:func:`gipsy_cosim.scene.checks.check_scene`). The model is LIGGGHTS 3.8's simplified JKR
(``cohesion sjkr``): while two surfaces overlap, an attraction k_c A pulls them together, A the
area of the overlap's cross-section (:mod:`gipsy_liggghts.cohesion`). It acts on the contacts
LIGGGHTS computes: particle-particle, particle-beam (the beams' contact spheres), particle-wall
and particle-shell. Refused here: cohesion between two structures (their contact is the
coupling core's, which has none) and with ``model: penalty`` (only the Hertz law is verified
against the engine).
"""

from __future__ import annotations

from typing import Any

from gipsy_cosim.scene.errors import SceneError

__all__ = ["check_cohesion"]


def check_cohesion(s: Any) -> None:
    """Refuse cohesion where it has no meaning or is not verified (path ``contact[i]...``)."""
    names = {st.name for st in s.structures}
    for i, c in enumerate(s.contact):
        k = c.cohesion_energy_density
        if k == 0.0:
            continue
        a, b = c.between
        path = f"contact[{i}].cohesion_energy_density"
        if a in names and b in names:
            raise SceneError(
                path,
                f"given {k:g} J/m^3 between structures {a!r} and {b!r}, expected 0 (cohesion acts on the "
                "contacts of particles; structures touch each other without it)",
            )
        if c.model != "hertz":
            raise SceneError(
                path,
                f"given {k:g} J/m^3 with model: {c.model}, expected model: hertz (cohesion sjkr is "
                "verified against LIGGGHTS with the Hertz law only)",
            )
