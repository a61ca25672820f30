# SPDX-License-Identifier: GPL-3.0-or-later
"""Serial and parallel coupled runs agree (this file also runs under ``mpirun -n 2``).

Rank 0 first runs a scene serially in a separate process (``gipsy run``, the job's MPI environment
removed so that it is a singleton), then all ranks run it in this process on COMM_WORLD; the two
results files are compared. On one rank both runs are serial and must agree as well.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from test_engine_rod import CASE

from tests.support.processes import gipsy_run

pytestmark = [pytest.mark.engine, pytest.mark.mpi]

SCENES = Path(__file__).parent / "scenes"


def _read(path: Path, structure: str) -> dict[str, np.ndarray]:
    with h5py.File(path / "results.h5", "r") as f:
        return {
            "t": f["time"][:],
            "v": f["particles/velocity"][:, 0, :],
            "u": f["structures/" + structure + "/displacement"][:],
            "force": f["structures/" + structure + "/contact_force"][:],
        }


def _serial_run(out: Path, scene: Path, settings: list[str], structure: str) -> dict[str, np.ndarray]:
    """``gipsy run`` in a separate serial process (the job's MPI environment removed)."""
    gipsy_run(scene, out, settings, timeout=600)
    return _read(out, structure)


def _world_run(out: Path, scene: Path, settings: list[str], structure: str) -> dict[str, np.ndarray]:
    """The same run in this process on COMM_WORLD (1 or 2 ranks).

    Also ``same_on_ranks``: whether every rank ends with the same coupling points, bit for bit
    (what a replicated structure promises; a distributed one gathers them).
    """
    from mpi4py import MPI

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    world = MPI.COMM_WORLD
    sc, raw = load_scene(scene, settings)
    sim = build(sc, scene_to_yaml(raw), out, scene.parent, comm=world)
    try:
        sim.run()
        st = sim.structures[0]
        mine = st.read(st.name, "surface_position").tobytes()
    finally:
        sim.finalize()
    world.Barrier()
    same = all(b == mine for b in world.allgather(mine))
    return world.bcast(_read(out, structure) if world.rank == 0 else None, root=0) | {"same_on_ranks": same}


def _both(tmp_out, scene, settings, structure):
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    serial = _serial_run(tmp_out / "serial", scene, settings, structure) if world.rank == 0 else None
    serial = world.bcast(serial, root=0)
    par = _world_run(tmp_out / "world", scene, settings, structure)
    assert par["same_on_ranks"]  # replicated: the same state; distributed: the same gathered points
    assert par["t"].shape == serial["t"].shape
    rel = {k: np.max(np.abs(par[k] - serial[k])) / np.max(np.abs(serial[k])) for k in ("v", "u", "force")}
    return serial, rel


@pytest.mark.parametrize("partition", ["distributed", "replicated"])
def test_serial_and_parallel_agree_rod(tmp_out, partition):
    settings = ["time.end=6e-4", "output.every=2e-5", f"structures.rod.partition={partition}"]
    serial, rel = _both(tmp_out, CASE, settings, "rod")
    assert np.max(np.abs(serial["u"])) > 1e-5  # the rod was hit
    if partition == "replicated":
        # every rank solves the whole rod from the same summed loads with the serial arithmetic:
        # the serial run bit for bit (one ball: each contact force has one rank's term)
        assert rel == {"v": 0.0, "u": 0.0, "force": 0.0}, rel
        return
    # Newton stops at a 1e-8 relative increment and a 2-rank run sums forces in another order;
    # observed: particle velocity and force bit for bit, rod displacement 4e-13.
    assert rel["u"] < 1e-7 and rel["v"] < 1e-9 and rel["force"] < 1e-7, rel


@pytest.mark.parametrize("partition", ["distributed", "replicated"])
def test_serial_and_parallel_agree_shell(tmp_out, partition):
    settings = ["output.paraview=false", f"structures.plate.partition={partition}"]
    serial, rel = _both(tmp_out, SCENES / "drop_on_plate.yaml", settings, "plate")
    assert np.max(np.abs(serial["force"])) > 10.0  # the sphere hit the plate
    # Linear shell (one factorization), LIGGGHTS domain-decomposed: round-off only (observed
    # 4e-14 N). The sphere lands inside a triangle: on a mesh vertex the contact's split between
    # triangles flips with round-off of the node positions (seen: 1e-3 after the contact).
    # Replicated, the shell's arithmetic is the serial one; the DEM's still sums in its own order.
    assert rel["u"] < 1e-8 and rel["v"] < 1e-9 and rel["force"] < 1e-8, rel
