# SPDX-License-Identifier: GPL-3.0-or-later
"""ParaviewOutput's particle frames without engines: every particle in the domain (the arrays as
they are, the forces taken in id order), then one gone (not written) and a force missing (NaN), then
all back. Exact equality: the writer copies values, it computes none."""

from __future__ import annotations

import numpy as np

from gipsy_cosim.paraview.output import ParaviewOutput
from gipsy_cosim.paraview.vtkhdf import VtkhdfSeries
from tests.paraview.vtkhdf_read import steps

F3 = (3, np.float64)
FIELDS = {"id": (1, np.int64), "radius": (1, np.float64), "velocity": F3, "spin": F3, "force": F3}


def test_particle_frames_keep_present_particles_and_their_forces(tmp_path):
    rng = np.random.default_rng(3)
    pv = ParaviewOutput(tmp_path)
    pv.series["particles"] = VtkhdfSeries(tmp_path / "particles.vtkhdf", FIELDS, {}, 4)
    ids = np.array([2, 5, 7, 9])
    a = {"id": ids, "radius": rng.random(4), "position": rng.random((4, 3)), "velocity": rng.random((4, 3)),
         "spin": rng.random((4, 3))}
    force = rng.random((4, 3))
    pv._particles(0.0, a, (ids, force))  # all present, forces of the same particles
    gone = dict(a, position=a["position"].copy())
    gone["position"][1] = np.nan  # particle 5 left the domain
    pv._particles(0.1, gone, (ids[[0, 1, 3]], force[[0, 1, 3]]))  # and 7 has no force
    pv._particles(0.2, a, None)  # no forces at all
    pv.close()
    s = steps(tmp_path / "particles.vtkhdf")
    assert [len(x.points) for x in s] == [4, 3, 4]
    assert np.array_equal(s[0].points, a["position"]) and np.array_equal(s[0].point_data["force"], force)
    assert np.array_equal(s[0].point_data["spin"], a["spin"])
    keep = [0, 2, 3]
    assert np.array_equal(s[1].point_data["id"], ids[keep])
    assert np.array_equal(s[1].points, a["position"][keep])
    f1 = s[1].point_data["force"]
    assert np.array_equal(f1[[0, 2]], force[[0, 3]]) and np.isnan(f1[1]).all()
    assert np.isnan(s[2].point_data["force"]).all()
    assert np.array_equal(s[2].point_data["velocity"], a["velocity"])
