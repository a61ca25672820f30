# SPDX-License-Identifier: GPL-3.0-or-later
"""What sleeping structures and absent physics save: paper case 6.1 with a second, idle rod.

Scene: cases/rod_impact/case.yaml plus a second rod ``idle``, identical, 0.15 m beside the first
(out of the particle's reach for the whole run). Variants, each over the same window:

- ``sleep on`` (the default): the idle rod, at rest and out of reach, is not solved; the struck
  rod sleeps too until the particle comes near.
- ``sleep off`` (the baseline): every rod is solved every step.
- ``one rod``: the idle rod removed from the scene (the cost floor of sleeping).
- ``no dem``: the struck rod alone, without the DEM section (no LIGGGHTS instance is built): the
  set-up and step cost of a structures-only scene.

    docker/env.sh python3 benchmarks/bench_sleep.py [--end 1e-3]

Prints the set-up and time-loop seconds, the structure-stage seconds, the solves per rod, and the
largest difference of the struck rod's tip history from the ``sleep off`` baseline (the accuracy
cost of sleeping: zero expected, a sleeping rod at rest with zero load is what a solve returns).
"""

from __future__ import annotations

import argparse
import copy
import json
import tempfile
from pathlib import Path

import h5py
import numpy as np
import yaml

from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"


def scene(end: float, variant: str) -> dict:
    """The raw scene of one variant."""
    d = yaml.safe_load(CASE.read_text())
    d["time"]["end"] = end
    d["output"] = {"dir": "o", "every": 2.0e-5, "paraview": False}
    d["dem"]["domain"][0][1] = -0.2
    if variant in ("sleep on", "sleep off"):
        idle = copy.deepcopy(d["structures"][0])
        idle["name"] = "idle"
        idle["geometry"] = {"start": [0.0, -0.15, 0.0], "end": [0.0, -0.15, 0.5]}
        d["structures"].append(idle)
        c = copy.deepcopy(d["contact"][0])
        c["between"] = ["particle", "idle"]
        d["contact"].append(c)
    d["coupling"]["sleep"] = variant != "sleep off"
    if variant == "no dem":
        del d["dem"]
        del d["contact"]
        d["structures"][0]["loads"] = [{"at": "end", "force": [-100.0, 0.0, 0.0], "ramp": {"until": end}}]
    return d


def run(d: dict, out: Path) -> dict:
    """Run a scene; return its stage timings, the struck rod's tip history and the solve counts."""
    sim = build(parse_scene(d), yaml.safe_dump(d), out, CASE.parent)
    try:
        sim.run()
    finally:
        sim.finalize()
    with h5py.File(out / "results.h5", "r") as f:
        t = json.loads(f.attrs["timings"])
        x0 = f["structures/rod/reference_position"][()]
        tip = f["structures/rod/displacement"][:, int(np.argmax(x0[:, 2])), :]
        solves = json.loads(f.attrs["structure_solves"])
    return {"timings": t, "tip": tip, "solves": solves}


def main() -> None:
    """Run the four variants and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end", type=float, default=1.0e-3, help="simulated time [s]")
    args = ap.parse_args()
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        for v in ("sleep off", "sleep on", "one rod", "no dem"):
            res[v] = run(scene(args.end, v), Path(tmp) / v.replace(" ", "_"))
    base = res["sleep off"]
    print(f"case 6.1 + an idle rod, {round(args.end / 2e-6)} steps of 2e-6 s (baseline: sleep off)")
    print(
        f"{'variant':<10}{'setup [s]':>10}{'loop [s]':>10}{'structure [s]':>15}{'vs baseline':>13}"
        "  solves, tip diff"
    )
    for v, r in res.items():
        t = r["timings"]
        diff = "" if v == "no dem" else f"{np.max(np.abs(r['tip'] - base['tip'])):.3g} m"
        print(
            f"{v:<10}{t['setup']:>10.3f}{t['wall']:>10.3f}{t['structure']:>15.3f}"
            f"{t['wall'] / base['timings']['wall']:>12.2f}x  {r['solves']}, {diff}"
        )


if __name__ == "__main__":
    main()
