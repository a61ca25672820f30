# SPDX-License-Identifier: GPL-3.0-or-later
"""A restart with an inlet and an outlet at work repeats the continuous run (real ``gipsy run``).

2T continuously against T + restart + T (T = 1250 steps: by then the inlet has inserted at least
50 spheres and the outlet has removed some). The restart builds a fresh LIGGGHTS without any of them, creates
the spheres of the checkpoint with their tags and removes nothing else (no scene particles), puts
the inlet's books back (inserted count, batch number, next batch time), and the insertion is a
pure function of the seed and the batch number: the same spheres follow. Compared by id: every
particle's position, velocity and spin within 1e-12 relative, for the reason given in
tests/robustness/test_restart.py (contact sums in another order after the fresh re-neighbour;
observed here: 0, bitwise), and results.h5's flows books and particle rows equal.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from gipsy_cosim import statefile
from tests.support.processes import gipsy

SCENE = Path(__file__).parent / "scenes" / "inflow.yaml"
# stop given: its default, time.end, would differ between the runs (and with it the inlet's count)
ARGS = ["--set", "output.paraview=none", "--set", "dem.inlets.0.stop=0.05", "--quiet"]


def _run(*args: str) -> None:
    r = gipsy("run", *args, *ARGS)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Traceback" not in r.stderr


def _dem(path: Path, step: int):
    return statefile.load(path / "checkpoints" / f"step_{step:08d}" / "dem.npz")


def _h5(path: Path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path / "results.h5", "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


@pytest.mark.engine
def test_restart_with_inflow_repeats_the_continuous_run(tmp_path):
    whole, split = tmp_path / "whole", tmp_path / "split"
    _run(str(SCENE), "--out", str(whole), "--set", "time.end=0.05", "--checkpoint-every", "1250")
    _run(str(SCENE), "--out", str(split), "--set", "time.end=0.025", "--checkpoint-every", "1250")
    r = gipsy("run", str(SCENE), "--restart", str(split), "--set", "time.end=0.05", "--checkpoint-every",
              "1250", *ARGS)
    assert r.returncode == 0, r.stderr[-3000:]
    at = _dem(split, 1250)
    # the restart is amid both: 2000/s x 0.025 s = 50 in by then (at least), some out already
    assert np.asarray(at.flows["inlets"])[0, 0] >= 50 and np.asarray(at.flows["out_count"])[0] > 0
    a, b = _dem(whole, 2500), _dem(split, 2500)
    assert np.array_equal(a.particles.ids, b.particles.ids)
    assert len(a.particles.ids) < 100, "the outlet removed spheres after the restart"
    worst = 0.0
    for k in ("position", "velocity", "spin"):
        x, y = np.asarray(getattr(a.particles, k)), np.asarray(getattr(b.particles, k))
        worst = max(worst, float(np.abs(x - y).max()) / max(float(np.abs(x).max()), 1e-300))
    print(f"restart with inflow: particles differ by {worst:.3g} relative")
    assert worst <= 1e-12
    for key in ("reserved", "inlets", "out_count", "out_mass", "energy"):
        assert np.array_equal(np.asarray(a.flows[key]), np.asarray(b.flows[key])), key
    fa, fb = _h5(whole), _h5(split)
    for name, val in fa.items():
        if name.startswith(("flows", "particles", "time")):
            assert np.array_equal(val, fb[name], equal_nan=True), f"results.h5 {name} differs"
