# SPDX-License-Identifier: GPL-3.0-or-later
"""What particle inflow and outflow cost per step: an inlet and an outlet against all from the start.

Scene: tests/flows/scenes/inflow.yaml with a stream of ``--rate`` spheres/s (radius 2 mm, 2 m/s
down from a 4 cm square at z = 0.09 m) and its outlet below z = 0.04 m, for ``--end`` seconds.
Baseline: the same scene without inlet and outlet, holding from the start as many spheres as the
stream holds at its end (a pack in the stream's volume, falling at 2 m/s; the domain reaches down
to z = -0.2 m so that none leaves), so both steps touch the same number of particles at the end;
the stream holds fewer before (it fills up in ~0.02 s), so the ratio understates the overhead.

    docker/env.sh python3 benchmarks/bench_inflow.py [--rate 10000] [--end 0.05] [--repeat 3]

Prints, for each variant, the median over ``--repeat`` runs of the time loop's seconds per coupling
step (one DEM step each, output every end / 5, no ParaView), and the ratio stream / baseline.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import yaml

from gipsy_cosim import api

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "tests" / "flows" / "scenes" / "inflow.yaml"


def _scene(rate: float, end: float, count: int | None) -> dict:
    d = yaml.safe_load(SCENE.read_text())
    d["time"]["end"] = end
    d["output"] = {"every": end / 5, "paraview": "none"}
    d["dem"]["inlets"][0]["rate"] = rate
    if count is not None:  # the baseline: a pack in the stream's volume, no inlet, no outlet
        d["dem"].pop("inlets")
        d["dem"].pop("outlets")
        d["dem"]["domain"][0][2] = -0.2  # they fall ~0.11 m in 0.05 s: all stay in the domain
        d["dem"]["particles"] = [{
            "material": "glass", "radius": 0.002, "count": count, "velocity": [0.0, 0.0, -2.0],
            "region": {"box": [[-0.02, -0.02, 0.042], [0.02, 0.02, 0.09]]}, "seed": 3,
        }]
    return d


def _time(scene: dict) -> tuple[float, int, int]:
    """(seconds per step of the time loop, steps, particles at the end)."""
    with tempfile.TemporaryDirectory() as tmp, api.simulate(scene, None, Path(tmp) / "o") as sim:
        sim.start()
        t0 = time.perf_counter()
        sim.run()
        wall = time.perf_counter() - t0
        n = len(sim.particle_frame().raw.ids)
        steps = sim.step_index
    return wall / steps, steps, n


def main() -> None:
    """Time both variants and print them."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=10000.0)
    ap.add_argument("--end", type=float, default=0.05)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    stream = [_time(_scene(a.rate, a.end, None)) for _ in range(a.repeat)]
    n_end = stream[0][2]
    base = [_time(_scene(a.rate, a.end, n_end)) for _ in range(a.repeat)]
    s = statistics.median(x[0] for x in stream)
    b = statistics.median(x[0] for x in base)
    print(f"steps {stream[0][1]}, particles at the end: stream {n_end}, baseline {base[0][2]}")
    print(f"stream (inlet + outlet)   {s * 1e6:9.1f} us/step  (median of {a.repeat})")
    print(f"baseline (all from start) {b * 1e6:9.1f} us/step  (median of {a.repeat})")
    print(f"ratio stream / baseline   {s / b:9.3f}")


if __name__ == "__main__":
    main()
