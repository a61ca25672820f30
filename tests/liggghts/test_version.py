# SPDX-License-Identifier: GPL-3.0-or-later
"""``liggghts_version`` (results.h5, gipsy doctor) is what the loaded library says it is."""

from __future__ import annotations

import re

import h5py
import pytest

import gipsy_cosim as gc
from gipsy_liggghts.helper import _liggghts_library
from tests.support.processes import ROOT


@pytest.mark.engine
def test_results_carry_the_library_version(tmp_out):
    # Independent of the binding: the version string compiled into libliggghts.so.3 itself.
    found = re.findall(rb"LIGGGHTS-PUBLIC [0-9]+\.[0-9]+\.[0-9]+", _liggghts_library().read_bytes())
    assert found, "no version string in the library"
    scene = ROOT / "tests" / "coupling" / "scenes" / "free_fall.yaml"
    with gc.simulate(scene, {"time.end": 1e-5, "output.every": 1e-5}, out_dir=tmp_out) as sim:
        sim.run()
    with h5py.File(tmp_out / "results.h5") as f:
        assert f.attrs["liggghts_version"] == found[0].decode(), f.attrs["liggghts_version"]
