# SPDX-License-Identifier: GPL-3.0-or-later
"""What sleeping costs in accuracy: nothing. Case 6.1 plus an idle rod out of the particle's reach.

benchmarks/bench_sleep.py measures what it saves (observed: 0.59x the time loop of sleep off).
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene

pytestmark = pytest.mark.engine
CASE = Path(__file__).resolve().parents[2] / "cases" / "rod_impact" / "case.yaml"


def _run(out: Path, sleep: bool) -> tuple[np.ndarray, dict]:
    d = yaml.safe_load(CASE.read_text())
    d["time"]["end"] = 3.0e-4
    d["output"] = {"dir": "o", "every": 2.0e-6, "paraview": False}
    d["dem"]["domain"][0][1] = -0.2
    idle = copy.deepcopy(d["structures"][0])
    idle["name"] = "idle"
    idle["geometry"] = {"start": [0.0, -0.15, 0.0], "end": [0.0, -0.15, 0.5]}
    d["structures"].append(idle)
    d["contact"].append(dict(d["contact"][0], between=["particle", "idle"]))
    d["coupling"]["sleep"] = sleep
    sim = build(parse_scene(d), yaml.safe_dump(d), out, CASE.parent)
    try:
        sim.run()
    finally:
        sim.finalize()
    with h5py.File(out / "results.h5", "r") as f:
        return f["structures/rod/displacement"][()], json.loads(f.attrs["structure_solves"])


def test_sleeping_changes_nothing_but_the_solves(tmp_path):
    u_on, solves_on = _run(tmp_path / "on", True)
    u_off, solves_off = _run(tmp_path / "off", False)
    assert solves_off == {"rod": 150, "idle": 150}
    # the idle rod is never solved; the struck rod sleeps until the particle is within reach
    # (2 steps of travel of its contact sphere: from step 40 of the 42 before contact)
    assert solves_on["idle"] == 0 and 100 < solves_on["rod"] < 150, solves_on
    # bitwise: a rod at rest under zero load is what a solve would return
    assert np.array_equal(u_on, u_off), np.max(np.abs(u_on - u_off))
