# SPDX-License-Identifier: GPL-3.0-or-later
"""Where the time of a coupled run goes: N coupling steps of a case under cProfile.

Prints the stage timers (structure, DEM, exchange, coupling) and the functions with the largest
own time and cumulative time, as the profile behind the figures of ``gipsy bench``.

    docker/env.sh python3 benchmarks/profile_case.py cases/grains_on_shell/case.yaml --steps 10
    docker/env.sh python3 benchmarks/profile_case.py cases/rod_impact/case.yaml --steps 1000
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import tempfile
from pathlib import Path


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--top", type=int, default=25)
    args = ap.parse_args()

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(args.case, args.set)
    with tempfile.TemporaryDirectory() as tmp:
        sim = build(scene, scene_to_yaml(raw), Path(tmp), Path(args.case).parent)
        try:
            sim.coupling.initialize()
            prof = cProfile.Profile()
            prof.enable()
            for _ in range(args.steps):
                sim.coupling.step()
            prof.disable()
        finally:
            sim.finalize()
    print(sim.timers.summary())
    for key in ("tottime", "cumulative"):
        s = io.StringIO()
        pstats.Stats(prof, stream=s).sort_stats(key).print_stats(args.top)
        print(f"--- by {key}")
        print("\n".join(line[:160] for line in s.getvalue().splitlines()[6:]))


if __name__ == "__main__":
    main()
