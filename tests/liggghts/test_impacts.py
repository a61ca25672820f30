# SPDX-License-Identifier: GPL-3.0-or-later
"""Normal impacts on a rigid plane against closed forms (Hertz; linear spring-dashpot)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.script import penalty_damping
from gipsy_liggghts.spec import Contact, ContactRule, LiggghtsSpec, Particle, PlaneWall
from tests.support.liggghts_specs import box, steel

from .cases import crossings, hertz_duration_exact, sphere_mass

R = 0.005  # sphere radius [m]
V0 = 1.0  # impact speed [m/s]


def _drop(tmp_out, contact: Contact | None, e: float, dt: float, window: float, sample: float):
    mats = {"ball": steel(e), "plate": steel(e, young=3e8)}
    rules = [ContactRule(("ball", "floor"), contact)] if contact else []
    spec = LiggghtsSpec(
        domain=box(),
        dt=dt,
        output_dir=tmp_out,
        materials=mats,
        gravity=(0, 0, 0),
        particles=[Particle("ball", R, (0.001, -0.002, R + 2e-5), (0, 0, -V0))],
        walls=[PlaneWall("floor", "z", 0.0, "plate")],
        contacts=rules,
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    t, z, vz = [0.0], [R + 2e-5], [-V0]
    for _ in range(int(round(window / sample))):
        eng.advance(sample)
        p = eng.particles()
        t.append(eng.time)
        z.append(p.position[0, 2])
        vz.append(p.velocity[0, 2])
    eng.finalize()
    return spec, np.array(t), np.array(z), np.array(vz)


@pytest.mark.engine
def test_hertz_impact_duration_and_elastic_rebound(tmp_out):
    spec, t, z, vz = _drop(tmp_out, None, e=1.0, dt=1e-7, window=7e-4, sample=2e-6)
    ball, plate = spec.materials["ball"], spec.materials["plate"]
    y_eff = 1.0 / ((1 - ball.poisson**2) / ball.young + (1 - plate.poisson**2) / plate.young)
    t_ref = hertz_duration_exact(sphere_mass(ball, R), R, y_eff, V0)
    tc = crossings(t, z, R)
    assert len(tc) == 2, f"expected one contact (2 crossings of z = R), got {tc}"
    duration = tc[1] - tc[0]
    # 1 %: the requirement. The numerical error is far smaller: velocity Verlet with
    # t_c / dt ~ 5000 steps, and crossing times interpolated linearly where z is linear in t.
    assert abs(duration / t_ref - 1) < 0.01, f"contact {duration:.6g} s, Hertz {t_ref:.6g} s"
    # elastic at restitution 1 (1 %, the requirement; Verlet conserves energy to O(dt^2))
    assert abs(vz[-1] / V0 - 1) < 0.01, f"rebound speed {vz[-1]:.6g} m/s for impact {V0} m/s"


@pytest.mark.engine
def test_penalty_impact_duration_and_restitution(tmp_out):
    kn, e = 1e5, 0.5
    spec, t, z, vz = _drop(
        tmp_out, Contact("penalty", stiffness=kn, restitution=e), e=0.9, dt=1e-7, window=9e-4, sample=2e-6
    )
    m = sphere_mass(spec.materials["ball"], R)
    gamma = penalty_damping(kn, e, m)  # absolute damping [N s/m] the engine derives from e
    omega0 = math.sqrt(kn / m)
    zeta = gamma / (2 * math.sqrt(kn * m))
    t_ref = math.pi / (omega0 * math.sqrt(1 - zeta**2))
    e_ref = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert abs(e_ref - e) < 1e-12  # the conversion e -> damping is the closed form's inverse
    tc = crossings(t, z, R)
    assert len(tc) == 2, f"expected one contact (2 crossings of z = R), got {tc}"
    # 1 %: the requirement (pi/omega_d resolved by ~6500 steps; see the Hertz test)
    assert abs((tc[1] - tc[0]) / t_ref - 1) < 0.01, f"contact {tc[1] - tc[0]:.6g} s, pi/omega_d {t_ref:.6g} s"
    assert abs(vz[-1] / V0 / e - 1) < 0.01, f"restitution {vz[-1] / V0:.6g}, expected {e}"
