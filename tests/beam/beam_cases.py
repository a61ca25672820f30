# SPDX-License-Identifier: GPL-3.0-or-later
"""Constants of the beam tests (a module with a unique name: importable from any test file)."""

from __future__ import annotations

import math

# A slender steel-like rod in consistent units: L = 1, r = 0.01 (L/r = 100), E = 1e7.
# Shear and axial compliance relative to bending are ~1e-4 and ~3e-5: an Euler-Bernoulli
# reference (Mattiasson, the elastica, the vibration frequencies) is then exact to well below
# the tolerances used.
LENGTH, RADIUS, YOUNG, POISSON, DENSITY = 1.0, 0.01, 1.0e7, 0.3, 1000.0
EI = YOUNG * math.pi * RADIUS**4 / 4
