# SPDX-License-Identifier: GPL-3.0-or-later
"""The coupling manager's own per-step Python on case 6.1, with the engines' compiled work taken out.

Case 6.1 is stepped ``--warm`` coupling steps as it is (the rod awake, in contact or vibrating),
then timed for ``--steps`` steps twice, alternating ``--repeat`` times:

- ``coupled``: the step as it is (engines included), the baseline beside;
- ``python only``: the same step with the rod's solve (``BeamModel.step``) and LIGGGHTS' coupled
  advance (the helper's ``gh_coupled_advance``) replaced by no-ops: what is left is the manager,
  the bound exchanges, the stage timers and the adapters' Python around the compiled calls.

The second figure is the per-step floor that Python puts on a coupled step (the state no longer
changes once the engines are no-ops, so every step takes the same path: the rod awake, no
contact). Medians of the repetitions, wall time per step.

    docker/env.sh python3 benchmarks/bench_manager_python.py --steps 20000 --repeat 5

Measured (--steps 4000 --repeat 3, three runs alternated with the code before the per-step cuts
of the manager, the bound exchanges and the beam's point maps; load 1.8-3 on 2 cores): python only
0.081-0.084 -> 0.051-0.052 ms per step, coupled 0.187-0.191 -> 0.152 ms.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="cases/rod_impact/case.yaml")
    ap.add_argument("--warm", type=int, default=300)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(args.case, [])
    with tempfile.TemporaryDirectory() as tmp:
        sim = build(scene, scene_to_yaml(raw), Path(tmp), Path(args.case).parent)
        try:
            c = sim.coupling
            c.initialize()
            for _ in range(args.warm):
                c.step()
            model = c.links[0].participant._ensure()
            lmp = sim.dem._require()
            real_step, real_helper = model.step, lmp.helper

            class _NoAdvance:
                """The helper with its coupled advance a no-op (everything else passes through)."""

                def __getattr__(self, name: str) -> object:
                    return getattr(real_helper, name)

                @staticmethod
                def gh_coupled_advance(*_: object) -> int:
                    return 0

            def timed(n: int) -> float:
                t0 = time.perf_counter()
                for _ in range(n):
                    c.step()
                return (time.perf_counter() - t0) / n

            full, bare = [], []
            for _ in range(args.repeat):
                full.append(timed(args.steps))
                model.step, lmp.helper = (lambda: None), _NoAdvance()
                try:
                    bare.append(timed(args.steps))
                finally:
                    model.step, lmp.helper = real_step, real_helper
        finally:
            sim.finalize()
    med_full, med_bare = statistics.median(full), statistics.median(bare)
    print(f"{args.case}: {args.steps} steps x {args.repeat} (after {args.warm}), medians per step")
    print(f"  coupled (engines included)   {med_full * 1e3:8.4f} ms")
    share = 100 * med_bare / med_full
    print(f"  python only (engines no-ops) {med_bare * 1e3:8.4f} ms  ({share:.0f} % of coupled)")


if __name__ == "__main__":
    main()
