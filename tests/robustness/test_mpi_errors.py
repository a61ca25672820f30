# SPDX-License-Identifier: GPL-3.0-or-later
"""Under mpirun a bad scene is reported once (by rank 0), not once per rank."""

from __future__ import annotations

from pathlib import Path

import pytest

from gipsy_cosim.cli import main

BAD = Path(__file__).parent / "bad_scenes" / "aitken_without_iterations.yaml"


@pytest.mark.mpi
def test_a_config_error_is_said_once(capsys):
    from mpi4py import MPI

    rank = MPI.COMM_WORLD.rank
    assert main(["validate", str(BAD)]) == 2
    err = capsys.readouterr().err
    if rank == 0:
        assert err.count("error:") == 1 and "coupling.relaxation.method" in err, err
    else:
        assert err == "", err
