# SPDX-License-Identifier: GPL-3.0-or-later
"""A beam's chain of contact spheres has no gap a particle of the scene could pass.

A slender rod (L / R = 100, 10 three-node elements: FE nodes 5 R apart) is struck between two
nodes by a particle of radius R / 2. With spheres only at the nodes it would pass (it fits through
a gap once the spacing is >= 2 (R + r) = 3 R); the default chain (spacing <= R, 101 spheres,
placed and loaded back by the beam's shape functions) throws it back. The rod receives exactly
the impulse and the angular impulse the particle loses (the forces act along the line of centres).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import gipsy_cosim as gc

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
R, L = 0.005, 0.5
R_P = 0.5 * R
Z = 0.2625  # between the FE nodes at 0.25 and 0.275 m


def _scene(**beam_contact) -> dict:
    d = yaml.safe_load(CASE.read_text())
    d["time"] = {"dt": 2.0e-6, "end": 1.5e-3}
    d["output"] = {"dir": "out", "every": 1.0e-4, "paraview": False}
    x0 = R + R_P + 0.002  # 2 mm gap: contact after 1 ms at 2 m/s
    ball = {"material": "particle", "radius": R_P, "position": [x0, 0.0, Z], "velocity": [-2.0, 0.0, 0.0]}
    d["dem"]["particles"] = [ball]
    d["contact"][0]["stiffness"] = 1.0e6  # 17 DEM steps per contact at dt 2e-6 s
    st = d["structures"][0]
    st["section"] = {"shape": "circle", "radius": R}
    if beam_contact:
        st["contact"] = beam_contact
    return d


def test_a_chain_with_gaps_is_refused_with_its_path():
    with pytest.raises(gc.ConfigError) as exc:
        gc.load(_scene(spacing=0.025), base_dir=CASE.parent)  # the FE nodes: 5 R apart
    assert exc.value.path == "structures[0].contact.spacing", exc.value.path
    assert "would pass between them" in str(exc.value) and "0.015" in str(exc.value), str(exc.value)


@pytest.mark.engine
def test_a_small_particle_between_two_nodes_bounces_and_momentum_passes_exactly(tmp_path):
    sf = gc.load(_scene(), base_dir=CASE.parent)
    impulse = np.zeros(3)
    angular = np.zeros(3)
    with gc.simulate(sf, out_dir=tmp_path) as sim:
        assert len(sim.nodes("rod").reference_position) == 101  # spheres R apart, not the 21 nodes
        p0 = sim.particles()
        dt = sf.scene.time.dt
        x_prev = sim.nodes("rod")

        def book(s: gc.Simulation) -> None:
            nonlocal impulse, angular, x_prev
            f = s.interface_force("rod")  # the interval's mean force on each sphere centre
            n = s.nodes("rod")
            x_mid = n.reference_position + 0.5 * (x_prev.displacement + n.displacement)
            impulse += f.sum(axis=0) * dt
            angular += np.cross(x_mid, f).sum(axis=0) * dt
            x_prev = n

        sim.run(callback=book)
        p1 = sim.particles()
    m = p0["mass"][0]
    v0, v1 = p0["velocity"][0], p1["velocity"][0]
    assert v1[0] > 1.0, v1  # thrown back (penalty, elastic: about 2 m/s less what the rod took)
    dp = m * (v1 - v0)  # the particle's momentum change
    # the rod receives -dp: the DEM's loads are impulse / dt, exact per step (to rounding)
    np.testing.assert_allclose(impulse, -dp, rtol=1e-9, atol=1e-9 * abs(dp[0]))
    dl = m * (np.cross(p1["position"][0], v1) - np.cross(p0["position"][0], v0))
    # about the origin: f acts along the line of centres, so x_sphere x f = x_particle x f; the
    # booked arm (the sphere's mid-step position) is 1e-4 of the lever in error at most
    np.testing.assert_allclose(angular, -dl, rtol=2e-3, atol=2e-3 * np.abs(dl).max())
