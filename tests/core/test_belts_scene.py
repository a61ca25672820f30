# SPDX-License-Identifier: GPL-3.0-or-later
"""``surface_velocity`` (belts) on mesh walls and shells: where it is refused, and what it makes.

Refused when parsed (:mod:`gipsy_cosim.scene.belts`): on a plane wall, on a moving mesh wall, on a
beam. Refused when planned (:mod:`gipsy_liggghts.belts`, the surface known): a velocity with a
component along a triangle's normal. Accepted: LIGGGHTS' ``surface_vel`` on the mesh wall's fix,
the shell's belt in its spec (added by the helper: tests/liggghts/test_belts.py).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from gipsy_cosim.assembly import Assembly
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene import apply_overrides, load_scene, parse_scene
from gipsy_liggghts.belts import face_belt_velocity
from gipsy_liggghts.script import build_layout, mesh_commands
from gipsy_liggghts.spec import LiggghtsSpec, Particle, ShellSurface, StlWall
from gipsy_liggghts.stl import write_stl
from tests.support.liggghts_specs import box, plate_mesh, steel

ROOT = Path(__file__).resolve().parents[2]
PILE = ROOT / "tests" / "robustness" / "scenes" / "pile.yaml"
PLATE = ROOT / "tests" / "coupling" / "scenes" / "drop_on_plate.yaml"
ROD = ROOT / "tests" / "coupling" / "scenes" / "heavy_on_cantilever.yaml"


def _refused(path: Path, overrides: list[str]) -> ConfigError:
    data = apply_overrides(yaml.safe_load(path.read_text()), overrides)
    with pytest.raises(ConfigError) as exc:
        parse_scene(data, base_dir=path.parent)
    return exc.value


def test_a_belt_on_a_plane_wall_is_refused():
    err = _refused(PILE, ["dem.walls.0.surface_velocity=[0.1, 0.0, 0.0]"])
    assert err.path == "dem.walls[0].surface_velocity", str(err)
    assert "given [0.1, 0.0, 0.0] on a plane wall, expected a mesh wall" in str(err), str(err)


def test_a_belt_on_a_beam_is_refused():
    name = yaml.safe_load(ROD.read_text())["structures"][0]["name"]
    err = _refused(ROD, [f"structures.{name}.surface_velocity=[0.1, 0.0, 0.0]"])
    assert err.path == "structures[0].surface_velocity", str(err)
    assert f"on beam {name!r}, expected a shell" in str(err), str(err)


def _mesh_scene(tmp_path: Path, extra: str) -> Path:
    nodes, tris = plate_mesh(2, 0.02, 0.001)
    write_stl(tmp_path / "belt.stl", nodes[tris])
    text = PILE.read_text().replace(
        "    - {plane: true, point: [0.0, 0.0, 0.0005], normal: [0.0, 0.0, 1.0], material: glass}",
        "    - {mesh: belt.stl, material: glass" + extra + "}",
    )
    assert "belt.stl" in text
    (tmp_path / "case.yaml").write_text(text)
    return tmp_path / "case.yaml"


def test_a_belt_on_a_moving_mesh_wall_is_refused(tmp_path):
    path = _mesh_scene(tmp_path, ", velocity: [0.0, 0.0, 0.01], surface_velocity: [0.1, 0.0, 0.0]")
    with pytest.raises(ConfigError) as exc:
        load_scene(path)
    assert exc.value.path == "dem.walls[0].surface_velocity", str(exc.value)
    assert "expected a wall at rest" in str(exc.value)


def test_a_belt_out_of_its_mesh_wall_is_refused_when_planned(tmp_path):
    path = _mesh_scene(tmp_path, ", surface_velocity: [0.1, 0.0, 0.02]")
    scene, _ = load_scene(path)
    with pytest.raises(ConfigError) as exc:
        Assembly(scene, path.parent, tmp_path / "out")
    assert exc.value.path == "dem.walls[0].surface_velocity", str(exc.value)
    assert "0.196 of it along the normal [0.0, 0.0, 1.0]" in str(exc.value), str(exc.value)


def test_a_belt_out_of_a_shell_is_refused_when_planned(tmp_path):
    scene, _ = load_scene(PLATE, ["structures.plate.surface_velocity=[0.0, 0.1, 0.1]"])
    with pytest.raises(ConfigError) as exc:
        Assembly(scene, PLATE.parent, tmp_path)
    assert exc.value.path == "structures[0].surface_velocity", str(exc.value)
    assert "expected a velocity in the surface on every triangle" in str(exc.value)


def test_a_tangential_belt_reaches_liggghts(tmp_path):
    nodes, tris = plate_mesh(2, 0.02, 0.0)
    write_stl(tmp_path / "belt.stl", nodes[tris])
    spec = LiggghtsSpec(
        domain=box(0.05),
        dt=1e-6,
        output_dir=tmp_path,
        materials={"s": steel()},
        particles=[Particle("s", 0.002, (0.0, 0.0, 0.01))],
        walls=[StlWall("belt", tmp_path / "belt.stl", "s", belt_velocity=(0.25, -0.5, 0.0))],
        shells=[ShellSurface("sheet", nodes + [0, 0, 0.02], tris, "s", belt_velocity=(0.0, 0.3, 0.0))],
    )
    cmds, _ = mesh_commands(spec, build_layout(spec), False)
    surf = [c for c in cmds if "mesh/surface" in c]
    assert surf[0].endswith(" surface_vel 0.25 -0.5 0.0"), surf  # the wall: LIGGGHTS' own
    assert "surface_vel" not in surf[1], surf  # the shell: the helper adds it at every update
    with pytest.raises(ConfigError, match="belt_velocity: given"):
        ShellSurface("sheet", nodes, tris, "s", belt_velocity=(0.0, 0.3, 1e-3))
    # LIGGGHTS' rule on a tilted face: the normal part removed, the speed kept
    n = np.array([[0.0, np.sin(0.1), np.cos(0.1)]])
    v = face_belt_velocity((0.0, 0.3, 0.0), n)[0]
    assert abs(v @ n[0]) < 1e-15 and abs(np.linalg.norm(v) - 0.3) < 1e-15


def test_a_scene_s_belts_and_cohesion_reach_the_plan(tmp_path):
    """The plumbing from the scene's keys to the engine's spec and commands (no engine started)."""
    path = _mesh_scene(tmp_path, ", surface_velocity: [0.1, -0.2, 0.0]")
    text = path.read_text() + (
        "contact:\n  - {between: [glass, glass], model: hertz, cohesion_energy_density: 5.0e4}\n"
    )
    path.write_text(text)
    scene, _ = load_scene(path)
    spec = Assembly(scene, path.parent, tmp_path / "out").dem.spec
    assert spec.walls[0].belt_velocity == (0.1, -0.2, 0.0)
    assert spec.contact_for("glass", "glass").cohesion == 5.0e4
    layout = build_layout(spec)
    cmds, _ = mesh_commands(spec, layout, False)
    assert any(c.endswith("surface_vel 0.1 -0.2 0.0") for c in cmds), cmds
    scene, _ = load_scene(PLATE, ["structures.plate.surface_velocity=[0.05, 0.0, 0.0]"])
    spec = Assembly(scene, PLATE.parent, tmp_path / "plate").dem.spec
    assert spec.shells[0].belt_velocity == (0.05, 0.0, 0.0)
