# SPDX-License-Identifier: GPL-3.0-or-later
"""``log.liggghts`` holds the set-up, the warnings and one thermo block per output frame, not per step."""

from __future__ import annotations

import pytest

import gipsy_cosim as gc
from tests.robustness._cli import CASE

pytestmark = pytest.mark.engine


def test_the_log_has_the_setup_the_warnings_and_one_block_per_frame(tmp_path):
    # case 6.1 for 100 coupling steps, a frame every 10: 11 frames (steps 0, 10, ..., 100)
    with gc.simulate(CASE, {"time.end": 2e-4, "output.paraview": "none"}, out_dir=tmp_path) as sim:
        for _ in range(100):
            sim.step()
            if sim.step_index == 15:  # between two frames, in a quiet run
                sim.dem.lmp.command('print "WARNING: planted between frames 10 and 20"', log=False)
    log = (tmp_path / "log.liggghts").read_text().splitlines()
    screen = (tmp_path / "screen.txt").read_text()
    assert screen.count("run 1 pre no post no") == 0  # the screen has no echo
    # the steps between frames run quietly (the helper's quiet run: no banner at all); the runs
    # that reach a frame and the set-up's run 0 print theirs
    assert screen.count("Loop time of") == 10 + 1
    # the set-up is there whole: the box, the atoms, the set-up run
    assert "Created orthogonal box" in "\n".join(log) and "Created 1 atoms" in "\n".join(log)
    runs = [i for i, line in enumerate(log) if line.startswith("run 1 pre no post no")]
    assert any(line.startswith("Setting up run") for line in log[: runs[0]])
    # afterwards: the frames' runs only (steps 10, 20, ..., 100), each "run", header, 2 thermo
    # lines, loop time and a blank: O(frames), not O(steps)
    assert len(runs) == 10, len(runs)
    steps = [int(log[i + 3].split()[0]) for i in runs]  # the thermo line at the run's end
    assert steps == list(range(10, 101, 10))
    assert len(log) - runs[0] <= 6 * 10 + 2  # and the print and warning below
    # the log stays open over the quiet runs: the warning printed between frames 10 and 20 is in
    # it, once, in its place (and the test's own print command, echoed, just before it)
    at = [i for i, line in enumerate(log) if line.startswith("WARNING: planted between frames")]
    assert len(at) == 1 and runs[0] < at[0] < runs[1], (at, runs)
