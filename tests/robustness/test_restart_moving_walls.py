# SPDX-License-Identifier: GPL-3.0-or-later
"""A restart amid moving walls repeats the continuous run (real ``gipsy run``, subprocesses).

Scene ``scenes/wiggle_turn.yaml``: spheres riding a wiggling floor (a plane, LIGGGHTS' viblin) and a
turntable (an STL, LIGGGHTS' rotate), all in contact at the restart (step 500 of 1000). The restarted
engine writes each moving wall where LIGGGHTS had moved it after those 500 DEM steps
(``gipsy_liggghts.wall_motion.engine_pose``: the same increments summed in numpy) and starts its move
fix with the motion's phase at that time. Tolerance 1e-11 relative on positions, velocities and
spins by particle id (measured 3e-13): the start pose is the engine's to round-off only (the table's
500 incremental rotations against one rotation by their sum, the floor's 500 velocity increments
summed by numpy instead of by LIGGGHTS, the viblin phase ``-pi/2 + w t0`` against the continuous
clock's ``w t``), not bitwise. A wall restarted at its t = 0 pose and clock (what a restart did before
walls were re-posed) puts the floor 5 mm off and gave 0.69 relative here.
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim import statefile
from tests.robustness._cli import SCENES, gipsy

SCENE = SCENES / "wiggle_turn.yaml"


def _run(*args: str, ranks: int = 1) -> None:
    r = gipsy("run", *args, ranks=ranks, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Traceback" not in r.stderr


def _dem(path, step: int):
    return statefile.load(path / "checkpoints" / f"step_{step:08d}" / "dem.npz")


@pytest.mark.engine
@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.slow)])  # 2 ranks: 3.0e-13 measured
def test_a_restart_amid_moving_walls_repeats_the_continuous_run(tmp_path, ranks):
    whole, split = tmp_path / "whole", tmp_path / "split"
    ck = ("--checkpoint-every", "500", "--quiet")
    _run(str(SCENE), "--out", str(whole), *ck, ranks=ranks)
    _run(str(SCENE), "--out", str(split), "--set", "time.end=0.05", *ck, ranks=ranks)
    _run(str(SCENE), "--restart", str(split), *ck, ranks=ranks)
    a, b, mid = _dem(whole, 1000), _dem(split, 1000), _dem(whole, 500)
    assert np.array_equal(a.particles.ids, b.particles.ids)
    # every sphere touches its wall at the restart: floor spheres within their radius of the floor's
    # pose then (z = -0.02 + A sin(pi / 2)), the table sphere on the table (z = 0)
    z = mid.particles.position[:, 2]
    assert np.all(np.abs(z[:2] - (-0.015 + 0.005)) < 2e-4) and abs(z[2] - 0.005) < 2e-4, z
    worst = 0.0
    for k in ("position", "velocity", "spin"):
        x, y = getattr(a.particles, k), getattr(b.particles, k)
        worst = max(worst, float(np.abs(x - y).max()) / float(np.abs(x).max()))
    print(f"restart amid moving walls: particles differ by {worst:.3g} relative")
    assert worst <= 1e-11, worst
    # and the motion really mattered: the table sphere went round, the floor spheres moved with it
    p = a.particles.position
    assert abs(p[2, 1]) > 2e-3 and np.all(np.abs(p[:2, 2] - z[:2]) > 1e-3), p
