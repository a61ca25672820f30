# SPDX-License-Identifier: GPL-3.0-or-later
"""Closed forms shared by the LIGGGHTS tests (the spec builders are in tests.support.liggghts_specs)."""

from __future__ import annotations

import math

import numpy as np

from gipsy_liggghts.spec import Material


def sphere_mass(material: Material, r: float) -> float:
    return material.density * 4.0 / 3.0 * math.pi * r**3


def hertz_duration_exact(m_eff: float, r_eff: float, y_eff: float, v: float) -> float:
    """Elastic Hertz impact duration (Hertz 1882; e.g. Johnson, Contact Mechanics, 11.1).

    t_c = 2 delta_max / v * I, delta_max = (15 m v^2 / (16 E* sqrt(R*)))^(2/5), and
    I = int_0^1 dx / sqrt(1 - x^(5/2)) = (2/5) B(2/5, 1/2) (= 1.4716...).
    """
    delta_max = (15.0 * m_eff * v**2 / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4
    integral = 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
    return 2.0 * delta_max / v * integral


def crossings(t: np.ndarray, y: np.ndarray, level: float) -> np.ndarray:
    """Times where y crosses level (linear interpolation between samples)."""
    d = y - level
    k = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    return t[k] - d[k] * (t[k + 1] - t[k]) / (d[k + 1] - d[k])
