# SPDX-License-Identifier: GPL-3.0-or-later
"""A sphere dropped at rest onto a belt (a surface moving along itself) is carried off and rolls.

The closed form (a sphere of radius R, I = 2/5 m R^2, on a horizontal belt whose surface moves at
W, friction mu, gravity g): the slip of the contact point against the belt,
s = v + omega x (-R e_z) - W, starts at -W; sliding friction mu m g acts along -s, so
m dv/dt = mu m g W/|W| and I domega/dt = (-R e_z) x (mu m g W/|W|), which make the contact point's
velocity grow as (1 + 5/2) mu g t = 7/2 mu g t along W. The slip ends at t_roll = 2 |W| / (7 mu g),
with the centre at v = mu g t_roll = 2/7 W; then the sphere rolls without slip at 2 W / 7 (a rolling
sphere needs no force on a belt at constant speed; its contact point moves with the belt at W, its
centre at 2/7 of that, for ever without rolling resistance). So the sphere's speed does not
approach W: only its contact point does.

Belts: an STL mesh wall at rest with LIGGGHTS' ``surface_vel``; a shell at rest, whose belt the
helper adds to the nodal velocities it writes at every step; and a shell translating sideways at
u (nodes written at each advance), on which the wall velocity is the sum W = belt + u: the final
speed 2/7 (V e_x + u e_y) shows that the belt survives the node updates and adds to them. Marked
mpi: the sphere crosses the ranks' boundary at x = 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_liggghts.belts import face_belt_velocity
from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import LiggghtsSpec, Particle, ShellSurface, StlWall
from gipsy_liggghts.stl import write_stl
from tests.support.liggghts_specs import box, plate_mesh, steel

R, V, U, MU, G = 0.005, 0.5, 0.3, 0.3, 9.81
H, N = 2e-4, 400  # advance and their number: 0.08 s, beyond 1.2 t_roll (0.068 s with U)


def _run(comm, out, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict, float]:
    """Times, slip vectors (n, 2), centre velocities (n, 2), energy books at the end and the mass."""
    mats = {"ball": steel(e=0.3, mu=MU), "belt": steel(e=0.3, mu=MU)}
    nodes, tris = plate_mesh(6, 0.04, 0.0)
    walls, shells = [], []
    if kind == "wall":
        if comm.rank == 0:
            out.mkdir(parents=True, exist_ok=True)
            write_stl(out / "belt.stl", nodes[tris])
        comm.Barrier()
        walls = [StlWall("belt", out / "belt.stl", "belt", belt_velocity=(V, 0.0, 0.0))]
    else:
        shells = [ShellSurface("belt", nodes, tris, "belt", belt_velocity=(V, 0.0, 0.0))]
    # 0.1 um above the belt: a contact made during a step, not at LIGGGHTS' setup (test_friction.py)
    spec = LiggghtsSpec(
        domain=box(0.1),
        dt=2e-6,
        output_dir=out,
        materials=mats,
        gravity=(0, 0, -G),
        particles=[Particle("ball", R, (-0.005, 0.0, R + 1e-7))],
        walls=walls,
        shells=shells,
    )
    eng = LiggghtsEngine(spec, comm)
    eng.initialize()
    u = U if kind == "moving_shell" else 0.0
    w = np.array([V, u])
    t, slip, vel = [], [], []
    for k in range(N):
        if u:
            eng.write("belt", "surface_position", nodes + np.array([0.0, u * (k + 1) * H, 0.0]))
            eng.write("belt", "surface_velocity", np.tile([0.0, u, 0.0], (len(nodes), 1)))
        eng.advance(H)
        p = eng.particles()
        v, om = p.velocity[0], p.spin[0]
        t.append(eng.time)
        slip.append([v[0] - R * om[1] - w[0], v[1] + R * om[0] - w[1]])
        vel.append(v[:2])
    books = eng.energy()
    mass = float(eng.particles().mass[0])
    eng.finalize()
    return np.array(t), np.array(slip), np.array(vel), books, mass


@pytest.mark.engine
@pytest.mark.mpi
@pytest.mark.parametrize("kind", ["wall", "shell", "moving_shell"])
def test_a_sphere_on_a_belt_slips_for_2W_over_7_mu_g_then_rolls_at_2W_over_7(kind, tmp_out, comm):
    t, slip, vel, books, m = _run(comm, tmp_out, kind)
    w = np.array([V, U if kind == "moving_shell" else 0.0])
    speed = float(np.linalg.norm(w))
    t_ref, v_ref = 2 * speed / (7 * MU * G), 2 * w / 7
    s = np.linalg.norm(slip, axis=1)
    # while sliding |slip| falls linearly: fit it there and intersect 0 (as in test_friction.py)
    sliding = (s > 0.1 * speed) & (t > 0.01 * t_ref)
    a, b = np.polyfit(t[sliding], s[sliding], 1)
    t_roll = -b / a
    after = t > 1.2 * t_ref
    v_end = vel[after].mean(axis=0)
    print(f"{kind}: rolling from {t_roll:.6g} s (analytic {t_ref:.6g}), at {v_end} m/s (analytic {v_ref})")
    # 1e-3: measured 3e-5 (time) and 3.5e-4 (speed). What is not in the closed form is smaller
    # still: the tangential spring reaches the Coulomb limit within ~1e-6 s (against t_roll ~ 0.05 s),
    # the 0.1 um drop and the Hertz bounce of the start change the normal force for < 1e-3 s
    assert abs(t_roll / t_ref - 1) < 1e-3, f"rolling from t = {t_roll:.6g} s, analytic {t_ref:.6g} s"
    assert np.abs(v_end - v_ref).max() < 1e-3 * speed, f"rolling at {v_end}, analytic {v_ref}"
    # the slip is along -W while sliding (the friction's direction), and gone once rolling
    cos = -(slip[sliding] @ w) / (s[sliding] * speed)
    off = np.degrees(np.arccos(min(cos.min(), 1.0)))
    assert cos.min() > 1 - 1e-6, f"slip off the belt's direction by up to {off:.3g} deg"
    assert np.all(s[after] < 1e-3 * speed), f"slip after rolling up to {s[after].max():.3g} m/s"
    # the energy books: the belt's work on the sphere, F . V t_roll = 2 m (W . V) / 7, is external
    # work (moving_wall_work); a moving shell's own motion takes -F . u t_roll = -2 m u^2 / 7 as the
    # shell's work; friction dissipates the rest, m |W|^2 / 7 (belt work less the kinetic energy
    # m |W|^2 / 7 of a sphere rolling at 2 W / 7). 1e-3: as the speed above (the work is F V t_roll)
    belt = 2 * m * V * V / 7
    diss = m * speed**2 / 7
    print(f"{kind}: belt work {books['moving_wall_work']:.6g} J ({belt:.6g}), dissipated "
          f"{books['dissipated']:.6g} J ({diss:.6g}), shell work {books.get('work_belt', 0.0):.6g} J")
    assert abs(books["moving_wall_work"] / belt - 1) < 1e-3, books
    assert abs(books["dissipated"] / diss - 1) < 2e-3, books  # measured 8e-4
    if kind == "moving_shell":
        assert abs(books["work_belt"] / (-2 * m * U * U / 7) - 1) < 1e-3, books


@pytest.mark.engine
@pytest.mark.mpi
def test_the_belt_follows_a_bending_shell(tmp_out, comm):
    """While the shell bends, each triangle carries its nodes' velocity plus the belt at its new normal.

    The plate is bent into the arc z = k x^2 / 2 (nodes and nodal velocities written as the coupling
    writes them); after the advance, LIGGGHTS' element velocities "v" are compared with the nodal
    velocity plus LIGGGHTS' rule for the belt (v_s less its part along the triangle's current
    normal, rescaled to |v_s|) at the bent shape: to 1e-12 m/s (round-off of the normals).
    """
    nodes, tris = plate_mesh(6, 0.04, 0.0)
    belt = (V, 0.1, 0.0)
    spec = LiggghtsSpec(
        domain=box(0.1),
        dt=2e-6,
        output_dir=tmp_out,
        materials={"ball": steel(), "belt": steel()},
        particles=[Particle("ball", R, (0.0, 0.0, 0.05))],
        shells=[ShellSurface("belt", nodes, tris, "belt", belt_velocity=belt)],
    )
    eng = LiggghtsEngine(spec, comm)
    eng.initialize()
    k, rate = 20.0, 5.0  # curvature [1/m] and its rate [1/(m s)]
    bent = nodes.copy()
    bent[:, 2] = 0.5 * k * nodes[:, 0] ** 2
    v_nodes = np.zeros_like(nodes)
    v_nodes[:, 2] = 0.5 * rate * nodes[:, 0] ** 2
    eng.write("belt", "surface_position", bent)
    eng.write("belt", "surface_velocity", v_nodes)
    eng.advance(H)
    got = eng.lmp.shell_mesh_velocity(eng.surfaces["belt"].index, len(tris))
    eng.finalize()
    x = bent[tris]
    n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    want = v_nodes[tris] + face_belt_velocity(belt, n)[:, None, :]
    assert np.abs(n[:, 0]).max() > 0.3  # the bend tilts the triangles: the projection matters
    err = np.abs(got - want).max()
    print(f"bending belt: element velocities off by {err:.3g} m/s")
    assert err < 1e-12, f"element velocities off by {err:.3g} m/s"
