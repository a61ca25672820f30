# SPDX-License-Identifier: GPL-3.0-or-later
"""``contact[i].cohesion_energy_density``: validated when the scene is parsed, and the commands it makes.

Cohesion is a key of the existing pair rules, so unknown names and repeated pairs are refused by
the contact checks, with the same paths; negative values by the key's type; cohesion between two
structures or with the penalty law here (:mod:`gipsy_cosim.scene.cohesion`).
"""

from __future__ import annotations

import copy
import math
import warnings

import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene import parse_scene
from gipsy_liggghts.cohesion import WALL, cohesion_limit_values, rest_overlap
from gipsy_liggghts.script import build_layout, mesh_commands, setup_commands
from gipsy_liggghts.spec import Contact, ContactRule, LiggghtsSpec, Particle, PlaneWall
from gipsy_liggghts.timestep import timestep_limits
from tests.support.liggghts_specs import box, glass

SCENE = {
    "name": "sticky",
    "time": {"dt": 1e-6, "end": 1e-5},
    "dem": {
        "domain": [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]],
        "materials": {
            "grain": {"young": 1e7, "poisson": 0.3, "density": 2500.0},
            "steel": {"young": 2e8, "poisson": 0.3, "density": 7800.0},
        },
        "particles": [{"material": "grain", "radius": 0.001, "position": [0.0, 0.0, 0.0]}],
        "walls": [{"point": [0, 0, -0.01], "normal": [0, 0, 1], "material": "steel"}],
    },
    "contact": [
        {"between": ["grain", "grain"], "model": "hertz", "cohesion_energy_density": 1e5},
        {"between": ["grain", "steel"], "model": "hertz", "cohesion_energy_density": 2e5},
    ],
}


def _with(**change) -> dict:
    s = copy.deepcopy(SCENE)
    for k, v in change.items():
        i, key = k.split("__")
        s["contact"][int(i[1:])][key] = v
    return s


def _refused(scene: dict) -> ConfigError:
    with pytest.raises(ConfigError) as exc:
        parse_scene(scene)
    return exc.value


def test_cohesion_is_accepted_per_pair():
    s = parse_scene(SCENE)
    assert [c.cohesion_energy_density for c in s.contact] == [1e5, 2e5]


def test_a_negative_cohesion_names_the_key_and_value():
    err = _refused(_with(c1__cohesion_energy_density=-3.0))
    assert "contact[1].cohesion_energy_density" in str(err) and "-3" in str(err), str(err)


def test_an_unknown_material_is_refused_with_its_path():
    err = _refused(_with(c1__between=["grain", "stee"]))
    assert err.path == "contact[1].between[1]", str(err)
    assert "given 'stee'" in str(err) and "did you mean 'steel'" in str(err), str(err)


def test_a_pair_given_twice_is_refused():
    err = _refused(_with(c1__between=["grain", "grain"]))
    assert err.path == "contact[1].between" and "again (also contact[0])" in str(err), str(err)


def test_cohesion_with_a_penalty_law_is_refused():
    s = _with(c0__model="penalty", c0__stiffness=1e4)
    err = _refused(s)
    assert err.path == "contact[0].cohesion_energy_density", str(err)
    assert "given 100000 J/m^3 with model: penalty, expected model: hertz" in str(err), str(err)


def _spec(tmp_path, k_c: float) -> LiggghtsSpec:
    return LiggghtsSpec(
        domain=box(0.05),
        dt=1e-7,
        output_dir=tmp_path,
        materials={"g": glass(), "w": glass()},
        particles=[Particle("g", 1e-3, (0.0, 0.0, 0.0)), Particle("g", 1e-3, (0.01, 0.0, 0.0))],
        walls=[PlaneWall("floor", "z", -0.01, "w")],
        contacts=[ContactRule(("g", "floor"), Contact("hertz", cohesion=k_c))],
    )


def test_the_commands_give_sjkr_to_the_cohesive_wall_only(tmp_path):
    spec = _spec(tmp_path, 3e5)
    layout = build_layout(spec)
    setup = setup_commands(spec, layout, 1)
    prop = [c for c in setup if "cohesionEnergyDensity" in c]
    # types: 1 grain, 2 floor; only the grain-floor entries are non-zero
    want = "fix m10 all property/global cohesionEnergyDensity peratomtypepair 2 0.0 300000.0 300000.0 0.0"
    assert prop == [want]
    assert "cohesion" not in next(c for c in setup if c.startswith("pair_style"))  # grain-grain: none
    walls, _ = mesh_commands(spec, layout, False)
    assert "tangential history cohesion sjkr" in walls[0], walls[0]
    assert not any("cohesion" in c for c in setup_commands(_spec(tmp_path, 0.0), layout, 1))


def test_cohesion_adds_the_resting_overlap_limits_and_keeps_the_others(tmp_path):
    plain = timestep_limits(_spec(tmp_path, 0.0))
    sticky = timestep_limits(_spec(tmp_path, 3e5))
    extra = [lim for lim in sticky if "cohesive" in lim.what or "omega_0" in lim.what]
    assert [(lim.limit, lim.fatal) for lim in sticky if lim not in extra] == [
        (lim.limit, lim.fatal) for lim in plain
    ]  # the Rayleigh and Hertz limits do not change
    m = glass().density * 4 / 3 * math.pi * 1e-9
    y = 1.0 / (2 * (1 - 0.3**2) / 1e7)
    hard, soft = cohesion_limit_values(m, 1e-3, y, 3e5, WALL)
    assert [(lim.limit, lim.fatal) for lim in extra] == [(hard, True), (soft, False)]
    # the closed form: the Hertz stiffness at the resting overlap is about 3 pi k_c R (small overlaps)
    k0 = 2 * y * math.sqrt(1e-3 * rest_overlap(1e-3, y, 3e5, WALL))
    assert abs(k0 / (3 * math.pi * 3e5 * 1e-3) - 1) < 0.05  # delta0 / R ~ 4 % here: O(delta0/R)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert 0.5 / math.sqrt(k0 / m) == pytest.approx(hard, rel=1e-12)
