# SPDX-License-Identifier: GPL-3.0-or-later
"""Cohesion (LIGGGHTS ``cohesion sjkr``) against its closed-form pull-off force.

A sphere hangs below a surface it overlaps, pulled away by gravity (the only load). Under a pull
of 0.9 F_off it is started at rest at the overlap of the stable branch where the closed form says
the cohesion, the Hertz force and the pull balance (:func:`gipsy_liggghts.cohesion.pull_off`): it
must stay there. Under 1.1 F_off there is no balance; started at the overlap delta* of the largest
attraction it must leave. Surfaces: a plane (a primitive wall), an STL-like mesh plane (the mesh
wall fix, which shells use too), and a beam's contact sphere of the same radius (the pair style:
the sphere-sphere area law, c = 1/4). Marked mpi: the same runs on 2 ranks, the sphere near the
ranks' boundary.

Why 0.9 / 1.1: the two outcomes bracket F_off, so a force law off by more than 10 % (a missing
area factor, twice or half the area, the wrong radius) flips one of them; the hold run is also
checked to stay within round-off of the closed-form overlap, which tests the law at that overlap
far more tightly (1e-9 of it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from gipsy_liggghts.cohesion import EQUAL_SPHERES, WALL, net_attraction, pull_off
from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import (
    BeamSurface,
    Contact,
    ContactRule,
    LiggghtsSpec,
    Particle,
    PlaneWall,
    ShellSurface,
)
from tests.support.liggghts_specs import box, glass, plate_mesh

from .cases import sphere_mass

R, K_C, CEIL, X0 = 1e-3, 2e5, 0.02, 0.0005  # radius, energy density, surface height, x (near ranks' cut)
DT, STEPS = 2e-7, 20_000


def _e_eff(young: float, poisson: float) -> float:
    return 1.0 / (2.0 * (1.0 - poisson**2) / young)  # two bodies of one material


def _run(comm, out, surface: str, factor: float) -> tuple[float, float, float, float]:
    """Hang the sphere under ``surface`` with a pull of ``factor`` F_off.

    Returns the start overlap, the end overlap [m], F_off [N] and the mass [kg].
    """
    mat = glass(e=0.5, mu=0.0)
    mats = {"ball": mat, "top": mat}
    y_eff = _e_eff(mat.young, mat.poisson)
    sphere = surface == "sphere"
    r_eff, c = (R / 2, EQUAL_SPHERES) if sphere else (R, WALL)
    f_off, d_star = pull_off(r_eff, y_eff, K_C, c)
    m = sphere_mass(mat, R)
    q = factor * f_off
    if factor < 1.0:  # the stable branch: f(delta) = q beyond delta*
        d0 = brentq(lambda d: net_attraction(d, r_eff, y_eff, K_C, c) - q, d_star, 0.5 * R, xtol=1e-18)
    else:
        d0 = d_star
    walls, beams, shells = [], [], []
    if surface == "plane":
        walls = [PlaneWall("top", "z", CEIL, "top")]
        z0 = CEIL - R + d0
    elif surface == "mesh":
        nodes, tris = plate_mesh(4, 0.04, CEIL)
        shells = [ShellSurface("top", nodes, tris, "top")]
        z0 = CEIL - R + d0
    else:
        beams = [BeamSurface("top", R, 1, "top", positions=np.array([[X0, 0.0, CEIL]]))]
        z0 = CEIL - 2 * R + d0
    rules = [ContactRule(("ball", "top"), Contact("hertz", cohesion=K_C))]
    spec = LiggghtsSpec(
        domain=box(0.05),
        dt=DT,
        output_dir=out,
        materials=mats,
        gravity=(0.0, 0.0, -q / m),
        particles=[Particle("ball", R, (X0, 0.0, z0))],
        walls=walls,
        beams=beams,
        shells=shells,
        contacts=rules,
    )
    eng = LiggghtsEngine(spec, comm)
    eng.initialize()
    eng.advance(STEPS * DT)
    z = float(eng.particles().position[0, 2])
    eng.finalize()
    top = CEIL - R if surface == "sphere" else CEIL
    return d0, z - (top - R), f_off, m


@pytest.mark.engine
@pytest.mark.mpi
@pytest.mark.parametrize("surface", ["plane", "mesh", "sphere"])
def test_a_cohesive_contact_holds_0_9_pull_off_and_loses_1_1(surface, tmp_out, comm):
    d0, d_end, f_off, _ = _run(comm, tmp_out / "hold", surface, 0.9)
    print(
        f"{surface}: F_off {f_off:.6g} N, hold overlap {d0:.6g} m, after {STEPS} steps {d_end:.6g} m "
        f"({d_end / d0 - 1:.2g} relative)"
    )
    # stays: 1e-9 of the overlap (measured 4e-14). Round-off of the centre (4e-18 m) is 4e-13 of it;
    # a force law that differed from the closed form by a relative e would move it by e q / k ~ e
    # delta (k the contact's stiffness there), so 1e-9 catches any law error above about 1e-9.
    assert abs(d_end - d0) < 1e-9 * d0, f"moved {d_end - d0:.3g} m from the overlap {d0:.6g} m"
    d_star, d_gone, _, m = _run(comm, tmp_out / "leave", surface, 1.1)
    # leaves: the net outward force is at least 1.1 F_off - max f = 0.1 F_off, in contact or not,
    # so after T = 4 ms the gap (minus the overlap) is at least 0.1 F_off / m T^2 / 2 - delta*
    gap = 0.5 * 0.1 * f_off / m * (STEPS * DT) ** 2 - d_star
    print(f"{surface}: pulled at 1.1 F_off from delta* {d_star:.6g} m: overlap {d_gone:.6g} m (< {-gap:.3g})")
    assert gap > 0.05 * R and d_gone < -gap, f"still at overlap {d_gone:.3g} m, expected < {-gap:.3g} m"


def test_pull_off_closed_form_is_the_maximum_of_the_net_attraction():
    """The closed form is the largest f(delta) (checked on a fine grid), and f is 0 at rest."""
    for c in (WALL, EQUAL_SPHERES):
        f_off, d_star = pull_off(R, 5e6, K_C, c)
        d = np.linspace(0.0, 4 * d_star, 400_001)
        f = np.array([net_attraction(x, R, 5e6, K_C, c) for x in d[::100]])
        assert abs(f.max() / f_off - 1) < 1e-6  # grid of 4 d* / 4000: max off by O(h^2) ~ 1e-7
        assert abs(d[::100][f.argmax()] / d_star - 1) < 2e-3  # one grid step 1e-3 d*
        assert math.isclose(net_attraction(d_star, R, 5e6, K_C, c), f_off)


def _cohesion_energy(k_c: float, r_eff: float, c: float, delta: np.ndarray) -> np.ndarray:
    """-k_c * integral of A = pi (2 R* d - c d^2) from 0 to delta [J] (0 without overlap)."""
    d = np.maximum(delta, 0.0)
    return -k_c * math.pi * (r_eff * d * d - c * d**3 / 3.0)


@pytest.mark.engine
@pytest.mark.mpi
@pytest.mark.parametrize("surface", ["plane", "pair"])
def test_the_energy_books_hold_the_cohesion_energy(surface, tmp_out, comm):
    """An elastic bounce through the cohesive well: the books' contact energy is Hertz plus cohesion.

    Restitution 1 and no friction: nothing dissipates, so ``dissipated`` must stay at the step's
    energy error while the contact holds cohesion energy of up to -k_c pi R* delta^2; without the
    cohesion term it would swing by that much.
    """
    mat = glass(e=1.0, mu=0.0)
    y_eff = _e_eff(mat.young, mat.poisson)
    v = 0.5  # it leaves again at the speed it came (a conservative law without damping)
    if surface == "plane":
        parts = [Particle("ball", R, (X0, 0.0, R + 1e-5), (0.0, 0.0, -v))]
        walls, r_eff, c = [PlaneWall("floor", "z", 0.0, "top")], R, WALL
    else:
        parts = [Particle("ball", R, (X0 - R - 5e-6, 0.0, 0.0), (v, 0, 0)),
                 Particle("ball", R, (X0 + R + 5e-6, 0.0, 0.0), (-v, 0, 0))]
        walls, r_eff, c = [], R / 2, EQUAL_SPHERES
    rules = [ContactRule(("ball", "floor" if walls else "ball"), Contact("hertz", cohesion=K_C))]
    spec = LiggghtsSpec(
        domain=box(0.05), dt=DT, output_dir=tmp_out, materials={"ball": mat, "top": mat},
        gravity=(0.0, 0.0, 0.0), particles=parts, walls=walls, contacts=rules,
    )
    eng = LiggghtsEngine(spec, comm)
    eng.initialize()
    deltas, contact, diss = [], [], []
    for _ in range(400):
        eng.advance(50 * DT)
        p = eng.particles()
        e = eng.energy(p)
        x = p.position
        d = R - x[0, 2] if surface == "plane" else 2 * R - float(np.linalg.norm(x[1] - x[0]))
        deltas.append(d)
        contact.append(e["contact"])
        diss.append(e["dissipated"])
    eng.finalize()
    d, contact, diss = np.array(deltas), np.array(contact), np.array(diss)
    assert d.max() > 0 and d[-1] < 0, "the spheres must touch and leave again"
    hertz = 8.0 / 15.0 * y_eff * math.sqrt(r_eff) * np.maximum(d, 0.0) ** 2.5
    u_coh = _cohesion_energy(K_C, r_eff, c, d)
    # the books at each sample against the closed forms; the pair's area is pi (R d - d^2/4) only
    # for equal spheres (here): 1e-9 of the largest cohesion energy (round-off of the overlap;
    # measured 1e-13)
    scale = np.abs(u_coh).max()
    err = np.abs(contact - (hertz + u_coh)).max() / scale
    print(f"{surface}: max overlap {d.max():.4g} m, cohesion energy down to {-scale:.4g} J, books off by "
          f"{err:.3g}, |dissipated| up to {np.abs(diss).max() / scale:.3g} of it")
    assert err < 1e-9, f"contact energy off the closed form by {err:.3g} of the cohesion energy"
    # 1e-4: velocity Verlet's energy error with ~1000 steps per contact (measured 3e-6)
    assert np.abs(diss).max() < 1e-4 * scale, f"dissipated up to {np.abs(diss).max():.3g} J"
