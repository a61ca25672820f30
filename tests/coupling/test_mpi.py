# SPDX-License-Identifier: GPL-3.0-or-later
"""Serial and parallel coupled runs agree (this file also runs under ``mpirun -n 2``).

Rank 0 first runs case 6.1 serially in a separate process (``gipsy run``, MPI environment of the
job removed so that it is a singleton), then all ranks run it in this process on COMM_WORLD; the
two results files are compared. On one rank both runs are serial and must agree as well.
"""

from __future__ import annotations

import os
import subprocess
import sys

import h5py
import numpy as np
import pytest
from test_engine_rod import CASE, ROOT, run_case

pytestmark = [pytest.mark.engine, pytest.mark.mpi]

SETTINGS = ["time.end=6e-4", "output.every=2e-5"]


def _serial_run(out) -> dict[str, np.ndarray]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PRTE_", "OPAL_"))}
    env.update(
        {
            k: os.environ[k]
            for k in ("OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "OMPI_MCA_btl")
            if k in os.environ
        }
    )
    args = [sys.executable, "-m", "gipsy_cosim.cli", "run", str(CASE), "--out", str(out), "--quiet"]
    for s in SETTINGS:
        args += ["--set", s]
    r = subprocess.run(args, env=env, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    with h5py.File(out / "results.h5", "r") as f:
        return {
            "t": f["time"][:],
            "vp": f["particles/velocity"][:, 0, 0],
            "tip": f["structures/rod/displacement"][:, -1, 0],
            "force": f["structures/rod/contact_force"][:, 0],
        }


def test_serial_and_parallel_agree(tmp_out):
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    serial = _serial_run(tmp_out / "serial") if world.rank == 0 else None
    serial = world.bcast(serial, root=0)
    par = run_case(tmp_out / "world", SETTINGS, comm=world)
    assert par["t"].shape == serial["t"].shape
    scale = np.max(np.abs(serial["tip"]))
    assert scale > 1e-5  # the rod was hit
    # Newton stops at a 1e-8 relative increment and a 2-rank run sums forces in another order:
    # the histories must agree far below any physical tolerance.
    assert np.max(np.abs(par["tip"] - serial["tip"])) < 1e-7 * scale
    assert np.max(np.abs(par["vp"] - serial["vp"])) < 1e-9 * 60.0
    assert np.max(np.abs(par["force"] - serial["force"])) < 1e-7 * np.max(np.abs(serial["force"]))
