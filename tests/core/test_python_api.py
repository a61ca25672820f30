# SPDX-License-Identifier: GPL-3.0-or-later
"""The public Python API (docs/python_api.md) through the real engines, on case 6.1."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gipsy_cosim as gc

pytestmark = pytest.mark.engine
ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"


def test_the_documented_example_runs(tmp_path):
    """docs/examples/python_api.py, as docs/python_api.md shows it: the paper's rebound speed."""
    out = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "examples" / "python_api.py"), str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=600, check=False,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    # case 6.1's rebound, reached when the contact ends: the exact-in-time reference rebounds at
    # 59.5421 m/s (cases/rod_impact/README.md); the paper's explicit staggering within 0.06 m/s
    # (tests/coupling/test_engine_rod.py; observed 59.5668 m/s)
    m = re.search(r"rebound ([0-9.]+) m/s", out.stdout)
    assert m and abs(float(m.group(1)) - 59.5421) < 0.06, out.stdout
    assert "stepped to t = 1.000e-04 s" in out.stdout, out.stdout
    assert (tmp_path / "impact" / "results.h5").is_file() and (tmp_path / "stepped" / "results.h5").is_file()


def test_load_overrides_a_mapping_and_validate_names_the_yaml_path(tmp_path):
    import yaml

    d = yaml.safe_load(CASE.read_text())
    sf = gc.load(d, {"time.end": 1e-4, "structures.rod.elements.count": 4}, base_dir=CASE.parent)
    assert sf.scene.time.end == 1e-4 and sf.scene.structures[0].elements.count == 4
    assert d["time"]["end"] == 0.01  # the caller's mapping is not changed
    with pytest.raises(gc.ConfigError) as exc:
        gc.load(sf, {"structures.rod.section.radius": -1.0})
    assert exc.value.path.startswith("structures[0].section") and "-1" in str(exc.value)
    assert gc.validate(sf, out_dir=tmp_path) == []


def test_nodes_take_their_reference_at_the_start_not_at_the_first_call(tmp_path):
    """A first call to nodes() after 100 steps reports the displacement since t = 0."""
    with gc.simulate(CASE, {"time.end": 2e-4, "output.paraview": False}, out_dir=tmp_path) as sim:
        for _ in range(100):
            sim.step()
        n = sim.nodes("rod")
        z = np.linspace(0.0, 0.5, 21)  # the rod's 21 nodes on the z axis, undeformed
        np.testing.assert_allclose(n.reference_position, np.column_stack([0 * z, 0 * z, z]), atol=1e-15)
        assert np.abs(n.displacement[:, 0]).max() > 1e-6  # the impact has bent it (about 12 um)
        np.testing.assert_array_equal(n.displacement, sim.structure("rod").read("rod", "surface_position")
                                      - n.reference_position)
        assert n.rotation.shape == (21, 3, 3) and n.cells[0] == "line"
        np.testing.assert_allclose(n.rotation[0], np.eye(3), atol=1e-12)  # the clamped end
        f = sim.interface_force("rod")
        assert f.shape == (21, 3)
        e = sim.energy()
        assert set(e) >= {"kinetic_particles", "strain", "injected"}
    # closed: the results file holds the frames of the stepped run and is readable
    import h5py

    with h5py.File(tmp_path / "results.h5", "r") as h:
        assert h["time"].shape[0] >= 11 and "timing_wall" in h.attrs


def test_stepping_past_time_end_is_refused_and_loses_nothing(tmp_path):
    with gc.simulate(CASE, {"time.end": 2e-5, "output.paraview": False}, out_dir=tmp_path) as sim:
        while sim.step_index < 10:
            sim.step()
        with pytest.raises(gc.ConfigError) as exc:
            sim.step()
        assert exc.value.path == "time.end" and "after time.end = 2e-05 s" in str(exc.value)
    import h5py

    with h5py.File(tmp_path / "results.h5", "r") as h:  # closed cleanly: both frames are there
        assert h["time"][()].tolist() == pytest.approx([0.0, 2e-5])
