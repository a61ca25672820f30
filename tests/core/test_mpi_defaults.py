# SPDX-License-Identifier: GPL-3.0-or-later
"""gipsy's MPI defaults: yield when idle, one OpenMP thread per launched rank, the user's values kept."""

from __future__ import annotations

import os

from gipsy_cosim import mpi_defaults


def test_a_serial_process_gets_yield_only():
    env: dict[str, str] = {}
    assert mpi_defaults.apply(env) == {mpi_defaults.YIELD: "1"}
    assert env == {mpi_defaults.YIELD: "1"}


def test_a_rank_of_two_gets_one_openmp_thread():
    env = {"OMPI_COMM_WORLD_SIZE": "2"}
    mpi_defaults.apply(env)
    assert env[mpi_defaults.YIELD] == "1" and env["OMP_NUM_THREADS"] == "1"


def test_the_users_values_are_kept():
    env = {"OMPI_COMM_WORLD_SIZE": "2", mpi_defaults.YIELD: "0", "OMP_NUM_THREADS": "4"}
    assert mpi_defaults.apply(env) == {}
    assert env[mpi_defaults.YIELD] == "0" and env["OMP_NUM_THREADS"] == "4"


def test_importing_gipsy_cosim_applied_them():
    # the package applies them on import (before MPI starts); a value given beforehand stays
    assert mpi_defaults.YIELD in os.environ


def test_a_crowded_machine_is_said_for_several_ranks_only():
    assert mpi_defaults.crowded(1, load=9.0, cores=2) is None
    assert mpi_defaults.crowded(2, load=1.5, cores=2) is None
    said = mpi_defaults.crowded(2, load=5.3, cores=2)
    assert said is not None and "2 ranks start on 2 cores with a load average of 5.3" in said
