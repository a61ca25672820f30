# SPDX-License-Identifier: GPL-3.0-or-later
"""Wiggling and rotating walls (LIGGGHTS' fix move/mesh viblin / rotate) against closed forms.

- A sphere resting on a floor that moves as ``z_w = A sin(w t)`` (a plane, meshed by the engine):
  the floor's acceleration is ``-A w^2 sin(w t)``; the sphere stays on it while the floor's
  downward acceleration is below g, i.e. always if ``A w^2 < g``, and otherwise leaves it at the
  first ``sin(w t*) = g / (A w^2)``. The sphere starts with the floor's velocity ``A w`` at the
  overlap of its weight (Hertz, so no start-up impact).
- A sphere on a square turntable (an STL mesh rotating about z at W): friction carries it round
  on a circle at 2 W / 7 (it rolls without slip; the closed form of a ball on a turntable). The
  same numbers serially and on 2 ranks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import LiggghtsSpec, Material, Particle, PlaneWall, StlWall
from gipsy_liggghts.wall_motion import RotateSpec, WiggleSpec
from tests.support.liggghts_specs import box

from .cases import sphere_mass

pytestmark = pytest.mark.engine

R, G = 0.005, 9.81
SOFT = Material(1e6, 0.3, 2500.0, 0.3, 0.5)  # soft glass, damped contacts (restitution 0.3)
DT = 1e-4  # a tenth of the Rayleigh time (1.4 ms)


def _rest_overlap(m: float) -> float:
    """Hertz overlap under the weight m g, sphere on a wall of the same material."""
    e_star = SOFT.young / (2 * (1 - SOFT.poisson**2))
    return (3 * m * G / (4 * e_star * math.sqrt(R))) ** (2 / 3)


def _write_on_rank_0(path, tris) -> None:
    """The STL written once, then seen by every rank (every rank writing it races: a rank could
    find it missing, refuse the scene alone, and leave the other in a collective)."""
    from mpi4py import MPI

    from gipsy_liggghts.stl import write_stl

    world = MPI.COMM_WORLD
    if world.rank == 0:
        write_stl(path, tris)
    world.Barrier()


def _floor_run(tmp_out, peak: float, periods: float):
    """Floor at z = -0.02 wiggling with A = 5 mm and A w^2 = peak g; (t, v_z, contact force z)."""
    A = 0.005
    w = math.sqrt(peak * G / A)
    m = sphere_mass(SOFT, R)
    z0 = -0.02 + R - _rest_overlap(m)
    spec = LiggghtsSpec(
        domain=box(),
        dt=DT,
        output_dir=tmp_out / "run",
        materials={"s": SOFT},
        gravity=(0, 0, -G),
        particles=[Particle("s", R, (0.011, -0.007, z0), velocity=(0.0, 0.0, A * w))],  # off the diagonal
        walls=[PlaneWall("floor", "z", -0.02, "s", wiggle=WiggleSpec((0.0, 0.0, A), 2 * math.pi / w))],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    n = round(periods * 2 * math.pi / w / DT)
    t, v, f = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n):
        eng.advance(DT)
        t[k] = (k + 1) * DT
        v[k] = eng.particles().velocity[0, 2]
        f[k] = eng.particle_forces()[1][0, 2] + m * G  # the contact's part of the total force
    # the forces-only gather of the frames is the full gather's forces, bit for bit
    full = eng._require().gather(eng._tags(), forces=True)
    assert full["f"].tobytes() == eng.particle_forces()[1].tobytes() and full["f"].any()
    eng.finalize()
    return A, w, m, t, v, f


def test_a_sphere_rides_a_floor_that_wiggles_below_one_g(tmp_out):
    """``A w^2 = 0.5 g``, two periods: the contact force never vanishes and the sphere moves with the
    floor. Tolerances: its velocity within 3 % of ``A w`` of the floor's (measured 2 %: the start-up
    below, and the contact spring's own frequency, ~600 rad/s, is 20 w: a quasi-static lag of
    (w/w_c)^2 ~ 0.3 %); after a start-up of 0.05 s (the start overlap, from the Hertz formula, holds
    ~14 % more than the weight in LIGGGHTS; the damped contact settles in ~8 of its periods) the contact
    force within 1 % of ``m g`` of ``m (g - A w^2 sin w t)`` (measured 0.17 %)."""
    A, w, m, t, v, f = _floor_run(tmp_out, 0.5, 2.0)
    assert f.min() > 0.2 * m * G  # always in contact (the least is m g (1 - 0.5))
    assert np.abs(v - A * w * np.cos(w * t)).max() < 0.03 * A * w
    late = t > 0.05
    assert np.abs(f - m * (G - A * w * w * np.sin(w * t)))[late].max() < 0.01 * m * G


def test_a_sphere_leaves_a_floor_that_wiggles_above_one_g_at_the_closed_form_phase(tmp_out):
    """``A w^2 = 2 g``: contact is lost at ``w t* = asin(1/2) = pi/6``; then free flight (-g).

    Lost: the contact force no longer pushes. Tolerance on the phase: 0.05 rad (a sample is w dt =
    0.006 rad; the separation falls in the start-up of the soft damped contact, whose overlap
    oscillation (see the test above) has not died out at t* = 8 ms: measured 0.495 rad, 0.029 early).
    Then, at the end (a quarter period, the sphere ~0.7 mm above the floor), free flight: -g.
    """
    A, w, m, t, v, f = _floor_run(tmp_out, 2.0, 0.25)
    lost = np.flatnonzero(f <= 1e-12 * m * G)
    assert lost.size, "the sphere never left the floor"
    phase = w * t[lost[0]]
    print(f"separation phase {phase:.4f} rad, closed form {math.pi / 6:.4f}")
    assert abs(phase - math.pi / 6) < 0.05, phase
    assert np.allclose(np.diff(v[-10:]) / DT, -G, rtol=1e-6)  # free flight
    assert np.all(f[-10:] == 0.0)


def _square(half: float, z: float) -> np.ndarray:
    c = np.array([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]])
    return np.array([[c[0], c[1], c[2]], [c[0], c[2], c[3]]])


@pytest.mark.mpi  # (the floor tests read the sphere at each of 4000 steps: serial only)
def test_a_sphere_on_a_turntable_rolls_round_at_two_sevenths_of_its_angular_speed(tmp_out):
    """A square table (STL) turning about z through the origin at ``W = 2 pi`` rad/s; a sphere set
    down co-moving with it at ``r0 = (rho, 0)`` (velocity ``W x r0``, no slip at the contact).

    Friction without slip makes a uniform sphere on a turntable orbit a fixed circle at ``2 W / 7``
    (``dv/dt = (2/7) W z x v``, from ``m dv/dt = F``, ``(2/5) m a^2 dw/dt = -a z x F`` and the
    rolling constraint; e.g. Weltner, Am. J. Phys. 47 (1979) 984): centre ``r0 + z x v0 / k`` with
    ``k = 2 W / 7``, radius ``3.5 rho``. After half an orbit (``k t = pi``) the sphere is at
    ``(-6 rho, 0)``. Tolerance 3 % of the orbit's radius, measured 2.1 %: the sphere rolls on a
    lever shorter than its radius by the contact overlap (``delta / a`` = 0.8 % under its weight),
    which makes ``k`` ~1 % larger and the orbit ~1 % smaller (observed: radius -1.1 %, angle
    +0.018 rad); no slip (the friction needed, ``m k |v|``, is 1 % of ``mu m g``).
    This checks the mesh's own velocity field: a table LIGGGHTS turned without its node velocities
    would brake the sphere instead.
    """

    path = tmp_out / "table.stl"
    _write_on_rank_0(path, _square(0.04, -0.02))
    period, rho = 1.0, 0.005
    w = 2 * math.pi / period
    m = sphere_mass(SOFT, R)
    z0 = -0.02 + R - _rest_overlap(m)
    spec = LiggghtsSpec(
        domain=box(0.06),
        dt=DT,
        output_dir=tmp_out / "run",
        materials={"s": SOFT},
        gravity=(0, 0, -G),
        particles=[Particle("s", R, (rho, 0.0, z0), velocity=(0.0, w * rho, 0.0))],
        walls=[StlWall("table", path, "s", rotate=RotateSpec((0, 0, 1), (0, 0, 0), period))],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    k = 2 * w / 7
    steps = round(math.pi / k / DT)
    eng.advance(steps * DT)
    x = eng.particles().position[0]
    eng.finalize()
    t = steps * DT
    c = np.array([rho - 3.5 * rho, 0.0])
    ref = c + 3.5 * rho * np.array([math.cos(k * t), math.sin(k * t)])
    print(f"after {t:.4f} s: {x[:2]} (closed form {ref})")
    assert np.linalg.norm(x[:2] - ref) < 0.03 * 3.5 * rho, (x, ref)


@pytest.mark.mpi
def test_a_wall_motion_that_leaves_the_domain_is_refused(tmp_out):
    from gipsy_cosim.errors import ConfigError

    path = tmp_out / "big.stl"
    _write_on_rank_0(path, _square(0.04, -0.02))  # corners at radius 0.057 > the box's 0.05
    spec = LiggghtsSpec(
        domain=box(),
        dt=DT,
        output_dir=tmp_out / "run",
        materials={"s": SOFT},
        particles=[Particle("s", R, (0.0, 0.0, 0.0))],
        walls=[StlWall("table", path, "s", rotate=RotateSpec((0, 0, 1), (0, 0, 0), 1.0))],
    )
    eng = LiggghtsEngine(spec)
    with pytest.raises(ConfigError, match="walls.table.rotate"):
        eng.initialize()
