# SPDX-License-Identifier: GPL-3.0-or-later
"""A sphere sliding on a plane with no initial spin rolls without slip at t = 2 v0 / (7 mu g)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import LiggghtsSpec, Particle, PlaneWall
from tests.support.liggghts_specs import box, steel

from .cases import crossings, sphere_mass

R, V0, MU, G = 0.005, 0.5, 0.3, 9.81


@pytest.mark.engine
def test_sliding_sphere_starts_rolling_at_the_analytic_time(tmp_out):
    mats = {"ball": steel(e=0.3, mu=MU), "plate": steel(e=0.3, mu=MU)}
    ball = mats["ball"]
    m = sphere_mass(ball, R)
    y_eff = 1.0 / (2 * (1 - ball.poisson**2) / ball.young)
    # Start 0.1 um above the plane: a contact that already exists at LIGGGHTS' setup gets an
    # uncapped tangential damping force in the setup force call (one spurious kick); a contact
    # made during a step does not. The small drop does not change the friction impulse, which is
    # mu times the normal impulse = mu m g t while sliding.
    delta = -1e-7
    assert (3 * m * G / (4 * y_eff * math.sqrt(R))) ** (2 / 3) < 1e-5  # static overlap << R
    spec = LiggghtsSpec(
        domain=box(0.1),
        dt=2e-6,
        output_dir=tmp_out,
        materials=mats,
        gravity=(0, 0, -G),
        particles=[Particle("ball", R, (-0.08, 0.0, R - delta), (V0, 0, 0))],
        walls=[PlaneWall("floor", "z", 0.0, "plate")],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    t, slip, vx = [0.0], [V0], [V0]
    for _ in range(300):
        eng.advance(2e-4)
        p = eng.particles()
        t.append(eng.time)
        slip.append(p.velocity[0, 0] - p.spin[0, 1] * R)  # contact-point speed v_x - omega_y R
        vx.append(p.velocity[0, 0])
    eng.finalize()
    t, slip, vx = map(np.array, (t, slip, vx))
    t_ref, v_ref = 2 * V0 / (7 * MU * G), 5 * V0 / 7
    # While sliding, slip and v_x are linear in t: fit both there and intersect slip = 0 (the
    # samples after t_roll are flat, so interpolating between samples would bias by a sample).
    sliding = (slip > 0.1 * V0) & (t > 0.01 * t_ref)
    a, b = np.polyfit(t[sliding], slip[sliding], 1)
    t_roll = -b / a
    v_roll = np.polyval(np.polyfit(t[sliding], vx[sliding], 1), t_roll)
    assert crossings(t, slip, 0.0)[0] <= t_roll + 2e-4  # the sampled slip reaches 0 there too
    # 1 %: the requirement. Known deviations are far smaller: the tangential spring needs
    # mu m g / k_t / v0 ~ 1e-6 s to reach the Coulomb limit, against t_roll ~ 0.05 s.
    assert abs(t_roll / t_ref - 1) < 0.01, f"rolling from t = {t_roll:.6g} s, analytic {t_ref:.6g} s"
    assert abs(v_roll / v_ref - 1) < 0.01, f"rolling speed {v_roll:.6g} m/s, analytic {v_ref:.6g} m/s"
    # and it keeps rolling at 5 v0 / 7 afterwards (no slip: |slip| small against v0)
    after = t > 1.2 * t_ref
    assert np.all(np.abs(slip[after]) < 1e-3 * V0), (
        f"max slip after rolling {np.abs(slip[after]).max():.3g} m/s"
    )
