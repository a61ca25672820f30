# SPDX-License-Identifier: GPL-3.0-or-later
"""Iterations per step and cost of IQN-ILS against Aitken (and explicit relaxation) on heavy-on-light scenes.

Scenes (each over a window of its own run, the same for every method):

- ``cantilever``: tests/coupling/scenes/heavy_on_cantilever.yaml, a 3.77 kg ball resting on the tip
  of a 0.123 kg cantilever (mass ratio 30.6);
- ``plate``: tests/coupling/scenes/heavy_on_plate.yaml, a 2.18 kg ball thrown at a 0.312 kg clamped
  plate (ratio 7);
- ``case 6.2``: cases/grains_on_shell/case_reduced.yaml (the reduced paper case 6.2), where the
  shell carries grains lighter than itself.

Methods: ``iqn-ils`` and ``aitken`` with 50 iterations to 1e-8, and ``explicit`` (one pass per step
with the scene's own relaxation; the baseline cost of a step). Prints, per scene and method, the
mean iterations per step, the unconverged steps, the steps run, the loop and structure-stage
times, the loop time per step, and its ratio to the explicit run's (per step: an explicit run that
blows up stops early).

    docker/env.sh python3 benchmarks/bench_iqn.py [--scenes cantilever plate case62] [--end-scale 1]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import h5py
import yaml

from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = {
    "cantilever": (ROOT / "tests" / "coupling" / "scenes" / "heavy_on_cantilever.yaml", 0.035),
    "plate": (ROOT / "tests" / "coupling" / "scenes" / "heavy_on_plate.yaml", 0.02),
    "case62": (ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml", 0.12),  # the grains land at 0.1 s
}
METHODS = ("explicit", "aitken", "iqn-ils")


def scene(path: Path, end: float | None, method: str) -> dict:
    """The raw scene of one method over the window ``end`` (None: the scene's own)."""
    d = yaml.safe_load(path.read_text())
    if end is not None:
        d["time"]["end"] = end
    d["output"] = {**d.get("output", {}), "paraview": False}
    c = d.setdefault("coupling", {})
    if method == "explicit":
        c["iterations"] = 1
        if c.get("relaxation") in ("aitken", "iqn-ils"):
            c["relaxation"] = "none"
    else:
        c.update(iterations=50, tolerance=1e-8, relaxation=method)
    return d


def run(d: dict, base: Path, out: Path) -> dict:
    """Run a scene; return its timings, iteration counts and how it ended."""
    sim = build(parse_scene(d), yaml.safe_dump(d), out, base)
    ended = "ok"
    try:
        sim.run()
    except Exception as exc:  # a blow-up of the explicit scheme is a result here, not a failure
        ended = type(exc).__name__
    finally:
        sim.finalize()
    with h5py.File(out / "results.h5", "r") as f:
        t = json.loads(f.attrs["timings"])
        steps = max(len(f["time"]) - 1, 1)
        return {
            "ended": ended,
            "loop": sum(v for k, v in t.items() if k not in ("setup", "wall")),
            "structure": t.get("structure", 0.0),
            "iterations": float(f.attrs.get("iterations_total", 0)) / max(sim.coupling.step_index, 1),
            "unconverged": int(f.attrs.get("unconverged_steps", 0)),
            "frames": steps,
            "steps": max(sim.coupling.step_index, 1),
        }


def main() -> None:
    """Run every scene with every method and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), choices=list(SCENES))
    ap.add_argument("--end-scale", type=float, default=1.0, help="factor on each scene's window")
    args = ap.parse_args()
    print(f"{'scene':12s} {'method':9s} {'it/step':>8s} {'unconv':>7s} {'steps':>6s} {'loop [s]':>9s} "
          f"{'struct [s]':>10s} {'ms/step':>8s} {'x explicit':>10s}  ended")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            path, end = SCENES[name]
            end = None if end is None else end * args.end_scale
            base = None
            for m in METHODS:
                r = run(scene(path, end, m), path.parent, Path(tmp) / f"{name}-{m}")
                per_step = r["loop"] / r["steps"]
                base = base or per_step  # the explicit step's cost (it may stop early: per step)
                print(f"{name:12s} {m:9s} {r['iterations']:8.2f} {r['unconverged']:7d} {r['steps']:6d} "
                      f"{r['loop']:9.2f} {r['structure']:10.2f} {1e3 * per_step:8.2f} "
                      f"{per_step / base:10.2f}  {r['ended']}", flush=True)


if __name__ == "__main__":
    main()
