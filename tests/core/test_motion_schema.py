# SPDX-License-Identifier: GPL-3.0-or-later
"""``supports[j].motion``: every rule is checked when the scene is parsed, under its YAML path;
a valid motion reaches the engine (a scene run: the rigid translation superposes exactly)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene import apply_overrides, parse_scene
from gipsy_cosim.scene.motion import DofMotion

ROOT = Path(__file__).resolve().parents[2]
STATIC = ROOT / "tests" / "coupling" / "scenes" / "cantilever_static.yaml"
PLATE = ROOT / "tests" / "coupling" / "scenes" / "drop_on_plate.yaml"


def _parse(path: Path, overrides: list[str]):
    return parse_scene(apply_overrides(yaml.safe_load(path.read_text()), overrides), base_dir=path.parent)


def _refused(overrides: list[str], path: Path = STATIC) -> ConfigError:
    with pytest.raises(ConfigError) as exc:
        _parse(path, overrides)
    return exc.value


@pytest.mark.parametrize(
    "motion, where, fragment",
    [
        ("{ux: {table: [[0, 0], [0, 1]]}}", "supports[0].motion.ux.table[1]", "strictly increasing"),
        ("{ux: {table: [[0, 0], [1, .nan]]}}", "supports[0].motion.ux.table[1]", "finite"),
        ("{ux: {table: [[0, 0]]}}", "supports[0].motion.ux.table", "at least two points"),
        ("{ux: {table: [[-1, 0], [1, 0]]}}", "supports[0].motion.ux.table[0]", ">= 0"),
        ("{ux: {table: [[0, 0.1], [1, 0]]}}", "supports[0].motion.ux.table", "at t = 0"),
        ("{ux: {sine: {amplitude: 0.1, frequency: 2, phase: 1}}}", "supports[0].motion.ux.sine.offset",
         "offset: -0.0841"),
        ("{ux: {sine: {amplitude: 0.1, frequency: 0}}}", "supports[0].motion.ux.sine.frequency", "> 0"),
        ("{ux: {sine: {amplitude: .inf, frequency: 1}}}", "supports[0].motion.ux.sine.amplitude", ""),
        ("{ux: {sine: {amplitude: 1, frequency: 1}, table: [[0, 0], [1, 1]]}}", "supports[0].motion.ux",
         "exactly one"),
        ("{ux: {sin: {amplitude: 1, frequency: 1}}}", "supports[0].motion.ux.sin", "did you mean 'sine'"),
        ("{ux: {sine: {amplitude: 1, frequency: 1, phse: 0}}}", "supports[0].motion.ux.sine.phse", "'phase'"),
        ("{rx: {table: [[0, 0], [1, 1]]}, rz: {table: [[0, 0], [1, 1]]}}", "supports[0].motion",
         "at most one prescribed rotation"),
    ],
)
def test_a_bad_motion_is_refused_with_its_path(motion, where, fragment):
    err = _refused([f"structures.rod.supports.0.motion={motion}"])
    assert err.path == f"structures[0].{where}", (err.path, str(err))
    assert fragment in err.message, err.message


def test_a_motion_of_a_free_dof_or_with_free_rotations_is_refused():
    err = _refused(["structures.rod.supports.0.fix=translations",
                    "structures.rod.supports.0.motion={rz: {table: [[0, 0], [1, 1]]}}"])
    assert err.path == "structures[0].supports[0].motion.rz" and "does not fix" in err.message
    err = _refused(["structures.rod.supports.0.fix=[ux, uy, uz, rz]",
                    "structures.rod.supports.0.motion={rz: {table: [[0, 0], [1, 1]]}}"])
    assert err.path == "structures[0].supports[0].motion.rz" and "rx, ry free" in err.message


def test_the_functions_values_rates_and_hold_after_the_table():
    s = DofMotion(sine={"amplitude": 2.0, "frequency": 0.5, "phase": -math.pi / 2, "offset": 2.0})
    t = 0.3
    w = math.pi
    assert s.value(t) == pytest.approx(2 * (1 - math.cos(w * t)), abs=1e-15)
    assert s.rate(t) == pytest.approx(2 * w * math.sin(w * t), abs=1e-14)
    assert s.acceleration(t) == pytest.approx(2 * w * w * math.cos(w * t), abs=1e-13)
    tab = DofMotion(table=[[0.0, 0.0], [1.0, 0.5], [2.0, -0.5]])
    assert [tab.value(x) for x in (0.5, 1.5, 2.0, 7.0)] == [0.25, 0.0, -0.5, -0.5]  # held after the end
    assert [tab.rate(x) for x in (0.5, 1.5, 7.0)] == [0.5, -1.0, 0.0]
    assert tab.acceleration(0.5) == 0.0


@pytest.mark.engine
def test_a_scene_with_a_moving_root_superposes_the_translation_exactly(tmp_path):
    """The linear static cantilever of cantilever_static.yaml (tip force in x) with its root moved
    by ux = 0.01 t: every node is shifted by exactly 0.01 t from the fixed-root answer (linear:
    superposition holds to rounding, 1e-12 m)."""
    import gipsy_cosim as gc

    def run(over):
        out = []
        with gc.simulate(STATIC, over, out_dir=tmp_path / str(len(over))) as sim:
            for _ in range(4):
                sim.step()
                out.append(sim.nodes("rod").displacement.copy())
        return np.array(out)

    fixed = run([])
    moved = run(["structures.rod.supports.0.motion={ux: {table: [[0, 0], [1, 0.01]]}}"])
    t = 0.25 * np.arange(1, 5)
    shift = np.zeros_like(fixed)
    shift[:, :, 0] = 0.01 * t[:, None]
    assert np.abs(fixed).max() > 1e-3  # the load bends it
    assert np.abs(moved - fixed - shift).max() < 1e-12


def test_a_motion_on_a_membrane_is_refused():
    membrane = {"name": "m", "kind": "membrane", "material": {"young": 1e6, "poisson": 0.3, "density": 1.0},
                "geometry": {"kind": "plate", "length": 1.0, "width": 1.0, "divisions": [2, 2]},
                "thickness": 0.001, "prestress": 10.0,
                "supports": [{"group": "x0", "fix": "translations",
                              "motion": {"uz": {"table": [[0, 0], [1, 0.1]]}}}]}
    scene = {"name": "s", "time": {"dt": 0.1, "end": 1.0}, "structures": [membrane]}
    with pytest.raises(ConfigError) as exc:
        parse_scene(scene, base_dir=ROOT)
    assert exc.value.path == "structures[0].supports[0].motion", str(exc.value)


@pytest.mark.engine
def test_the_plugins_carry_a_motion_and_refuse_it_on_an_auto_model():
    from gipsy_dolfinx.beam_plugin import beam_spec

    motion = "structures.rod.supports.0.motion={uy: {sine: {amplitude: 0.01, frequency: 2}}}"
    spec = beam_spec(_parse(STATIC, [motion]), 0)
    (dof, f), = spec.supports[0].motion
    assert dof == "uy" and f.value(0.125) == pytest.approx(0.01)
    with pytest.raises(ConfigError) as exc:
        beam_spec(_parse(STATIC, [motion, "structures.rod.model=auto"]), 0)
    assert exc.value.path == "structures[0].supports[0].motion" and "model: auto" in exc.value.message
