# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks that need only the scene run when it is parsed, and name the key to change.

They used to be found only by an engine (the beam's static integrator refusing damping when it
was built, LIGGGHTS refusing a wall that leaves its box in the middle of a run) or by an adapter's
spec under the adapter's own names. Limits that are an engine's (LIGGGHTS' time-step limits) are
found by ``gipsy validate`` through the assembly.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from gipsy_cosim.assembly import Assembly
from gipsy_cosim.cli import main as gipsy
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import segment_distance
from gipsy_cosim.scene import apply_overrides, load_scene, parse_scene

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "tests" / "coupling" / "scenes" / "cantilever_static.yaml"
ROD = ROOT / "cases" / "rod_impact" / "case.yaml"
PLATE = ROOT / "tests" / "coupling" / "scenes" / "drop_on_plate.yaml"
PILE = ROOT / "tests" / "robustness" / "scenes" / "pile.yaml"


def _refused(path: Path, overrides: list[str]) -> ConfigError:
    """The error of parse_scene (no adapter involved) for a scene file with overrides."""
    data = apply_overrides(yaml.safe_load(path.read_text()), overrides)
    with pytest.raises(ConfigError) as exc:
        parse_scene(data, base_dir=path.parent)
    return exc.value


# ----------------------------------------------------------------------------- static beam, damping
def test_a_static_beam_with_damping_is_refused_when_parsed():
    err = _refused(STATIC, ["structures.rod.damping={mass: 5.0}"])
    assert err.path == "structures[0].damping", str(err)
    assert "given damping (mass 5, stiffness 0) with integrator.scheme static, expected no damping" in str(
        err
    )


def test_gipsy_validate_refuses_a_static_beam_with_damping(capsys):
    code = gipsy(["validate", str(STATIC), "--set", "structures.rod.damping.stiffness=1e-3"])
    err = capsys.readouterr().err
    assert code == ConfigError.exit_code, err
    assert "structures[0].damping: given damping (mass 0, stiffness 0.001)" in err, err


def test_damping_is_accepted_where_the_engines_take_it():
    load_scene(STATIC, ["structures.rod.damping={mass: 0.0, stiffness: 0.0}"])  # zero: no damping
    load_scene(STATIC, ["structures.rod.integrator.scheme=newmark", "structures.rod.damping.mass=5.0"])
    # A quasi-static shell ignores damping (gipsy_dolfinx.shell_model builds no Rayleigh term): accepted.
    d = yaml.safe_load(PLATE.read_text())
    d["structures"][0].update(integrator={"scheme": "static"}, damping={"mass": 5.0})
    assert parse_scene(d).structures[0].damping.mass == 5.0


# ----------------------------------------------------------------------------- places on beams, shells
@pytest.mark.parametrize(
    ("path", "override", "where", "fragment"),
    [
        (
            ROD,
            "structures.rod.supports.0={box: [[-1, -1, -1], [1, 1, 0.01]], fix: all}",
            "structures[0].supports[0]",
            "given box on a beam, expected at: start or at: end",
        ),
        (
            ROD,
            "structures.rod.loads=[{at: end, pressure: 1.0e3}]",
            "structures[0].loads[0].pressure",
            "given pressure 1000 on a beam, expected force, moment or line_load",
        ),
        (
            PLATE,
            "structures.plate.loads=[{at: end, force: [0, 0, 1]}]",
            "structures[0].loads[0].at",
            "given at: end on a shell, expected box or group",
        ),
    ],
)
def test_a_place_of_the_wrong_kind_is_refused_with_its_path(path, override, where, fragment):
    err = _refused(path, [override])
    assert err.path == where and fragment in str(err), (err.path, str(err))


# ----------------------------------------------------------------------------- walls
def test_a_plane_wall_outside_the_domain_is_refused():
    err = _refused(PILE, ["dem.walls.0.point=[0.0, 0.0, 0.07]"])
    assert err.path == "dem.walls[0].point", str(err)
    assert "expected a plane through the inside of dem.domain" in str(err)


def test_a_wall_that_leaves_the_domain_before_the_end_is_refused_when_parsed():
    # 0.0005 m + 100 m/s * 8.8e-4 s = 0.0885 m > 0.06 m: LIGGGHTS would stop in the middle of the run.
    err = _refused(PILE, ["dem.walls.0.velocity=[0.0, 0.0, 100.0]"])
    assert err.path == "dem.walls[0].velocity" and "at time.end = 0.00088 s" in str(err), str(err)
    load_scene(PILE, ["dem.walls.0.velocity=[0.0, 0.0, 10.0]"])  # 0.0093 m at the end: inside


def test_a_plane_wall_sliding_sideways_is_refused_by_validate(tmp_path):
    # A LIGGGHTS plane wall is a mesh spanning the domain's cross-section: it can move only along
    # its normal. The scene is well-formed; the adapter's plan refuses it, before any engine.
    scene, _ = load_scene(PILE, ["dem.walls.0.velocity=[0.01, 0.0, 0.0]"])
    with pytest.raises(ConfigError) as exc:
        Assembly(scene, PILE.parent, tmp_path)
    assert exc.value.path == "dem.walls[0].velocity", str(exc.value)
    assert "expected the wall to stay in dem.domain until time.end" in str(exc.value)


# ----------------------------------------------------------------------------- contacts
def test_a_contact_with_a_material_nothing_uses_is_refused():
    err = _refused(
        PILE,
        [
            "dem.materials.steel={young: 2.0e11, poisson: 0.3, density: 7800.0}",
            "contact=[{between: [glass, steel], model: hertz}]",
        ],
    )
    assert err.path == "contact[0].between[1]" and "a material no particle and no wall uses" in str(err)


def test_a_contact_without_particles_is_refused():
    d = yaml.safe_load(PLATE.read_text())
    d["dem"]["materials"]["floor"] = {"young": 2.0e11, "poisson": 0.3, "density": 7800.0}
    d["dem"]["walls"] = [{"plane": True, "point": [0, 0, -0.09], "normal": [0, 0, 1], "material": "floor"}]
    d["contact"].append({"between": ["floor", "plate"], "model": "hertz"})
    with pytest.raises(ConfigError) as exc:
        parse_scene(d)
    assert exc.value.path == "contact[1].between", str(exc.value)
    assert "expected one side a material of dem.particles (['steel_ball'])" in str(exc.value)


# ----------------------------------------------------------------------------- DEM time step
def test_the_penalty_limit_between_two_particle_materials_is_checked_by_validate(tmp_path):
    """The scene's own dt check covered contacts between two particle materials; the adapter's does too."""
    d = copy.deepcopy(yaml.safe_load(PILE.read_text()))
    d["time"] = {"dt": 2.0e-5, "end": 2.0e-3}
    d["output"]["every"] = 2.0e-4
    d["dem"]["materials"]["steel"] = {"young": 2.0e8, "poisson": 0.3, "density": 7800.0}
    d["dem"]["particles"][1]["material"] = "steel"
    d["contact"] = [  # LIGGGHTS has one pair style: every particle pair penalty
        {"between": ["glass", "glass"], "model": "penalty", "stiffness": 1.0e3},
        {"between": ["steel", "steel"], "model": "penalty", "stiffness": 1.0e3},
        {"between": ["glass", "steel"], "model": "penalty", "stiffness": 1.0e5},
    ]
    m_glass, m_steel = (rho * 4.0 / 3.0 * math.pi * 0.002**3 for rho in (2500.0, 7800.0))
    limit = 0.5 * math.sqrt(m_glass * m_steel / (m_glass + m_steel) / 1.0e5)  # 1.26e-5 s < dt
    scene = parse_scene(d)
    with pytest.raises(ConfigError) as exc:
        Assembly(scene, PILE.parent, tmp_path)
    msg = str(exc.value)
    assert exc.value.path == "time.dt", msg
    assert f"exceeds the contact limit {limit:.3g} s for penalty 1e+05 N/m" in msg, msg
    assert "(glass-steel, contact[2])" in msg, msg
    d["time"] = {"dt": 1.0e-5, "end": 2.0e-3}
    d["output"]["every"] = 1.0e-4
    Assembly(parse_scene(d), PILE.parent, tmp_path)  # inside the limit


# ----------------------------------------------------------------------------- beam start distance
def _segment_distance_scalar(p, a, b) -> float:
    """The scene's former scalar distance of point p to the segment a-b."""
    ab = [b[k] - a[k] for k in range(3)]
    ap = [p[k] - a[k] for k in range(3)]
    den = sum(c * c for c in ab)
    t = 0.0 if den == 0.0 else max(0.0, min(1.0, sum(ab[k] * ap[k] for k in range(3)) / den))
    return math.dist(p, [a[k] + t * ab[k] for k in range(3)])


def test_the_vectorized_start_distance_gives_the_former_decisions():
    rng = np.random.default_rng(7)
    poly = np.cumsum(rng.normal(size=(6, 3)), axis=0)
    x = poly[rng.integers(0, 6, 4000)] + rng.normal(scale=0.5, size=(4000, 3))
    d = segment_distance(x[:, None, :], poly[None, :-1], poly[None, 1:]).min(axis=1)
    segments = list(zip(poly[:-1], poly[1:], strict=True))
    old = np.array([min(_segment_distance_scalar(p, a, b) for a, b in segments) for p in x])
    assert np.max(np.abs(d - old) / old) < 1e-14
    for thr in rng.uniform(0.0, 1.0, 20):
        assert np.array_equal(d < thr, old < thr)


def test_a_particle_inside_a_polyline_beam_is_refused_with_its_distance():
    d = yaml.safe_load(ROD.read_text())
    poly = [[0, 0, 0], [0, 0, 0.25], [0.1, 0, 0.5]]
    d["structures"][0]["geometry"] = {"polyline": poly}
    d["dem"]["particles"][0]["position"] = p = [0.09, 0.0, 0.45]  # nearest: the second segment
    dist = _segment_distance_scalar(p, poly[1], poly[2])  # 0.009285 m < 0.01 + 0.025 m
    with pytest.raises(ConfigError) as exc:
        parse_scene(d)
    assert exc.value.path == "dem.particles[0].position", str(exc.value)
    assert f"{dist:.4g} m from the axis of structure 'rod'" in str(exc.value), str(exc.value)


# ----------------------------------------------------------------------------- the run monitor's levels
def test_monitor_levels_are_checked_with_their_path():
    err = _refused(ROD, ["coupling.monitor.warn_growth=0.5", "coupling.monitor.max_growth=0.2"])
    assert err.path.startswith("coupling.monitor"), err.path
    assert "warn_growth <= max_growth" in str(err), str(err)
    err = _refused(ROD, ["coupling.monitor.max_growth=0"])
    assert err.path == "coupling.monitor.max_growth", err.path
