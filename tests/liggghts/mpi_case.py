# SPDX-License-Identifier: GPL-3.0-or-later
"""A small scene with every kind of surface, run on any number of ranks (``python -m`` entry point).

Usage: python -m tests.liggghts.mpi_case OUTPUT_DIR RESULT.npz
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import PlaneWall
from tests.support.liggghts_specs import grain, grain_pack, grains_spec, penalty, plate, rod, rod_line, steel


def run_case(out: Path, comm=None) -> dict[str, np.ndarray]:
    sheet = plate("steel")
    nodes = sheet.nodes
    beam = rod_line(13, 0.03, y=0.01, z=0.012)
    spec = grains_spec(
        out,
        materials={"grain": grain(0.3), "steel": steel(e=0.5, mu=0.3)},
        packs=[grain_pack(40, (-0.03, -0.03, 0.018), (0.03, 0.03, 0.06), seed=7, velocity=(0.0, 0.0, -3.0))],
        walls=[PlaneWall("floor", "z", -0.02, "steel")],
        beams=[rod(beam, "steel")],
        shells=[sheet],
        contacts=[penalty(("grain", "sheet"), 5e3, restitution=0.4)],
    )
    eng = LiggghtsEngine(spec, comm) if comm is not None else LiggghtsEngine(spec)
    eng.initialize()
    h = 1e-4
    impulse = {"sheet": 0.0, "rod": 0.0, "rod_m": 0.0}
    for k in range(100):
        x = nodes.copy()
        x[:, 2] = -0.004 * np.sin(300.0 * (k + 1) * h) * (1 - (nodes[:, 0] / 0.04) ** 2)
        eng.write("sheet", "surface_position", x)
        eng.write("rod", "surface_position", beam + [0.0, 0.0, -0.002 * (k + 1) * h / 6e-3])
        eng.advance(h)
        for name in ("sheet", "rod"):
            impulse[name] = impulse[name] + eng.read(name, "contact_force") * h
        impulse["rod_m"] = impulse["rod_m"] + eng.read("rod", "contact_moment") * h
    p = eng.particles()
    out_d = {
        "ids": p.ids,
        "x": p.position,
        "v": p.velocity,
        "w": p.spin,
        "shell_f": impulse["sheet"],
        "rod_f": impulse["rod"],
        "rod_m": impulse["rod_m"],
        "energy": np.array([eng.energy()[k] for k in sorted(eng.energy())]),
    }
    eng.finalize()
    return out_d


if __name__ == "__main__":
    from mpi4py import MPI

    res = run_case(Path(sys.argv[1]))
    if MPI.COMM_WORLD.rank == 0:
        np.savez(sys.argv[2], **res)
