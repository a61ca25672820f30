# SPDX-License-Identifier: GPL-3.0-or-later
"""Case 6.2 (reduced) serially and on 2 ranks: the same results (this file also runs under mpirun -n 2).

Rank 0 runs the case serially in a separate process (``gipsy run``, the job's MPI environment
removed so that it is a singleton); then all ranks run it in this process on COMM_WORLD: the shell
mesh distributed by dolfinx, LIGGGHTS split by a processors grid along the chute (x), the surface
and the loads exchanged as global arrays assembled from each rank's owned part. On one rank both
runs are serial and must agree as well.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.support.processes import gipsy_run

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml"
SETTINGS = ["time.end=0.12", "output.every=1e-3", "output.paraview=false"]  # through the landing

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def _read(out: Path) -> dict[str, np.ndarray]:
    with h5py.File(out / "results.h5", "r") as f:
        return {
            "t": f["time"][:],
            "x": f["particles/position"][:],
            "u": f["structures/chute/displacement"][:],
            "force": f["structures/chute/contact_force"][:],
        }


def _serial(out: Path) -> dict[str, np.ndarray]:
    gipsy_run(CASE, out, SETTINGS, timeout=900)
    return _read(out)


def test_serial_and_two_ranks_agree(tmp_out):
    from mpi4py import MPI

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    world = MPI.COMM_WORLD
    serial = world.bcast(_serial(tmp_out / "serial") if world.rank == 0 else None, root=0)
    scene, raw = load_scene(CASE, SETTINGS)
    sim = build(scene, scene_to_yaml(raw), tmp_out / "world", CASE.parent, comm=world)
    try:
        sim.run()
    finally:
        sim.finalize()
    world.Barrier()
    par = world.bcast(_read(tmp_out / "world") if world.rank == 0 else None, root=0)
    assert par["t"].shape == serial["t"].shape
    assert np.max(np.abs(serial["force"][:, 2])) > 0.01  # the grains landed on the chute
    rel_u = np.max(np.abs(par["u"] - serial["u"])) / np.max(np.abs(serial["u"]))
    rel_f = np.max(np.abs(par["force"] - serial["force"])) / np.max(np.abs(serial["force"]))
    dx = np.max(np.abs(par["x"] - serial["x"]))
    # A 2-rank run sums forces in another order; the grains' collisions amplify that round-off
    # (observed at 0.12 s: u 1.6e-10, force 3.7e-10 relative, positions 1e-12 m; at 0.15 s 3e-9,
    # 1.2e-8, 2.6e-11 m). The bounds leave two orders for that growth; a rank that missed part of
    # the surface or of the loads would be off by O(1).
    assert rel_u < 1e-7 and rel_f < 1e-7 and dx < 1e-9, (rel_u, rel_f, dx)
