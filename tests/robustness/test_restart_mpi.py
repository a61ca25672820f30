# SPDX-License-Identifier: GPL-3.0-or-later
"""Checkpoints are collective: written and restored on 1 and on 2 ranks (also run under mpirun -n 2).

In-process (the library API that ``gipsy run`` uses): the rod impact run 2N steps, and run N
steps, restarted from its checkpoint, run N more; on the same rank count the beam's state
(each rank's part) is bitwise equal and the particle within 1e-12 relative (see test_restart.py).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gipsy_cosim import statefile
from gipsy_cosim.checkpoint import newest_checkpoint, restore_checkpoint
from gipsy_cosim.run import build
from gipsy_cosim.scene import load_scene, scene_to_yaml
from tests.robustness._cli import CASE


def _sim(out: Path, end: float, comm):
    scene, raw = load_scene(CASE, [f"time.end={end!r}", "output.every=2e-5"])
    return build(scene, scene_to_yaml(raw), out, CASE.parent, comm=comm)


def _run(sim, every: int) -> None:
    try:
        sim.run(checkpoint_every=every)
    finally:
        sim.finalize()


@pytest.mark.engine
@pytest.mark.mpi
def test_checkpoint_and_restart_on_this_rank_count(tmp_out, comm):
    whole, split = tmp_out / "whole", tmp_out / "split"
    _run(_sim(whole, 2e-4, comm), 50)
    _run(_sim(split, 1e-4, comm), 50)
    sim = _sim(split, 2e-4, comm)
    folder, manifest = newest_checkpoint(split, comm)
    assert folder.name == "step_00000050" and manifest["ranks"] == comm.size
    restore_checkpoint(sim, folder, manifest)
    _run(sim, 50)
    comm.Barrier()
    done = whole / "checkpoints" / "step_00000100"
    files = json.loads((done / "manifest.json").read_text())["files"]
    ranks = [f"structures_rank_{r:04d}.npz" for r in range(comm.size)]
    assert sorted(files) == sorted(["dem.npz", "run.npz", "structures_global.npz", *ranks])
    name = f"structures_rank_{comm.rank:04d}.npz"
    a = statefile.load(done / name)["rod"]
    b = statefile.load(split / "checkpoints" / "step_00000100" / name)["rod"]
    for key in ("w", "w_n", "v", "a"):
        assert np.array_equal(a[key], b[key]), key
    for key in ("Qn", "kn", "Qm", "Q_nodes"):
        assert np.array_equal(a["model"][key], b["model"][key]), key
    pa = statefile.load(done / "dem.npz").particles
    pb = statefile.load(split / "checkpoints" / "step_00000100" / "dem.npz").particles
    for key in ("position", "velocity"):
        x, y = getattr(pa, key), getattr(pb, key)
        err = float(np.abs(x - y).max() / np.abs(x).max())
        assert err <= 1e-12, f"{key}: {err:.3g} relative on {comm.size} rank(s)"
