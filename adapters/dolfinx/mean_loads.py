# SPDX-License-Identifier: GPL-3.0-or-later
"""Interval-mean interface loads, turned into the end-of-step loads a Newmark step applies.

The coupling hands a structure the DEM's contact load over the coupling step as its mean
``F = impulse / H`` (``coupling.dem_loads: impulse``). A Newmark step with the point load ``P_n`` at
its start and ``P_n+1`` at its end gives the structure the impulse ``H ((1-gamma) P_n + gamma
P_n+1)`` (the velocity update weighs the end accelerations, hence the end loads, so), and for
``gamma = 1/2`` the work ``(P_n + P_n+1) / 2 . du``. Applying the mean itself as ``P_n+1`` (what the
project did before) gives the structure another impulse than the particles lost, and another
work than the DEM booked: a step late while the load rises, a step early while it falls. On a
particle about as heavy as the rod it strikes, ten converged iterations per step then still
created 20 % of the impact energy (8 % at half the step; ``tests/coupling/test_energy_consistency.py``).

So the end load is chosen to make the step's impulse the DEM's::

    (1 - gamma) P_n + gamma P_n+1 = F      ->      P_n+1 = (F - (1 - gamma) P_n) / gamma

For ``gamma = 1/2`` this is the trapezoidal rule's own statement that the step's mean load is F:
displacements and velocities depend only on ``P_n + P_n+1``, so the alternating part
``(-1)^n r`` that ``P`` may carry after a load switch (the start value is free) is invisible to
them; it lives in the integrator's stored acceleration only, which is consistent with it. For
``gamma > 1/2`` it decays by ``(1 - gamma) / gamma`` per step.

Generalized-alpha enforces the equation of motion at ``t_n+1-alpha_f`` and applies the written
arrays there: the mean stands for the load at that time (exact for ``rho_inf = 1``, the mid-point),
so it passes unchanged, as it does for the quasi-static scheme and for ``dem_loads: end_of_step``
(the DEM's load at ``t_n+1``, which is what Newmark expects there).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

__all__ = ["InterfaceLoads", "impulse_weight", "interface_loads", "to_end_load"]

#: what a structure's written ``contact_force`` / ``contact_moment`` are: the mean over the
#: coming step (``mean``, the coupling manager's impulse / H) or the load at its end (``end``)
InterfaceLoads = Literal["mean", "end"]


def impulse_weight(integrator: object) -> float | None:
    """``gamma`` of a Newmark integrator (alpha_m = alpha_f = 0), else None (loads pass unchanged)."""
    if getattr(integrator, "alpha_m", None) == 0.0 and getattr(integrator, "alpha_f", None) == 0.0:
        return float(integrator.gamma)  # type: ignore[attr-defined]
    return None


def to_end_load(mean: np.ndarray, start: np.ndarray, gamma: float | None) -> None:
    """Overwrite ``start`` (the load at the step's start) with the end load of the step's ``mean``."""
    if gamma is None:
        start[...] = mean
    else:
        start *= -(1.0 - gamma) / gamma
        start += mean / gamma


def interface_loads(scene: object) -> InterfaceLoads:
    """What the coupling manager writes on a scene's structures.

    Step means, unless the DEM hands end-of-step loads (``coupling.dem_loads: end_of_step``).
    """
    coupling = getattr(scene, "coupling", None)
    return "end" if getattr(coupling, "dem_loads", "impulse") == "end_of_step" else "mean"
