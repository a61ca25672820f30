# SPDX-License-Identifier: GPL-3.0-or-later
"""Provoke a LIGGGHTS error on one rank (Error::one, which aborts at once through MPI_Abort):
python -m tests.liggghts.fatal_one_case OUTPUT_DIR. Run in a subprocess by test_failures."""

from __future__ import annotations

import sys

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import BoxRegion, Domain, LiggghtsSpec, Pack
from tests.support.liggghts_specs import glass

spec = LiggghtsSpec(
    domain=Domain((0, 0, 0), (0.1, 0.1, 0.1)),
    dt=1e-6,
    output_dir=sys.argv[1],
    materials={"glass": glass()},
    packs=[Pack("glass", 200, BoxRegion((0.0, 0.0, 0.0), (0.1, 0.1, 0.1)), radius=0.004, seed=3)],
)
eng = LiggghtsEngine(spec)
eng.initialize()
# The engine never sends unvalidated text; the raw layer is used here only to make LIGGGHTS fail:
# a neighbour list allowed 1 neighbour per atom overflows in the next build (Error::one).
eng.lmp.command("neigh_modify one 1 page 100000 every 1 delay 0 check no")
eng.lmp.command("run 2")
print("not reached")
