# SPDX-License-Identifier: GPL-3.0-or-later
"""The DEM side of a coupling step: separate write/read calls against the bound exchange.

Case 6.1's DEM (1 particle, the rod's 21 contact spheres; LIGGGHTS through the adapter), one DEM
step per coupling step, each mode from the same saved state over the same moving-rod targets:

- ``engine alone``: ``advance(dt)`` every step, the rod never written (gipsy bench's DEM alone);
- ``write/read``: per step three ``write`` calls (positions, velocities, spins), ``advance`` and
  two ``read`` calls (force, moment): the exchange before the bound path;
- ``bound``: the targets copied into the bound arrays (what the structure's solve does to the
  manager's buffers) and one ``advance_bound`` call: the helper takes them, runs the step and
  writes the loads back.

Medians of ``--repeat`` interleaved repetitions, in wall and in process CPU time (a shared machine
inflates wall time), per step and as ratios to the engine alone of the same repetition.

    docker/env.sh python3 benchmarks/bench_bound_exchange.py [--steps 5000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import BeamSurface, Contact, ContactRule, Domain, LiggghtsSpec, Material, Particle


def rod_engine(out: Path) -> tuple[LiggghtsEngine, np.ndarray]:
    """Case 6.1's DEM: the particle 5 mm from a 21-sphere rod."""
    mats = {
        "particle": Material(1e10, 0.45, 1300.0, 1.0, 0.0),
        "rod": Material(2.1e11, 0.3, 8000.0, 1.0, 0.0),
    }
    z = np.linspace(0.0, 0.5, 21)
    x = np.column_stack([np.zeros(21), np.zeros(21), z])
    spec = LiggghtsSpec(
        domain=Domain((-0.3, -0.1, -0.05), (0.7, 0.1, 0.6)),
        dt=2e-6,
        output_dir=out,
        materials=mats,
        gravity=(0.0, 0.0, 0.0),
        particles=[Particle("particle", 0.01, (0.04, 0.0, 0.45), (-60.0, 0.0, 0.0))],
        beams=[BeamSurface("rod", 0.025, 21, "rod", positions=x)],
        contacts=[ContactRule(("particle", "rod"), Contact("penalty", stiffness=1.41e7, restitution=1.0))],
        timestep_check=False,
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    return eng, x


def main() -> None:
    """Run the three modes and print."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n = args.steps
    with tempfile.TemporaryDirectory() as tmp:
        eng, x0 = rod_engine(Path(tmp) / "run")
        dt = eng.spec.dt
        # moving-rod targets (a bending mode of 0.35 mm), cycled
        shape = (x0[:, 2] / 0.5) ** 2
        targets = []
        for j in range(64):
            x = x0.copy()
            x[:, 0] = -3.5e-4 * np.sin(0.1 * j) * shape
            v = np.zeros_like(x)
            v[:, 0] = -3.5e-4 * 0.1 / dt * np.cos(0.1 * j) * shape
            targets.append((x, v, np.zeros_like(x)))
        bx, bv, bw, bf, bm = (np.zeros_like(x0) for _ in range(5))
        bx[...] = x0
        eng.bind("rod", bx, bv, bw, bf, bm)
        flags = np.ones(1, dtype=np.intc)
        start = eng.save_state()

        def alone() -> None:
            for _ in range(n):
                eng.advance(dt)

        def separate() -> None:
            for i in range(n):
                x, v, w = targets[i % 64]
                eng.write("rod", "surface_position", x)
                eng.write("rod", "surface_velocity", v)
                eng.write("rod", "surface_angular_velocity", w)
                eng.advance(dt)
                eng.read("rod", "contact_force")
                eng.read("rod", "contact_moment")

        def bound() -> None:
            for i in range(n):
                x, v, w = targets[i % 64]
                bx[...] = x
                bv[...] = v
                bw[...] = w
                eng.advance_bound(dt, flags)

        modes = {"engine alone": alone, "write/read": separate, "bound": bound}
        res: dict[str, list[tuple[float, float]]] = {m: [] for m in modes}
        for _ in range(args.repeat):
            for name, fn in modes.items():
                eng.restore_state(start)
                t0, c0 = time.perf_counter(), time.process_time()
                fn()
                res[name].append((time.perf_counter() - t0, time.process_time() - c0))
        eng.finalize()
    print(f"DEM side of case 6.1, {n} coupling steps of one DEM step, median of {args.repeat}; "
          f"load {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"  {'mode':<14}{'wall us/step':>14}{'CPU us/step':>13}{'wall / alone':>14}{'CPU / alone':>13}")
    for name in modes:
        w = statistics.median(r[0] for r in res[name])
        c = statistics.median(r[1] for r in res[name])
        rw = statistics.median(a[0] / b[0] for a, b in zip(res[name], res["engine alone"], strict=True))
        rc = statistics.median(a[1] / b[1] for a, b in zip(res[name], res["engine alone"], strict=True))
        print(f"  {name:<14}{1e6 * w / n:>14.1f}{1e6 * c / n:>13.1f}{rw:>14.3f}{rc:>13.3f}")


if __name__ == "__main__":
    main()
