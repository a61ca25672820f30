# SPDX-License-Identifier: GPL-3.0-or-later
"""Case 6.1's plain staggered step in compiled chunks (gipsy_cosim.fused) beside the step-by-step path.

Case 6.1 is stepped ``--warm`` coupling steps (the rod awake), then ``--steps`` steps are timed
alternately ``--repeat`` times: in chunks of ``--chunk`` steps (``StaggeredCoupling.steps``, as
``gipsy run`` takes them between frames and monitor checks) and one by one
(``StaggeredCoupling.step``, the baseline), in the same process on the same trajectory. Medians per
step: the wall and each stage (structure, DEM, exchange, manager).

    docker/env.sh python3 benchmarks/bench_fused.py --steps 2000 --repeat 5 --chunk 5

Measured (--steps 2000 --repeat 5, load 4.7-5.5 on 2 cores; each column its own median): chunks
of 5 0.202 ms per step (structure 0.156, DEM 0.018, exchange 0.001, manager 0.010) against 0.393
step by step (0.203, 0.065, 0.028, 0.105); chunks of 1000 0.168 (0.145, 0.017, 0.001, 0.004)
against 0.417. cases/rod_impact/README.md has the `gipsy bench` figures.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

_STAGES = ("structure", "dem", "exchange", "coupling")


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="cases/rod_impact/case.yaml")
    ap.add_argument("--warm", type=int, default=300)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--chunk", type=int, default=5)
    args = ap.parse_args()

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(args.case, [])
    rows: dict[str, list[dict[str, float]]] = {"chunks": [], "step by step": []}
    with tempfile.TemporaryDirectory() as tmp:
        sim = build(scene, scene_to_yaml(raw), Path(tmp), Path(args.case).parent)
        try:
            c = sim.coupling
            c.initialize()
            for _ in range(args.warm):
                c.step()

            def timed(chunked: bool) -> dict[str, float]:
                t = sim.timers.seconds
                before = {s: t[s] for s in _STAGES}
                t0 = time.perf_counter()
                n = 0
                while n < args.steps:
                    if chunked:
                        n += c.steps(min(args.chunk, args.steps - n))
                    else:
                        c.step()
                        n += 1
                wall = time.perf_counter() - t0
                return {"wall": wall / n} | {s: (t[s] - before[s]) / n for s in _STAGES}

            for _ in range(args.repeat):
                rows["chunks"].append(timed(True))
                rows["step by step"].append(timed(False))
            taken = c.chunk.taken if c.chunk else 0
        finally:
            sim.finalize()
    print(f"{args.case}: {args.steps} steps x {args.repeat} (after {args.warm}), chunks of {args.chunk}, "
          f"{taken} steps in chunks; medians in ms per step")
    print(f"  {'':<14}{'wall':>9}" + "".join(f"{s:>11}" for s in _STAGES))
    for name, runs in rows.items():
        med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
        print(f"  {name:<14}{med['wall'] * 1e3:9.4f}" + "".join(f"{med[s] * 1e3:11.4f}" for s in _STAGES))


if __name__ == "__main__":
    main()
