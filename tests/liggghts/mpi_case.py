# SPDX-License-Identifier: GPL-3.0-or-later
"""A small scene with every kind of surface, run on any number of ranks (``python -m`` entry point).

Usage: python -m tests.liggghts.mpi_case OUTPUT_DIR RESULT.npz
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import (
    BeamSurface,
    BoxRegion,
    Contact,
    ContactRule,
    Domain,
    LiggghtsSpec,
    Material,
    Pack,
    PlaneWall,
    ShellSurface,
)


def plate_mesh(n: int = 6, half: float = 0.04, z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    xs = np.linspace(-half, half, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    idx = np.arange(X.size).reshape(n + 1, n + 1)
    tris = []
    for i in range(n):
        for j in range(n):
            tris += [
                [idx[i, j], idx[i + 1, j], idx[i + 1, j + 1]],
                [idx[i, j], idx[i + 1, j + 1], idx[i, j + 1]],
            ]
    return nodes, np.array(tris)


def run_case(out: Path, comm=None) -> dict[str, np.ndarray]:
    nodes, tris = plate_mesh()
    beam = np.column_stack([np.linspace(-0.03, 0.03, 13), np.full(13, 0.01), np.full(13, 0.012)])
    mats = {"grain": Material(5e6, 0.3, 2500.0, 0.5, 0.3), "steel": Material(2e8, 0.3, 7800.0, 0.5, 0.3)}
    spec = LiggghtsSpec(
        domain=Domain((-0.05, -0.05, -0.03), (0.05, 0.05, 0.07)),
        dt=2e-6,
        output_dir=out,
        materials=mats,
        packs=[
            Pack(
                "grain",
                40,
                BoxRegion((-0.03, -0.03, 0.018), (0.03, 0.03, 0.06)),
                radius=0.003,
                seed=7,
                velocity=(0.0, 0.0, -3.0),
            )
        ],
        walls=[PlaneWall("floor", "z", -0.02, "steel")],
        beams=[BeamSurface("rod", 0.002, 13, "steel", positions=beam)],
        shells=[ShellSurface("sheet", nodes, tris, "steel")],
        contacts=[ContactRule(("grain", "sheet"), Contact("penalty", stiffness=5e3, restitution=0.4))],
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
