# SPDX-License-Identifier: GPL-3.0-or-later
"""``dem.walls[i].rotate`` / ``.wiggle``: checked when the scene is parsed, under their YAML paths."""

from __future__ import annotations

from pathlib import Path

import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene import parse_scene

ROOT = Path(__file__).resolve().parents[2]


def _scene(wall: dict) -> dict:
    return {
        "name": "w",
        "time": {"dt": 1e-4, "end": 0.01},
        "dem": {
            "domain": [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]],
            "gravity": [0, 0, -9.81],
            "materials": {"glass": {"young": 1e6, "poisson": 0.3, "density": 2500.0}},
            "particles": [{"material": "glass", "radius": 0.005, "position": [0, 0, 0]}],
            "walls": [wall],
        },
    }


PLANE = {"plane": True, "point": [0, 0, -0.02], "normal": [0, 0, 1]}
MESH = {"mesh": "table.stl"}


@pytest.mark.parametrize(
    "wall, where, fragment",
    [
        (
            {**PLANE, "rotate": {"axis": [0, 0, 1], "point": [0, 0, 0], "period": 1.0}},
            "rotate",
            "use an STL mesh wall",
        ),
        ({**PLANE, "wiggle": {"amplitude": [0.01, 0, 0], "period": 0.1}}, "wiggle.amplitude", "normal"),
        ({**PLANE, "wiggle": {"amplitude": [0, 0, 0.04], "period": 0.1}}, "wiggle.amplitude", "outside"),
        ({**PLANE, "wiggle": {"amplitude": [0, 0, 0], "period": 0.1}}, "wiggle.amplitude", "non-zero"),
        (
            {**PLANE, "velocity": [0, 0, 0.1], "wiggle": {"amplitude": [0, 0, 0.001], "period": 0.1}},
            "wiggle",
            "at most one motion",
        ),
        (
            {**MESH, "rotate": {"axis": [0, 0, 0], "point": [0, 0, 0], "period": 1.0}},
            "rotate.axis",
            "non-zero",
        ),
        ({**MESH, "rotate": {"axis": [0, 0, 1], "point": [0, 0, 0], "period": -1.0}}, "rotate.period", "> 0"),
        (
            {**MESH, "rotate": {"axis": [0, 0, 1], "point": [0, 0, 0], "perod": 1.0}},
            "rotate.perod",
            "did you mean 'period'",
        ),
        (
            {
                **MESH,
                "rotate": {"axis": [0, 0, 1], "point": [0, 0, 0], "period": 1.0},
                "wiggle": {"amplitude": [0, 0, 0.001], "period": 0.1},
            },
            "wiggle",
            "at most one motion",
        ),
    ],
)
def test_a_bad_wall_motion_is_refused_with_its_path(wall, where, fragment):
    with pytest.raises(ConfigError) as exc:
        parse_scene(_scene(wall), base_dir=ROOT)
    assert exc.value.path == f"dem.walls[0].{where}", str(exc.value)
    assert fragment in exc.value.message, exc.value.message


def test_a_valid_wall_motion_reaches_the_engine_spec(tmp_path):
    """A parsed wall's motion becomes the spec's, and the fix move/mesh line is built from it."""
    import numpy as np

    from gipsy_liggghts.stl import write_stl
    from gipsy_liggghts.wall_motion import move_command

    write_stl(
        tmp_path / "table.stl", np.array([[[-0.02, -0.02, -0.02], [0.02, -0.02, -0.02], [0, 0.02, -0.02]]])
    )
    rot = {"axis": [0, 0, 2], "point": [0.001, 0, 0], "period": 0.5}
    scene = parse_scene(_scene({**MESH, "rotate": rot}), base_dir=tmp_path)
    w = scene.dem.walls[0]
    assert w.rotate.axis == (0.0, 0.0, 1.0)
    from gipsy_liggghts.wall_motion import wall_motion_specs

    spec = wall_motion_specs(w)["rotate"]
    line = move_command("vw0", "w0", type("W", (), {"rotate": spec})())
    assert line == "fix vw0 all move/mesh mesh w0 rotate origin 0.001 0.0 0.0 axis 0.0 0.0 1.0 period 0.5"
    wig = wall_motion_specs(
        parse_scene(
            _scene({**PLANE, "wiggle": {"amplitude": [0, 0, -0.002], "period": 0.1}}), base_dir=tmp_path
        ).dem.walls[0]
    )["wiggle"]
    line = move_command("vw0", "w0", type("W", (), {"wiggle": wig})(), t0=0.025)
    # the phase of a restart at t0 = T/4: -pi/2 + 2 pi t0 / T = 0
    head = "fix vw0 all move/mesh mesh w0 viblin axis 0.0 0.0 -1.0"
    assert line == head + " order 1 amplitude 0.002 phase 0.0 period 0.1"
