# SPDX-License-Identifier: GPL-3.0-or-later
"""Which communicator a structure is built on (gipsy_cosim.partition); the engines' side is in
tests/coupling/test_mpi.py (replicated runs are the serial run, on every rank)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest
from mpi4py import MPI

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.partition import AUTO_POINTS, structure_comm
from gipsy_cosim.scene import load_scene

ROD = Path(__file__).parents[2] / "cases" / "rod_impact" / "case.yaml"

TWO = SimpleNamespace(size=2)  # a stand-in for a two-rank COMM_WORLD: only its size is read


def test_auto_replicates_small_structures_and_distributes_large_ones():
    assert structure_comm("auto", AUTO_POINTS, TWO) is MPI.COMM_SELF
    assert structure_comm("auto", AUTO_POINTS + 1, TWO) is TWO
    assert structure_comm("replicated", 10 * AUTO_POINTS, TWO) is MPI.COMM_SELF
    assert structure_comm("distributed", 3, TWO) is TWO


def test_serial_runs_keep_their_communicator():
    one = SimpleNamespace(size=1)
    assert structure_comm("replicated", 3, one) is one
    assert structure_comm("replicated", 3, None) is None


def test_the_key_is_checked_with_its_path():
    scene, _ = load_scene(ROD)
    assert scene.structures[0].partition == "auto"
    with pytest.raises(ConfigError) as err:
        load_scene(ROD, ["structures.rod.partition=shared"])
    text = str(err.value)
    assert "structures[0].partition" in text and "shared" in text and "replicated" in text, text
