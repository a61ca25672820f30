# SPDX-License-Identifier: GPL-3.0-or-later
"""A sphere hits a prescribed chain of beam spheres: impulse, angular impulse and energy balances."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import LiggghtsSpec, Particle
from tests.support.liggghts_specs import box, glass, penalty, rod, rod_line, steel

R, RB, N = 0.005, 0.002, 21  # particle radius, beam radius, spheres on the chain


def chain(z: float = 0.0) -> np.ndarray:
    return rod_line(N, 0.02, z=z)


def _engine(tmp_out, e: float, mu: float, v0, x0, **kw) -> LiggghtsEngine:
    mats = {"ball": glass(e, mu, young=1e8), "rod": steel(e, mu, young=2e11)}
    spec = LiggghtsSpec(
        domain=box(),
        dt=1e-7,
        output_dir=tmp_out,
        materials=mats,
        gravity=(0, 0, 0),
        particles=[Particle("ball", R, x0, v0)],
        beams=[rod(chain(), "rod", RB)],
        contacts=[penalty(("ball", "rod"), 2e5, friction=mu)],
        **kw,
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    return eng


@pytest.mark.engine
@pytest.mark.mpi
def test_force_read_back_equals_particle_momentum_change(tmp_out):
    v0 = (0.3, 0.1, -1.0)
    eng = _engine(tmp_out, e=0.6, mu=0.3, v0=v0, x0=(0.0011, 0.0003, R + RB + 1e-5))
    p0 = eng.particles()
    m, inertia = p0.mass[0], 0.4 * p0.mass[0] * R**2
    impulse, ang_impulse, h = np.zeros(3), np.zeros(3), 5e-6
    centres = chain()
    touched = False
    worst, v_prev = 0.0, p0.velocity[0]
    for k in range(200):
        eng.advance(h)
        f, mom = eng.read("rod", "contact_force"), eng.read("rod", "contact_moment")
        if k == 0:  # before the particle arrives: the overlapping chain spheres exert nothing on each other
            assert not np.any(f) and not np.any(mom)
        touched |= bool(np.any(f))
        impulse += f.sum(axis=0) * h  # time averages times the interval = impulse on the structure
        ang_impulse += (np.cross(centres, f) + mom).sum(axis=0) * h  # about the origin
        v_now = eng.particles().velocity[0]
        # balance advance by advance (50 DEM steps each, contacts starting and ending inside them)
        worst = max(worst, float(np.abs(f.sum(axis=0) * h + m * (v_now - v_prev)).max()))
        v_prev = v_now
    p1 = eng.particles()
    eng.finalize()
    assert touched
    dp = m * (p1.velocity[0] - p0.velocity[0])
    dl = m * (
        np.cross(p1.position[0], p1.velocity[0]) - np.cross(p0.position[0], p0.velocity[0])
    ) + inertia * (p1.spin[0] - p0.spin[0])
    assert np.linalg.norm(p1.spin[0]) > 1.0  # friction did spin the particle
    # 0.5 % is the bound; the balance is exact up to round-off: velocity Verlet changes
    # momentum by dt (F_0 / 2 + F_1 + ... + F_n / 2) over n steps, which is what the engine sums, and
    # LIGGGHTS applies the pair torques at one common contact point, so 1e-9 relative holds.
    assert np.allclose(-impulse, dp, rtol=0, atol=1e-9 * np.linalg.norm(dp)), (impulse, dp)
    assert worst < 1e-9 * np.linalg.norm(dp), f"largest per-advance impulse imbalance {worst:.3g} N s"
    assert np.allclose(-ang_impulse, dl, rtol=0, atol=1e-9 * np.linalg.norm(dl)), (ang_impulse, dl)


@pytest.mark.engine
@pytest.mark.mpi
def test_work_on_a_moving_chain_equals_the_particles_energy_loss(tmp_out):
    """Elastic, frictionless: the energy the particle loses is the work done on the moving beam."""
    u = np.array([0.0, 0.0, 0.5])  # the chain moves up, into the particle
    eng = _engine(tmp_out, e=1.0, mu=0.0, v0=(0.0, 0.0, -1.0), x0=(0.0011, 0.0, R + RB + 1e-5))
    e0 = eng.energy()
    h = 5e-6
    for k in range(60):
        eng.write("rod", "surface_position", chain(u[2] * (k + 1) * h))
        eng.write("rod", "surface_velocity", np.tile(u, (N, 1)))
        eng.advance(h)
    e1 = eng.energy()
    p = eng.particles()
    eng.finalize()
    assert p.velocity[0, 2] > 0  # it bounced off
    d_kin = e1["kinetic_translational"] - e0["kinetic_translational"]
    work = e1["work_rod"] - e0["work_rod"]
    # elastic rebound from a wall moving at u: v' = -v + 2 u, so the particle gains energy and the
    # beam's work is negative. 1e-3: the work is summed per step (F v dt), a quadrature whose
    # error against the exact exchange is O(dt^2) over a contact resolved by ~500 steps.
    assert d_kin > 0 and abs(-work / d_kin - 1) < 1e-3, (d_kin, work)
    v_ref = 1.0 + 2 * u[2]
    assert abs(p.velocity[0, 2] / v_ref - 1) < 2e-3, (p.velocity[0], v_ref)


@pytest.mark.engine
def test_end_of_step_average_is_the_verlet_end_force(tmp_out):
    """load_average = end_of_step, one DEM step per advance: the particle's momentum change over
    a step is -h (f_n + f_n+1) / 2 (velocity Verlet), and over the contact the impulses agree."""
    eng = _engine(
        tmp_out,
        e=0.6,
        mu=0.0,
        v0=(0.0, 0.0, -1.0),
        x0=(0.0011, 0.0, R + RB + 1e-6),
        load_average="end_of_step",
    )
    h = eng.spec.dt
    v, f = [eng.particles().velocity[0, 2]], [0.0]
    for _ in range(3000):
        eng.advance(h)
        v.append(eng.particles().velocity[0, 2])
        f.append(eng.read("rod", "contact_force")[:, 2].sum())
    eng.finalize()
    v, f = np.array(v), np.array(f)
    m = 2500.0 * 4 / 3 * np.pi * R**3
    dp = m * np.diff(v)
    assert np.abs(f).max() > 1.0 and f[-1] == 0.0  # a whole contact in the window
    # round-off of the sums (1e-9 of the peak force)
    assert np.abs(dp / h + 0.5 * (f[1:] + f[:-1])).max() < 1e-9 * np.abs(f).max()
    assert abs(dp.sum() + h * f.sum()) < 1e-9 * abs(dp.sum())
