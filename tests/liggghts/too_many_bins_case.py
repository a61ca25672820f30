# SPDX-License-Identifier: GPL-3.0-or-later
"""A LIGGGHTS run whose box needs more neighbour bins than LIGGGHTS allows (run in a subprocess).

``gipsy validate`` refuses such a domain; this drives the binding directly, to reach LIGGGHTS'
``Error::one("Too many neighbor bins")``, the path of errors one rank finds alone. Usage:
``python -m tests.liggghts.too_many_bins_case OUT_DIR``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mpi4py import MPI

from gipsy_liggghts.binding import Liggghts

lmp = Liggghts(Path(sys.argv[1]), MPI.COMM_WORLD)
lmp.commands(
    [
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "region box block -10 10 -10 10 0 20 units box",  # 20 m for 2 mm grains: 3e11 bins
        "create_box 1 box",
        "neighbor 0.002 bin",
        "fix m1 all property/global youngsModulus peratomtype 1e7",
        "fix m2 all property/global poissonsRatio peratomtype 0.3",
        "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5",
        "fix m4 all property/global coefficientFriction peratomtypepair 1 0.5",
        "pair_style gran model hertz tangential history",
        "pair_coeff * *",
        "timestep 1e-6",
        "fix integr all nve/sphere",
        "create_atoms 1 single 0 0 1 units box",
        "set atom 1 diameter 0.004 density 2500",
        "run 1",
    ]
)
lmp.close()
