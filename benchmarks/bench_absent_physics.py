# SPDX-License-Identifier: GPL-3.0-or-later
"""No cost for physics the scene does not have: ``gipsy run``'s builder against the engine alone.

Two scenes, each run twice over the same steps:

- particles only: tests/robustness/scenes/pile.yaml (40 spheres, a floor, gravity), through
  :func:`gipsy_cosim.run.build` + ``run`` (the baseline: the LIGGGHTS engine of the same scene,
  made from the DEM plan of :class:`gipsy_cosim.assembly.Assembly`, stepped alone with ``advance(dt)``);
- structures only: case 6.1's rod without its ``dem`` section, a tip load, through ``gipsy run``
  (the baseline: the same :class:`~gipsy_dolfinx.beam_structure.BeamStructure`
  stepped alone).

``gipsy run`` writes results (one frame per ``--every`` steps) and checks stability each step;
the rest of what it adds is what the scene has: tests/studies/test_absent_physics.py asserts
that no structure, DEM engine, gravity, drag or wall fix is built for a scene without it.

    docker/env.sh python3 benchmarks/bench_absent_physics.py [--steps 2000]

Observed (2000 steps, 1 rank): particles only 0.039 s alone, 0.171 s through gipsy run (4.4x,
~66 us per step of driver: output, stability monitor, coupling bookkeeping; nothing of a
structure); structures only 3.39 s alone, 5.12 s through gipsy run (1.51x, ~0.9 ms per step of
driver on top of the beam's ~1.7 ms; no LIGGGHTS instance). A profile of the structures-only
run (1000 steps) puts it in: the energy forms compiled at the first frame (0.45 s, once), and the
coupling still reading position, velocity and angular velocity of the rod every step (0.31 s)
although no DEM engine consumes them -- a cost for absent physics left to the coupling's owner.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml
from mpi4py import MPI

from gipsy_cosim.assembly import Assembly
from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene
from gipsy_dolfinx.beam_plugin import beam_spec
from gipsy_dolfinx.beam_structure import BeamStructure

ROOT = Path(__file__).resolve().parents[1]
PILE = ROOT / "tests" / "robustness" / "scenes" / "pile.yaml"
ROD = ROOT / "cases" / "rod_impact" / "case.yaml"


def pile(steps: int, every: int) -> dict:
    """The particles-only scene."""
    d = yaml.safe_load(PILE.read_text())
    dt = d["time"]["dt"]
    d["time"]["end"] = steps * dt
    d["output"] = {"dir": "o", "every": every * dt, "paraview": False}
    return d


def rod(steps: int, every: int) -> dict:
    """The structures-only scene."""
    d = yaml.safe_load(ROD.read_text())
    del d["dem"], d["contact"]
    dt = d["time"]["dt"]
    d["time"]["end"] = steps * dt
    d["output"] = {"dir": "o", "every": every * dt, "paraview": False}
    d["structures"][0]["loads"] = [{"at": "end", "force": [-100.0, 0.0, 0.0], "ramp": {"until": steps * dt}}]
    return d


def through_gipsy_run(d: dict, base: Path, out: Path) -> tuple[float, float, str]:
    """(setup, loop) seconds of build + run, and what was built."""
    t0 = time.perf_counter()
    sim = build(parse_scene(d), yaml.safe_dump(d), out, base)
    t1 = time.perf_counter()
    try:
        sim.run()
    finally:
        t2 = time.perf_counter()
        built = f"dem={'yes' if sim.dem is not None else 'no'}, structures={len(sim.structures)}"
        sim.finalize()
    return t1 - t0, t2 - t1, built


def dem_alone(d: dict, base: Path, out: Path) -> tuple[float, float]:
    """(setup, loop) seconds of the scene's LIGGGHTS engine stepped alone."""
    scene = parse_scene(d)
    t0 = time.perf_counter()
    scene = scene.model_copy(update={"structures": []})  # the DEM without any structure
    eng = Assembly(scene, base, out).dem.build(MPI.COMM_WORLD, {})
    t1 = time.perf_counter()
    for _ in range(scene.n_steps):
        eng.advance(scene.time.dt)
    t2 = time.perf_counter()
    eng.finalize()
    return t1 - t0, t2 - t1


def beam_alone(d: dict) -> tuple[float, float]:
    """(setup, loop) seconds of the scene's beam stepped alone."""
    scene = parse_scene(d)
    t0 = time.perf_counter()
    b = BeamStructure(beam_spec(scene, 0), MPI.COMM_WORLD, dt=scene.time.dt)
    b.initialize()
    t1 = time.perf_counter()
    for _ in range(scene.n_steps):
        b.advance(scene.time.dt)
    t2 = time.perf_counter()
    b.finalize()
    return t1 - t0, t2 - t1


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--every", type=int, default=100, help="output frame every this many steps")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="gipsy_absent_"))
    beam_alone(rod(2, 1))  # JIT cache warm for both rod runs
    rows = []
    d = pile(a.steps, a.every)
    s_run, l_run, built = through_gipsy_run(d, PILE.parent, tmp / "pile_run")
    s_alone, l_alone = dem_alone(d, PILE.parent, tmp / "pile_alone")
    rows += [("particles only", "engine alone", s_alone, l_alone, l_alone, "liggghts"),
             ("particles only", "gipsy run", s_run, l_run, l_alone, built)]
    d = rod(a.steps, a.every)
    s_run, l_run, built = through_gipsy_run(d, ROD.parent, tmp / "rod_run")
    s_alone, l_alone = beam_alone(d)
    rows += [("structures only", "engine alone", s_alone, l_alone, l_alone, "beam"),
             ("structures only", "gipsy run", s_run, l_run, l_alone, built)]
    print(f"{a.steps} steps, output every {a.every}")
    print(f"{'scene':>16} {'driver':>13} {'setup [s]':>9} {'loop [s]':>9} {'x alone':>8}  built")
    for scene, drv, s, lp, base, b in rows:
        print(f"{scene:>16} {drv:>13} {s:9.3f} {lp:9.3f} {lp / base:8.2f}  {b}")


if __name__ == "__main__":
    main()
