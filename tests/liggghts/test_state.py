# SPDX-License-Identifier: GPL-3.0-or-later
"""save_state/restore_state, per-particle outputs, energies, and the engine's own argument checks."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import LiggghtsSpec, Particle, PlaneWall
from tests.support.liggghts_specs import box, grain_pack, grains_spec, penalty, plate, rod, rod_line, steel

ROD = rod_line(9, 0.02, z=0.004)


def _engine(tmp_out, friction: float) -> LiggghtsEngine:
    spec = grains_spec(
        tmp_out,
        friction,
        packs=[grain_pack(30, (-0.03, -0.03, 0.005), (0.03, 0.03, 0.05), seed=11, velocity=(0.2, 0.0, -2.0))],
        walls=[PlaneWall("floor", "z", -0.02, "grain")],
        shells=[plate("grain", 4, 0.04)],
        beams=[rod(ROD, "grain")],
        contacts=[penalty(("grain", "sheet"), 5e3, restitution=0.5)],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    return eng


def _run(eng, nodes, k0: int, n: int) -> list[np.ndarray]:
    loads = []
    for k in range(k0, k0 + n):
        x = nodes.copy()
        x[:, 2] = -0.003 * np.sin(200.0 * (k + 1) * 1e-4)
        v = np.zeros_like(x)
        v[:, 2] = -0.003 * 200.0 * np.cos(200.0 * (k + 0.5) * 1e-4)
        eng.write("sheet", "surface_position", x)
        eng.write("sheet", "surface_velocity", v)
        eng.advance(1e-4)
        loads.append(np.concatenate([eng.read("sheet", "contact_force"), eng.read("rod", "contact_force")]))
    return loads


@pytest.mark.engine
@pytest.mark.mpi
@pytest.mark.parametrize("friction", [0.0, 0.4])
def test_restore_repeats_a_run(tmp_out, friction):
    """Shell, rod, plane and particle contacts; with friction all tangential histories matter."""
    eng = _engine(tmp_out, friction=friction)
    nodes = eng.read("sheet", "surface_position")
    _run(eng, nodes, 0, 36)
    state = eng.save_state()
    # saved in the middle of contacts: the forces of the next half-kick and the loads that start
    # the next trapezoidal sum matter
    assert np.abs(state.forces[0]).max() > 0 and np.abs(state.surfaces["sheet"]["prev"]).max() > 0
    assert np.abs(state.surfaces["rod"]["prev"][0]).max() > 0
    loads_first = _run(eng, nodes, 36, 14)
    first = eng.particles()
    f_first = eng.read("sheet", "contact_force")
    e_first = eng.energy()
    eng.restore_state(state)
    assert eng.time == pytest.approx(36e-4)
    back = eng.particles()
    assert np.array_equal(back.position, state.particles.position)  # restored exactly
    loads_second = _run(eng, nodes, 36, 14)
    second = eng.particles()
    eng.finalize()
    lf, ls = np.array(loads_first), np.array(loads_second)
    assert np.abs(lf[:, -9:]).max() > 0  # the rod was hit after the restore point
    assert np.abs(ls - lf).max() < 1e-9 * np.abs(lf).max()  # loads repeat advance by advance
    assert (
        e_first["work_sheet"] != state.surfaces["sheet"]["work"]
    )  # the shell was hit after the restore point
    del f_first
    # 1e-9 relative: positions, velocities, the forces of the next half-kick, the loads starting
    # the next trapezoidal sum and the pair, mesh and plane contact histories are restored, so
    # the repeat differs only by the summation order after the forced neighbour rebuild.
    scale = np.abs(first.position).max()
    assert np.abs(second.position - first.position).max() < 1e-9 * scale
    assert np.abs(second.velocity - first.velocity).max() < 1e-9 * np.abs(first.velocity).max()
    assert e_first["kinetic_translational"] > 0 and "work_sheet" in e_first


@pytest.mark.engine
def test_particle_state_is_in_id_order_and_energies_match(tmp_out):
    eng = _engine(tmp_out, friction=0.3)
    p = eng.particles()
    assert np.array_equal(p.ids, np.arange(1, 31))  # particles first; the rod's 9 spheres are not particles
    assert np.allclose(p.radius, 0.003) and np.allclose(p.mass, 2500.0 * 4 / 3 * np.pi * 0.003**3)
    assert np.allclose(p.velocity, [0.2, 0.0, -2.0])
    e = eng.energy()
    assert e["kinetic_translational"] == pytest.approx(0.5 * p.mass.sum() * (0.2**2 + 2.0**2), rel=1e-12)
    assert e["kinetic_rotational"] == 0.0
    p.position[:] = 0.0  # a copy: the engine is not changed
    assert np.abs(eng.particles().position).max() > 0
    with pytest.raises(ConfigError, match="expected a positive integer multiple of the DEM step"):
        eng.advance(3e-6)
    with pytest.raises(ConfigError, match="expected it inside the DEM domain"):
        eng.write("sheet", "surface_position", np.full((25, 3), 0.2))
    with pytest.raises(ConfigError, match="expected it inside the DEM domain"):
        eng.write("rod", "surface_position", ROD + [0.0, 0.0, 1.0])
    with pytest.raises(ConfigError, match=r"given shape \(3, 3\), expected \(25, 3\)"):
        eng.write("sheet", "surface_velocity", np.zeros((3, 3)))
    with pytest.raises(ConfigError, match="mesh: given 'nope'"):
        eng.read("nope", "contact_force")
    eng.finalize()


@pytest.mark.engine
@pytest.mark.mpi
def test_restore_repeats_with_friction_in_pair_contacts(tmp_out):
    """Particles with friction on a beam (pair contacts): the tangential history is restored too."""
    pack = grain_pack(12, (-0.02, -0.006, 0.004), (0.02, 0.006, 0.03), seed=2, velocity=(0.5, 0.2, -1.5))
    spec = grains_spec(tmp_out, 0.4, packs=[pack], beams=[rod(rod_line(31, 0.03), "grain")])
    eng = LiggghtsEngine(spec)
    eng.initialize()
    for _ in range(22):  # the first particles reach the rod at advance 19
        eng.advance(1e-4)
    state = eng.save_state()
    assert len(state.history[1]) > 0  # tangential springs exist at the save point
    runs = []
    for _attempt in range(2):
        loads = []
        for _ in range(15):
            eng.advance(1e-4)
            loads.append(eng.read("rod", "contact_force"))
        runs.append((np.array(loads), eng.particles()))
        eng.restore_state(state)
    eng.finalize()
    (l1, p1), (l2, p2) = runs
    assert np.abs(l1).max() > 0
    # round-off only (see the frictionless test); a history left at its later values changes the
    # friction forces at once (the test fails without the history restore)
    assert np.abs(l2 - l1).max() < 1e-9 * np.abs(l1).max()
    assert np.abs(p2.velocity - p1.velocity).max() < 1e-9 * np.abs(p1.velocity).max()


@pytest.mark.engine
def test_restore_repeats_sliding_on_a_plane(tmp_out):
    """A sphere rolling on a fixed plane (a primitive wall: its own history store), saved after
    it stopped sliding, so that the tangential spring sticks and its value matters."""
    spec = LiggghtsSpec(
        domain=box(0.1),
        dt=2e-6,
        output_dir=tmp_out,
        materials={"ball": steel(e=0.3, mu=0.3)},
        particles=[Particle("ball", 0.005, (-0.08, 0.0, 0.005 + 1e-7), (0.5, 0.0, 0.0))],
        walls=[PlaneWall("floor", "z", 0.0, "ball")],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    for _ in range(246):  # just after sliding stops at t = 2 v0 / (7 mu g) = 0.0485 s: the spring rings
        eng.advance(2e-4)
    state = eng.save_state()
    assert len(state.wall_history[1]) > 0  # the tangential spring of the plane contact is stored
    out = []
    for _ in range(2):
        for _ in range(10):
            eng.advance(2e-4)
        p = eng.particles()
        out.append(np.concatenate([p.velocity[0], p.spin[0]]))
        eng.restore_state(state)
    eng.finalize()
    # round-off (see the tests above); without the history the sliding force differs at once
    assert np.abs(out[1] - out[0]).max() < 1e-9 * np.abs(out[0]).max(), out
