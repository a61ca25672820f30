# SPDX-License-Identifier: GPL-3.0-or-later
"""LIGGGHTS adapter cost per DEM step: engine alone vs exchange every step vs every k steps.

Cases: (a) 1 particle + a 21-sphere beam; (b) ~2000 particles on a ~3000-triangle deforming
plate. "Engine alone" is one long advance with the coupling surfaces left unchanged; "exchange
every k" (from the same saved state) writes positions and velocities (and spins for the beam),
advances k DEM steps (the
helper moves the surface every step, interpolating), and reads forces and moments back.

Run: docker/env.sh python3 benchmarks/bench_liggghts.py [--quick]   (serial or under mpirun)
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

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
    Particle,
    ShellSurface,
)

COMM = MPI.COMM_WORLD


def plate(n: int, half: float) -> tuple[np.ndarray, np.ndarray]:
    """A square plate of n x n cells, 2 triangles each."""
    xs = np.linspace(-half, half, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    idx = np.arange(X.size).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tris = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return nodes, tris


def case_beam(out: Path) -> tuple[LiggghtsEngine, callable]:
    """Case (a) and its exchange."""
    mats = {"ball": Material(1e8, 0.3, 7800.0, 0.8, 0.3), "rod": Material(2e11, 0.3, 7800.0, 0.8, 0.3)}
    x = np.column_stack([np.linspace(-0.02, 0.02, 21), np.zeros(21), np.zeros(21)])
    spec = LiggghtsSpec(
        domain=Domain((-0.05, -0.05, -0.05), (0.05, 0.05, 0.05)),
        dt=2e-6,
        output_dir=out,
        materials=mats,
        gravity=(0, 0, -9.81),
        particles=[Particle("ball", 0.005, (0.001, 0.0, 0.0075), (0.0, 0.0, -0.5))],
        beams=[BeamSurface("rod", 0.002, 21, "rod", positions=x)],
        contacts=[ContactRule(("ball", "rod"), Contact("penalty", stiffness=1.41e7, restitution=0.8))],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()

    def exchange(t: float) -> None:
        y = x.copy()
        y[:, 2] = -1e-4 * np.sin(2000.0 * t) * (1 - (x[:, 0] / 0.02) ** 2)
        eng.write("rod", "surface_position", y)
        eng.write("rod", "surface_velocity", np.zeros_like(y))
        eng.write("rod", "surface_angular_velocity", np.zeros_like(y))
        eng.read("rod", "contact_force")
        eng.read("rod", "contact_moment")

    return eng, exchange


def case_shell(out: Path) -> tuple[LiggghtsEngine, callable]:
    """Case (b) and its exchange."""
    nodes, tris = plate(39, 0.06)  # 3042 triangles, 1600 nodes
    mats = {"grain": Material(1e6, 0.3, 2000.0, 0.5, 0.3), "alu": Material(7e10, 0.3, 2700.0, 0.5, 0.3)}
    spec = LiggghtsSpec(
        domain=Domain((-0.07, -0.07, -0.03), (0.07, 0.07, 0.05)),
        dt=1e-5,
        output_dir=out,
        materials=mats,
        gravity=(0, 0, -9.81),
        packs=[
            Pack(
                "grain",
                2000,
                BoxRegion((-0.05, -0.05, 0.0), (0.05, 0.05, 0.045)),
                radius=0.001,
                gap=0.2,
                seed=5,
                velocity=(0.0, 0.0, -0.5),
                arrangement="lattice",  # as the recorded timings
            )
        ],
        shells=[ShellSurface("sheet", nodes, tris, "alu")],
        contacts=[ContactRule(("grain", "sheet"), Contact("penalty", stiffness=2.98e2, restitution=0.5))],
        timestep_check=False,
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    eng.advance(5e-3)  # let the pack reach the plate

    def exchange(t: float) -> None:
        y = nodes.copy()
        y[:, 2] = -2e-3 * np.sin(50.0 * t) * (1 - (nodes[:, 0] / 0.06) ** 2)
        v = np.zeros_like(y)
        v[:, 2] = -2e-3 * 50.0 * np.cos(50.0 * t) * (1 - (nodes[:, 0] / 0.06) ** 2)
        eng.write("sheet", "surface_position", y)
        eng.write("sheet", "surface_velocity", v)
        eng.read("sheet", "contact_force")

    return eng, exchange


def measure(make, steps: int, ks: list[int]) -> dict[str, float]:
    """Microseconds per DEM step for each mode."""
    out = {}
    with tempfile.TemporaryDirectory() if COMM.rank == 0 else _Null() as tmp:
        tmp = COMM.bcast(tmp, root=0)
        eng, exchange = make(Path(tmp) / "run")
        dt = eng.spec.dt
        start = eng.save_state()  # every mode runs the same steps from the same state
        COMM.Barrier()
        t0 = time.perf_counter()
        eng.advance(steps * dt)
        COMM.Barrier()
        out["engine alone"] = (time.perf_counter() - t0) / steps * 1e6
        for k in ks:
            n = steps // k
            eng.restore_state(start)
            before = eng.lmp.timers()
            COMM.Barrier()
            t0 = time.perf_counter()
            for _ in range(n):
                exchange(eng.time + k * dt)
                eng.advance(k * dt)
            COMM.Barrier()
            out[f"exchange every {k}"] = (time.perf_counter() - t0) / (n * k) * 1e6
            after = eng.lmp.timers()
            for part in after:
                out[f"  of which (every {k}) {part}"] = (after[part] - before[part]) / (n * k) * 1e6
        eng.finalize()
    return out


class _Null:
    def __enter__(self):
        return None

    def __exit__(self, *a):
        return False


def main() -> None:
    """Run both cases and print."""
    quick = "--quick" in sys.argv
    results = {
        "(a) 1 particle + 21 beam spheres": measure(case_beam, 2000 if quick else 20000, [1, 10]),
        "(b) 2000 particles on 3042 deforming triangles": measure(
            case_shell, 100 if quick else 1000, [1, 10]
        ),
    }
    if COMM.rank == 0:
        print(f"LIGGGHTS adapter, {COMM.size} rank(s): microseconds per DEM step")
        for case, r in results.items():
            base = r["engine alone"]
            print(f"  {case}")
            for mode, us in r.items():
                if mode.startswith("  of which"):
                    print(f"      {mode.strip():<40s} {us:8.1f} us/step")
                else:
                    print(f"    {mode:<20s} {us:10.1f} us/step   x{us / base:6.2f} of engine alone")


if __name__ == "__main__":
    main()
