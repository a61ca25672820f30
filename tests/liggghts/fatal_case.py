# SPDX-License-Identifier: GPL-3.0-or-later
"""Provoke a LIGGGHTS fatal error (run in a subprocess by test_failures): python -m ... OUTPUT_DIR."""

from __future__ import annotations

import sys

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import Domain, LiggghtsSpec, Material, Particle

spec = LiggghtsSpec(
    domain=Domain((0, 0, 0), (1, 1, 1)),
    dt=1e-5,
    output_dir=sys.argv[1],
    materials={"m": Material(1e7, 0.3, 2500, 0.5, 0.5)},
    particles=[Particle("m", 0.01, (0.5, 0.5, 0.5))],
)
eng = LiggghtsEngine(spec)
eng.initialize()
# The engine never sends unvalidated text; the raw layer is used here only to make LIGGGHTS fail.
eng.lmp.command("fix broken all no_such_style")
print("not reached")
