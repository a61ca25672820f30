# SPDX-License-Identifier: GPL-3.0-or-later
"""Serial and 2-rank runs of the same scene agree to 1e-10 relative (marked mpi: runs on 1 and 2 ranks).

On 1 rank the test runs the scene here and on 2 ranks in a subprocess (mpirun -n 2); on 2 ranks
it runs the scene here on both ranks and serially in a subprocess started by rank 0.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support.processes import clean_env

from .mpi_case import run_case

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.engine
@pytest.mark.mpi
def test_serial_and_two_ranks_agree(tmp_out, comm):
    here = run_case(tmp_out / "here", comm)
    other = None
    if comm.rank == 0:
        npz = tmp_out / "other.npz"
        cmd = [sys.executable, "-m", "tests.liggghts.mpi_case", str(tmp_out / "other"), str(npz)]
        if comm.size == 1:
            cmd = ["mpirun", "-n", "2", "--oversubscribe"] + cmd
        res = subprocess.run(
            cmd, cwd=ROOT, env=clean_env(), capture_output=True, text=True, errors="replace", timeout=300
        )
        assert res.returncode == 0, res.stderr[-3000:]
        other = dict(np.load(npz))
    other = comm.bcast(other, root=0)
    assert np.array_equal(here["ids"], other["ids"]) and len(here["ids"]) == 40
    for key in ("shell_f", "rod_f", "rod_m"):  # both surfaces were hit, with friction
        assert np.abs(here[key]).max() > 0, key
    # 1e-10 relative: the bound. The runs differ only in the order of floating-point
    # sums across ranks (round-off ~1e-16), amplified over 3000 steps of a few dozen contacts.
    for key in ("x", "v", "w", "shell_f", "rod_f", "rod_m", "energy"):
        scale = np.abs(other[key]).max()
        err = np.abs(here[key] - other[key]).max() / scale
        print(f"mpi {key}: {err:.3g}")
        assert err < 1e-10, (
            f"{key}: relative difference {err:.3g} between {comm.size} and the other rank count"
        )
