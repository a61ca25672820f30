# SPDX-License-Identifier: GPL-3.0-or-later
"""Nothing to couple: long DEM runs between events give the per-step results (gipsy_cosim.free_run).

The DEM-only pile (40 glass spheres with friction, pair and floor contacts) is run twice through
the real LIGGGHTS: step by step (long runs switched off) and in long runs. The DEM takes the same
steps in both; LIGGGHTS' ``run N pre no`` repeats N ``run 1 pre no`` exactly here, so every
dataset of results.h5 (frames, energies, the per-step /history rows) must agree bit for bit
(tolerance 0). A run with a probe keeps per-step stepping.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from gipsy_cosim import simulate
from gipsy_cosim.free_run import FreeRun

PILE = Path(__file__).parents[1] / "robustness" / "scenes" / "pile.yaml"


def _datasets(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def _run(out: Path, free: bool, monkeypatch, overrides=None) -> tuple[dict, dict]:
    with monkeypatch.context() as m:
        if not free:
            m.setattr(FreeRun, "possible", lambda self: False)
        sim = simulate(PILE, overrides, out_dir=out)
        with sim:
            sim.run()
        counts = {"runs": sim._free.runs, "steps": sim._free.steps, "index": sim.step_index}
    return _datasets(out / "results.h5"), counts


@pytest.mark.engine
def test_long_runs_repeat_per_step_stepping_bitwise(tmp_path, monkeypatch):
    a, ca = _run(tmp_path / "per_step", False, monkeypatch)
    b, cb = _run(tmp_path / "long", True, monkeypatch)
    assert ca["runs"] == 0
    n = cb["index"]
    assert n == ca["index"] == 440
    assert cb["runs"] == 11 and cb["steps"] == n  # one long run up to each of the 11 frames (every 40 steps)
    assert sorted(a) == sorted(b)
    assert a["history/step"].shape[0] == n + 1  # every step has its row, the long runs' included
    np.testing.assert_array_equal(b["history/step"], np.arange(n + 1))
    for name in a:
        assert a[name].dtype == b[name].dtype and a[name].tobytes() == b[name].tobytes(), name


SINGLE = """
name: drop
time: {dt: 2.0e-6, end: 2.0e-4}
output: {dir: out, every: 4.0e-5}
dem:
  domain: [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.06]]
  gravity: [0.0, 0.0, -9.81]
  materials:
    glass: {young: 1.0e8, poisson: 0.25, density: 2500.0, restitution: 0.6, friction: 0.5}
  particles:
    - {material: glass, radius: 0.002, position: [0.0, 0.0, 0.01], velocity: [0.0, 0.0, -1.0]}
  walls:
    - {plane: true, point: [0.0, 0.0, 0.0005], normal: [0.0, 0.0, 1.0], material: glass}
probes:
  p1: {particle: 1}
"""


@pytest.mark.engine
def test_probes_keep_per_step_stepping(tmp_path):
    scene = tmp_path / "drop.yaml"
    scene.write_text(SINGLE)
    sim = simulate(scene, out_dir=tmp_path / "out")
    with sim:
        sim.run()
        assert sim._free.runs == 0 and sim.step_index == 100
    d = _datasets(tmp_path / "out" / "results.h5")
    assert d["probes/p1/position"].shape == (101, 3)  # a row at every step


@pytest.mark.engine
def test_asleep_structure_long_runs_repeat_per_step_stepping(tmp_path, monkeypatch):
    """Case 6.1's first steps: the rod sleeps (at rest, the particle out of reach) until the
    particle comes near; those steps go in long runs (the multirate reach test for their number,
    safety 2), the rest step by step. Nothing touches the rod in a long run, so results.h5 is
    bit for bit that of per-step stepping (tolerance 0)."""
    case = Path(__file__).parents[2] / "cases" / "rod_impact" / "case.yaml"
    over = ["time.end=1.0e-4", "output.every=2.0e-5"]  # 50 steps, the impact at about step 40

    def run(out: Path, free: bool) -> tuple[dict, int]:
        with monkeypatch.context() as m:
            if not free:
                m.setattr(FreeRun, "possible", lambda self: False)
            sim = simulate(case, over, out_dir=out)
            with sim:
                sim.run()
                runs = sim._free.runs
                assert sim.coupling.macro_contacts == 0  # no long run ended with a contact load
        return _datasets(out / "results.h5"), runs

    a, runs_a = run(tmp_path / "per_step", False)
    b, runs_b = run(tmp_path / "long", True)
    assert runs_a == 0 and runs_b >= 1
    assert float(np.abs(a["history/rod/contact_force"]).max()) > 0.0  # the impact is in the window
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name
