# SPDX-License-Identifier: GPL-3.0-or-later
"""The coefficient of restitution a scene asks for is the one real LIGGGHTS gives.

One rule for both contact models (gipsy_liggghts.restitution): the normal damping follows from
the contact's or the materials' restitution unless a penalty contact gives ``damping``. Measured
e = |relative normal speed after| / |before| for a ball on a plane wall and a pair of balls (from
a scene, through ``gipsy_cosim.simulate``) and a ball on a chain of beam spheres (the adapter's
spec), against closed forms: e = exp(-zeta pi / sqrt(1 - zeta^2)) for the linear spring-dashpot,
and for Hertz pairs the rebound of LIGGGHTS' damping law integrated independently here
(:func:`hertz_law_restitution`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gipsy_cosim as gc
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import sphere_mass
from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.restitution import penalty_damping, penalty_restitution
from gipsy_liggghts.spec import LiggghtsSpec, Particle
from tests.support.liggghts_specs import box, penalty, rod, rod_line, steel
from tests.support.processes import gipsy

R = 0.005  # ball radius [m]
RHO = 7800.0  # ball density [kg/m^3]
KN = 1e5  # penalty stiffness [N/m]
V = 1.0  # impact (relative) speed [m/s]
DT = 1e-6  # DEM step [s]


def hertz_law_restitution(e: float, h: float = 2.5e-4) -> float:
    """The rebound of LIGGGHTS' Hertz damping law, integrated with RK4 (independent of LIGGGHTS).

    LIGGGHTS (normal_model_hertz.h): F = kn delta + gn v with kn = 4/3 Y* sqrt(R* delta) and
    gn = 2 sqrt(5/6) |beta| sqrt(2 Y* sqrt(R* delta) m*), beta = ln e / sqrt(ln^2 e + pi^2).
    Scaled by delta_0 and t_0 (m* delta_0'' = -4/3 Y* sqrt(R*) delta_0^(3/2) sets t_0), that is
    x'' = -x^(3/2) - sqrt(5) |beta| x^(1/4) x' from x = 0, x' = 1, for any m*, R*, Y* and speed; the
    rebound is -x' where x returns to 0. RK4 with step h: the rebound moves by 1e-6 from h = 1e-3
    to 2.5e-4.
    """
    ln = math.log(e)
    c = math.sqrt(5.0) * abs(ln) / math.sqrt(ln * ln + math.pi**2)

    def acc(x: float, v: float) -> float:
        x = max(x, 0.0)
        return -(x**1.5) - c * x**0.25 * v

    x, v = 0.0, 1.0
    while True:
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + h / 2 * k1v, acc(x + h / 2 * k1x, v + h / 2 * k1v)
        k3x, k3v = v + h / 2 * k2v, acc(x + h / 2 * k2x, v + h / 2 * k2v)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
        xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if xn < 0.0 < x:
            s = x / (x - xn)
            return -(v + s * (vn - v))
        x, v = xn, vn


def _scene(model: str, pair: bool, e: float = 0.5, **contact: float) -> dict:
    """A ball onto a plane wall (or two balls head on) at relative speed V, no gravity."""
    ball = {"young": 1e8, "poisson": 0.3, "density": RHO, "restitution": e}
    gap = 1e-5
    if pair:
        parts = [
            {"material": "ball", "radius": R, "position": [0, 0, -R - gap], "velocity": [0, 0, V / 2]},
            {"material": "ball", "radius": R, "position": [0, 0, R + gap], "velocity": [0, 0, -V / 2]},
        ]
        walls, between = [], ["ball", "ball"]
    else:
        parts = [{"material": "ball", "radius": R, "position": [0, 0, R + gap], "velocity": [0, 0, -V]}]
        walls = [{"plane": True, "point": [0, 0, 0], "normal": [0, 0, 1], "material": "plate"}]
        between = ["ball", "plate"]
    if model == "penalty":
        contact = {"stiffness": KN} | contact
    h, end = 10 * DT, 1.5e-3  # coupling step (10 DEM substeps) and end: the contact is over by 0.8 ms
    return {
        "name": "bounce",
        "time": {"dt": h, "end": end},
        "output": {"every": end, "paraview": False},
        "dem": {
            "domain": [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]],
            "materials": {"ball": ball, "plate": {"young": 1e8, "poisson": 0.3, "density": RHO}},
            "particles": parts,
            "walls": walls,
        },
        "contact": [{"between": between, "model": model, **contact}],
        "coupling": {"substeps": 10},
    }


def _rebound(scene: dict, out) -> float:
    with gc.simulate(scene, out_dir=out) as sim:
        sim.run()
        vz = sim.particles()["velocity"][:, 2]
    return float(abs(vz[-1] - vz[0]) / V) if len(vz) == 2 else float(vz[0] / V)


@pytest.mark.engine
@pytest.mark.mpi
@pytest.mark.parametrize("pair", [False, True], ids=["wall", "pair"])
def test_penalty_restitution_from_the_material(tmp_out, pair):
    """No ``damping``: the material's e = 0.5 (it rebounded with e = 1.000 before)."""
    e = 0.5
    m = sphere_mass(RHO, R)
    m_eff = m / 2 if pair else m
    zeta = penalty_damping(KN, e, m_eff) / (2 * math.sqrt(KN * m_eff))
    e_ref = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))  # the closed form of the dashpot
    measured = _rebound(_scene("penalty", pair, e), tmp_out)
    # The contact starts and ends between two steps: the damping force c v is missed or added for
    # up to one step at each end, an impulse of at most 2 c V dt against m_eff V, i.e.
    # 4 zeta omega dt (4.3e-3 on the wall, 6.1e-3 for the pair; measured 4e-4 and 3e-4).
    tol = 4 * zeta * math.sqrt(KN / m_eff) * DT
    assert abs(measured - e_ref) < tol, f"e = {measured:.5f}, closed form {e_ref:.5f} (tolerance {tol:.2g})"


@pytest.mark.engine
def test_penalty_damping_given_is_used_as_is(tmp_out):
    """``damping`` [N s/m] wins over the material's e: the rebound is the dashpot's for that c."""
    m = sphere_mass(RHO, R)
    c = 0.2 * 2 * math.sqrt(KN * m)  # 20 % of critical
    e_ref = penalty_restitution(KN, c, m)
    zeta = 0.2
    assert abs(e_ref - math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))) < 1e-12
    measured = _rebound(_scene("penalty", False, 1.0, damping=c), tmp_out)
    tol = 4 * zeta * math.sqrt(KN / m) * DT  # as above
    assert abs(measured - e_ref) < tol, f"e = {measured:.5f}, closed form {e_ref:.5f}"


@pytest.mark.engine
@pytest.mark.parametrize("pair", [False, True], ids=["wall", "pair"])
@pytest.mark.parametrize("e", [0.5, 0.8])
def test_hertz_restitution_is_liggghts_damping_law(tmp_out, pair, e):
    e_ref = hertz_law_restitution(e)
    # the law is built to give the e it is given (Tsuji's form; the integral says so to 1e-5)
    assert abs(e_ref - e) < 1e-5, e_ref
    measured = _rebound(_scene("hertz", pair, e), tmp_out)
    # One step at each end of a contact of ~0.7 ms (Hertz, 1 m/s; 2 dt / t_c = 3e-3): unlike the
    # dashpot, the Hertz force (damping included) vanishes at zero overlap, so the error is far
    # smaller (measured 1e-4); 2 dt / t_c bounds it.
    tol = 3e-3
    assert abs(measured - e_ref) < tol, f"e = {measured:.5f}, LIGGGHTS' law {e_ref:.5f}"


@pytest.mark.engine
@pytest.mark.parametrize("model", ["penalty", "hertz"])
def test_restitution_on_a_beam(tmp_out, model):
    """A ball onto a chain of beam spheres (the pair style, not a wall): e from the material."""
    e, rb = 0.5, 0.002
    mats = {"ball": steel(e, young=1e8), "rod": steel(1.0, young=2e11)}
    spec = LiggghtsSpec(
        domain=box(),
        dt=DT,
        output_dir=tmp_out,
        materials=mats,
        gravity=(0, 0, 0),
        particles=[Particle("ball", R, (0.0, 0.0, R + rb + 1e-5), (0, 0, -V))],
        beams=[rod(rod_line(11, 0.02), "rod", rb)],  # spheres 4 mm apart: the ball touches only one
        contacts=[penalty(("ball", "rod"), KN)] if model == "penalty" else [],  # default: hertz
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    eng.advance(3e-3)  # the Hertz contact on a 2 mm sphere lasts about 1.8 ms
    v = eng.particles().velocity[0]
    eng.finalize()
    m = sphere_mass(RHO, R)
    if model == "penalty":
        zeta = penalty_damping(KN, e, m) / (2 * math.sqrt(KN * m))
        e_ref, tol = e, 4 * zeta * math.sqrt(KN / m) * DT  # as on the wall
    else:
        e_ref, tol = hertz_law_restitution(e), 3e-3  # as on the wall (a stiffer, shorter contact)
    assert abs(v[2] / V - e_ref) < tol, f"e = {v[2] / V:.5f}, expected {e_ref:.5f}"


def test_damping_and_restitution_in_one_entry_is_an_error():
    scene = _scene("penalty", False, damping=0.1, restitution=0.5)
    with pytest.raises(ConfigError) as err:
        gc.load(scene)
    assert err.value.path == "contact[0].damping"
    assert "restitution" in err.value.message


def test_hertz_damping_is_an_error():
    with pytest.raises(ConfigError) as err:
        gc.load(_scene("hertz", False, damping=0.1))
    assert err.value.path == "contact[0].damping"


@pytest.mark.engine
def test_validate_warns_when_damping_contradicts_the_material(tmp_path):
    """``gipsy validate`` names both YAML paths when a given damping undoes a stated restitution."""
    import yaml

    m = sphere_mass(RHO, R)
    scene = _scene("penalty", False, 0.5, damping=0.05 * 2 * math.sqrt(KN * m))  # 5 % of critical
    e_given = math.exp(-0.05 * math.pi / math.sqrt(1 - 0.05**2))  # 0.8545
    path = tmp_path / "bounce.yaml"
    path.write_text(yaml.safe_dump(scene))
    res = gipsy("validate", str(path))
    assert res.returncode == 0, res.stderr
    line = next(s for s in (res.stdout + res.stderr).splitlines() if "contact[0].damping" in s)
    assert "dem.materials.ball.restitution" in line and f"restitution {e_given:.3g}," in line, line
    scene["contact"][0].pop("damping")  # the rule alone: no warning
    path.write_text(yaml.safe_dump(scene))
    res = gipsy("validate", str(path))
    assert res.returncode == 0 and "restitution" not in res.stdout + res.stderr, res.stdout + res.stderr


def test_restitution_of_damping_inverts_damping_of_restitution():
    for e in (0.1, 0.5, 0.9, 0.999):
        c = penalty_damping(KN, e, 2e-3)
        assert abs(penalty_restitution(KN, c, 2e-3) - e) < 1e-12
    assert penalty_restitution(KN, 2 * math.sqrt(KN * 2e-3), 2e-3) == 0.0  # critical: no rebound
    assert np.isclose(penalty_restitution(KN, 0.0, 2e-3), 1.0)
