# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad inlets and outlets are refused before any engine starts: YAML path, value given, what was expected."""

from __future__ import annotations

import copy
import math

import pytest

from gipsy_cosim import api
from gipsy_cosim.errors import ConfigError

BASE = {
    "name": "flows",
    "time": {"dt": 2.0e-5, "end": 0.02},
    "dem": {
        "domain": [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.1]],
        "gravity": [0.0, 0.0, -9.81],
        "materials": {"glass": {"young": 1.0e7, "poisson": 0.25, "density": 2500.0}},
        "inlets": [
            {
                "region": {"rectangle": {"center": [0.0, 0.0, 0.09], "size": [0.04, 0.04],
                                         "normal": [0.0, 0.0, -1.0]}},
                "material": "glass",
                "radius": 0.002,
                "rate": 2000,
                "velocity": [0.0, 0.0, -2.0],
            }
        ],
        "outlets": [{"box": [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.04]]}],
    },
}


def _error(tmp_path, change) -> str:
    scene = copy.deepcopy(BASE)
    change(scene)
    with pytest.raises(ConfigError) as info:
        api.validate(api.load(scene), tmp_path / "out")
    return str(info.value)


def _inlet(scene):
    return scene["dem"]["inlets"][0]


def test_the_base_scene_is_valid(tmp_path):
    assert api.validate(api.load(copy.deepcopy(BASE)), tmp_path / "out") is not None


def test_unknown_material(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s).update(material="sand"))
    assert "dem.inlets[0].material" in msg and "'sand'" in msg and "glass" in msg


def test_stop_not_after_start(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s).update(start=0.01, stop=0.005))
    assert "dem.inlets[0].stop" in msg and "0.005" in msg and "stop > start" in msg


def test_both_rates(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s).update(mass_rate=1.0))
    assert "dem.inlets[0]" in msg and "exactly one" in msg


def test_region_outside_the_domain(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s)["region"]["rectangle"].update(center=[0.0, 0.0, 0.12]))
    assert "dem.inlets[0].region" in msg and "inside dem.domain" in msg


def test_velocity_against_the_normal(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s).update(velocity=[0.0, 0.0, 1.0]))
    assert "dem.inlets[0].velocity" in msg and "positive component along the normal" in msg


def test_oblique_normal(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s)["region"]["rectangle"].update(normal=[0.0, 1.0, -1.0]))
    assert "dem.inlets[0].region" in msg and "normal [0.0, 1.0, -1.0]" in msg and "along x, y or z" in msg


def test_rate_too_high_for_the_speed(tmp_path):
    # 49 cells of 5.2 mm on the 4 cm square; a batch every 5.2 mm / 2 m/s = 2.6 ms: at most
    # (49 - 1) / (2.6 ms + 20 us) = 18,300 spheres/s without overlap
    msg = _error(tmp_path, lambda s: _inlet(s).update(rate=30000))
    assert "dem.inlets[0].rate" in msg and "30000 particles/s" in msg and "volume fraction" in msg
    limit = 48 / (0.0052 * (1 + 1e-9) / 2.0 + 2e-5)
    assert f"at most {limit:.4g} particles/s" in msg, msg
    phi = 30000 * (4 / 3 * math.pi * 0.002**3) * 0.0026 / (0.04 * 0.04 * 0.0052)
    assert f"is {phi:.3g}" in msg or f"is {phi:.4g}" in msg, msg


def test_region_against_a_wall(tmp_path):
    wall = {"plane": True, "point": [0.0, 0.0, 0.085], "normal": [0.0, 0.0, 1.0]}
    msg = _error(tmp_path, lambda s: s["dem"].update(walls=[wall]))
    assert "dem.inlets[0].region" in msg and "dem.walls[0]" in msg


def test_outlet_meeting_the_inlet(tmp_path):
    box = {"box": [[-0.01, -0.01, 0.08], [0.01, 0.01, 0.1]]}
    msg = _error(tmp_path, lambda s: s["dem"]["outlets"].append(box))
    assert "dem.inlets[0].region" in msg and "dem.outlets[1]" in msg


def test_outlet_outside_the_domain(tmp_path):
    msg = _error(tmp_path, lambda s: s["dem"]["outlets"].append({"box": [[1.0, 1.0, 1.0], [2.0, 2.0, 2.0]]}))
    assert "dem.outlets[1].box" in msg and "overlaps dem.domain" in msg


def test_unknown_key_with_a_hint(tmp_path):
    msg = _error(tmp_path, lambda s: _inlet(s).update(velocty=[0.0, 0.0, -1.0]))
    assert "velocty" in msg and "did you mean 'velocity'" in msg


def test_region_inside_a_structure(tmp_path):
    # paper case 6.1's rod (z from 0 to 0.5 m, contact spheres of 25 mm) with an inlet box around
    # its middle: refused at planning, with the structure named
    from tests.robustness._cli import CASE

    inlet = {
        "region": {"box": [[-0.05, -0.05, 0.2], [0.05, 0.05, 0.3]]},
        "material": "particle",
        "radius": 0.005,
        "rate": 10,
        "velocity": [0.0, 0.0, -1.0],
    }
    with pytest.raises(ConfigError) as info:
        api.validate(api.load(CASE, {"dem.inlets": [inlet]}), tmp_path / "out")
    msg = str(info.value)
    assert "dem.inlets[0].region" in msg and "structure 'rod'" in msg, msg
