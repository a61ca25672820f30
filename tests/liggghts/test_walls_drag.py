# SPDX-License-Identifier: GPL-3.0-or-later
"""STL and moving walls, drag laws and rolling friction against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import Drag, LiggghtsSpec, Particle, PlaneWall, StlWall
from gipsy_liggghts.stl import read_stl
from tests.support.liggghts_specs import box, steel

from .cases import sphere_mass

R = 0.005


def _binary_stl(path, tris):
    import struct

    with open(path, "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", len(tris)))
        for t in tris:
            fh.write(struct.pack("<12fH", 0, 0, 1, *np.asarray(t, np.float32).ravel(), 0))


@pytest.mark.engine
def test_moving_stl_floor_launches_a_resting_sphere_at_twice_its_speed(tmp_out):
    """Elastic impact with a wall moving at u: a sphere at rest leaves at 2 u (binary STL input)."""
    u = 0.4
    floor = np.array(
        [
            [[-0.04, -0.04, -0.02], [0.04, -0.04, -0.02], [0.04, 0.04, -0.02]],
            [[-0.04, -0.04, -0.02], [0.04, 0.04, -0.02], [-0.04, 0.04, -0.02]],
        ]
    )
    path = tmp_out / "floor.stl"
    _binary_stl(path, floor)
    assert np.allclose(read_stl(path), floor)
    spec = LiggghtsSpec(
        domain=box(),
        dt=1e-7,
        output_dir=tmp_out / "run",
        materials={"s": steel(e=1.0)},
        gravity=(0, 0, 0),
        particles=[Particle("s", R, (0.003, 0.001, -0.02 + R + 2e-5))],
        walls=[StlWall("floor", path, "s", velocity=(0, 0, u))],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    for _ in range(100):
        eng.advance(1e-5)
    v = eng.particles().velocity[0]
    eng.finalize()
    # 1e-3: elastic Hertz (e = 1) against an infinitely heavy wall is exact up to O(dt^2) integration
    assert abs(v[2] / (2 * u) - 1) < 1e-3, v


@pytest.mark.engine
def test_moving_plane_refuses_to_leave_the_domain(tmp_out):
    from gipsy_cosim.errors import ConfigError

    spec = LiggghtsSpec(
        domain=box(),
        dt=1e-5,
        output_dir=tmp_out,
        materials={"s": steel()},
        particles=[Particle("s", R, (0, 0, 0))],
        walls=[PlaneWall("lid", "z", 0.04, "s", (0, 0, 1.0))],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    eng.advance(1e-3)
    with pytest.raises(ConfigError, match="expected the wall to stay in the domain"):
        eng.advance(1e-2)
    eng.finalize()


@pytest.mark.engine
@pytest.mark.parametrize("law", ["linear", "quadratic"])
def test_drag_decelerates_a_free_sphere_as_the_closed_form(tmp_out, law):
    mat = steel()
    m, v0, c = sphere_mass(mat, R), 2.0, 0.05
    spec = LiggghtsSpec(
        domain=box(0.2),
        dt=1e-5,
        output_dir=tmp_out,
        materials={"s": mat},
        gravity=(0, 0, 0),
        particles=[Particle("s", R, (-0.15, 0, 0), (v0, 0, 0))],
        drag=Drag(law, c),
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    eng.advance(0.05)
    v = eng.particles().velocity[0, 0]
    eng.finalize()
    t = 0.05
    ref = v0 * math.exp(-c * t / m) if law == "linear" else v0 / (1 + c * v0 * t / m)
    assert ref < 0.9 * v0  # the drag acts noticeably
    # 1e-4: the drag is evaluated at the half-step velocity (post_force of velocity Verlet), a
    # first-order error of order c dt / m = 1.2e-4 (measured: 2.4e-5 linear, 3.3e-5 quadratic)
    assert abs(v / ref - 1) < 1e-4, (v, ref)


@pytest.mark.engine
def test_rolling_friction_decelerates_a_rolling_sphere_at_5_7_mu_r_g(tmp_out):
    """cdt rolling resistance: torque mu_r R F_n opposing the spin; rolling: a = 5/7 mu_r g."""
    mu_r, v0, g = 0.05, 0.3, 9.81
    mat = steel(e=0.3, mu=0.5, rolling_friction=mu_r)
    spec = LiggghtsSpec(
        domain=box(0.1),
        dt=2e-6,
        output_dir=tmp_out,
        materials={"s": mat},
        gravity=(0, 0, -g),
        particles=[Particle("s", R, (-0.08, 0, R + 1e-7), (v0, 0, 0), (0, v0 / R, 0))],
        walls=[PlaneWall("floor", "z", 0.0, "s")],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    t, vx = [], []
    for _ in range(100):
        eng.advance(2e-4)
        t.append(eng.time)
        vx.append(eng.particles().velocity[0, 0])
    eng.finalize()
    a = -np.polyfit(np.array(t[10:]), np.array(vx[10:]), 1)[0]
    # 2 %: the cdt torque arm is the sphere radius less part of the overlap (~1e-3 R) and the
    # tangential spring adds small oscillations about pure rolling; both far below 2 %.
    assert abs(a / (5 / 7 * mu_r * g) - 1) < 0.02, (a, 5 / 7 * mu_r * g)
