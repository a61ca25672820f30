# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's loads, supports and coupling interface: consistent point loads, reads in global
order, prescribed motion, save/restore, the Participant protocol, validation.

Linear references (Timoshenko cantilever / simply supported beam, k G A with Cowper's k):
tip under P at a: P a^2 (3L - a)/(6 EI) + P a/(kGA); tip under uniform q: q L^4/(8 EI) + q L^2/(2 kGA);
mid-span of a simply supported beam: 5 q L^4/(384 EI) + q L^2/(8 kGA).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import DENSITY, EI, LENGTH, POISSON, RADIUS, YOUNG

pytestmark = [pytest.mark.engine]

AREA = math.pi * RADIUS**2
KGA = 6 * (1 + POISSON) / (7 + 6 * POISSON) * YOUNG / (2 * (1 + POISSON)) * AREA


def _static(spec, steps=1):
    from gipsy_dolfinx.beam_model import BeamModel

    beam = BeamModel(spec)
    beam.set_dt(1.0 / steps)
    beam.initialize()
    return beam


@pytest.mark.mpi
def test_contact_loads_are_consistent_nodal_loads(cantilever):
    """Nodal loads from forces/moments at points between nodes: same resultant force and moment."""
    from mpi4py import MPI

    s = (0.0, 0.13, 0.5, 0.77, 1.0)
    beam = _static(cantilever(count=5, nodes=3, model="nonlinear", coupling_points=s))
    rng = np.random.default_rng(1)
    f, m = rng.normal(size=(len(s), 3)), rng.normal(size=(len(s), 3))
    beam.contact.force[:], beam.contact.moment[:] = f, m
    rhs = beam.w.x.petsc_vec.duplicate()
    rhs.set(0.0)
    beam.add_point_loads(rhs)  # psi = 0: moments act unchanged
    n_own = beam.V.dofmap.index_map.size_local
    loads = rhs.array.reshape(-1, 6)[:n_own]
    x = beam.V.tabulate_dof_coordinates()[:n_own]
    F = beam.comm.allreduce(loads[:, :3].sum(axis=0), op=MPI.SUM)
    M = beam.comm.allreduce((np.cross(x, loads[:, :3]) + loads[:, 3:]).sum(axis=0), op=MPI.SUM)
    xp = beam.contact.reference
    # partition of unity and isoparametric geometry make both exact up to round-off
    assert np.allclose(F, f.sum(axis=0), atol=1e-12), F
    assert np.allclose(M, (np.cross(xp, f) + m).sum(axis=0), atol=1e-12), M
    rhs.destroy()


@pytest.mark.parametrize("nodes,tol", [(3, 1e-3), (2, 2e-3)])
def test_point_force_between_nodes_matches_the_cantilever_formula(cantilever, nodes, tol):
    from gipsy_dolfinx.beam_structure import BeamStructure

    a, P = 0.53 * LENGTH, 1e-3
    spec = cantilever(nodes=nodes, model="linear", coupling_points=(a,))
    beam = BeamStructure(spec, dt=1.0)
    beam.initialize()
    beam.write("rod", "contact_force", np.array([[0.0, -P, 0.0]]))
    beam.advance(1.0)
    exact = P * a**2 * (3 * LENGTH - a) / (6 * EI) + P * a / KGA
    got = -beam.model.node_displacements()[-1, 1]
    # the force sits inside an element, where the consistent load is not nodally exact: O(h^2),
    # observed 6e-5 (3-node) and 3e-4 (2-node) relative with 10 elements
    assert abs(got / exact - 1) < tol, f"tip {got:.6e}, expected {exact:.6e}"
    pos = beam.read("rod", "surface_position")
    assert pos.shape == (1, 3) and abs(pos[0, 0] - a) < 1e-12


def test_gravity_and_distributed_load_on_cantilever_and_simply_supported_beam(cantilever):
    from gipsy_dolfinx.beam_spec import LoadSpec, SupportSpec

    g = 9.81
    q = DENSITY * AREA * g
    beam = _static(cantilever(model="linear", gravity=(0.0, -g, 0.0)))
    beam.step()
    exact = q * LENGTH**4 / (8 * EI) + q * LENGTH**2 / (2 * KGA)
    got = -beam.node_displacements()[-1, 1]
    # quadratic reduced-integrated elements are nodally exact for a uniform load (observed 6e-11)
    assert abs(got / exact - 1) < 1e-6, f"tip {got:.6e}, expected {exact:.6e}"
    supports = (
        SupportSpec(at="start", fix=("ux", "uy", "uz", "rx")),
        SupportSpec(at="end", fix=("uy", "uz")),
    )
    beam = _static(
        cantilever(model="linear", supports=supports, loads=[LoadSpec(distributed=(0.0, -q, 0.0))])
    )
    beam.step()
    d = beam.node_displacements()
    exact = 5 * q * LENGTH**4 / (384 * EI) + q * LENGTH**2 / (8 * KGA)
    assert abs(-d[len(d) // 2, 1] / exact - 1) < 1e-6, (
        f"mid-span {-d[len(d) // 2, 1]:.6e}, expected {exact:.6e}"
    )


def test_prescribed_root_rotation_beyond_pi_turns_the_beam_rigidly(cantilever):
    """The clamp turns by 3 pi/2 about z (ramped, nonlinear): the free beam follows rigidly."""
    from gipsy_dolfinx.beam_spec import SupportSpec

    turn = 1.5 * math.pi
    spec = cantilever(supports=(SupportSpec(at="start", fix="all", rotation=(0.0, 0.0, turn), ramp=1.0),))
    beam = _static(spec, steps=6)
    for _ in range(6):
        beam.step()
    tip = beam.node_positions()[-1]
    expected = LENGTH * np.array([math.cos(turn), math.sin(turn), 0.0])
    # a rigid rotation is strain-free, so the solution is exact up to Newton's tolerance
    assert np.linalg.norm(tip - expected) < 1e-8, tip


def test_prescribed_translation_moves_the_beam(cantilever):
    from gipsy_dolfinx.beam_spec import SupportSpec

    spec = cantilever(
        supports=(SupportSpec(at="start", fix="all", displacement=(0.0, 0.02, -0.01), ramp=0.5),)
    )
    beam = _static(spec, steps=2)
    beam.step()
    assert np.allclose(beam.node_displacements(), [0.0, 0.02, -0.01], atol=1e-12)


def test_reads_are_in_global_axis_order_on_a_polyline(cantilever):
    from gipsy_dolfinx.beam_spec import GeometrySpec

    geo = GeometrySpec(polyline=((0.0, 0.0, 0.0), (0.6, 0.0, 0.0), (0.6, 0.4, 0.0)))
    beam = _static(cantilever(count=5, nodes=3, geometry=geo))
    x = beam.node_positions()
    assert x.shape == (11, 3)
    # 3 elements on the 0.6 leg, 2 on the 0.4 leg; vertices and mid-nodes in axis order
    expected = np.concatenate(
        [
            np.c_[np.linspace(0, 0.6, 7), np.zeros(7), np.zeros(7)],
            np.c_[np.full(4, 0.6), np.linspace(0, 0.4, 5)[1:], np.zeros(4)],
        ]
    )
    assert np.allclose(x, expected, atol=1e-14)
    pts = beam.points([0.3, 0.8])
    assert np.allclose(beam.positions_at(pts), [[0.3, 0, 0], [0.6, 0.2, 0]], atol=1e-14)
    assert np.allclose(beam.node_rotations(), np.eye(3))


def test_save_and_restore_reproduce_a_dynamic_run(cantilever):
    from gipsy_cosim.protocol import Participant
    from gipsy_dolfinx.beam_structure import BeamStructure

    beam = BeamStructure(cantilever(kind="newmark"), dt=1e-2)
    assert isinstance(beam, Participant)
    beam.initialize()
    n = beam.read("rod", "surface_position").shape[0]
    force = np.zeros((n, 3))
    force[-1] = (0.0, -2e-3, 1e-3)
    beam.write("rod", "contact_force", force)
    moment = np.zeros((n, 3))
    moment[-1] = (1e-4, 0.0, 0.0)
    beam.write("rod", "contact_moment", moment)
    for _ in range(3):
        beam.advance(1e-2)
    state = beam.save_state()
    runs = []
    for _ in range(2):
        for _ in range(3):
            beam.advance(1e-2)
        runs.append(
            [
                beam.read("rod", f)
                for f in ("surface_position", "surface_velocity", "surface_angular_velocity")
            ]
        )
        beam.restore_state(state)
    for a, b in zip(*runs, strict=True):
        assert np.array_equal(a, b)
    assert np.abs(runs[0][0][-1] - [LENGTH, 0, 0]).max() > 1e-6  # it did move


def test_modified_newton_restore_repeats_the_run_bitwise(cantilever):
    """Modified Newton keeps a factorization across steps: a snapshot carries its matrix, so a
    restore in the same beam and one into a fresh beam (as a restart) repeat the steps bit for bit,
    also when the original made a new factorization after the snapshot."""
    import pickle

    from gipsy_dolfinx.beam_spec import LoadSpec
    from gipsy_dolfinx.beam_structure import BeamStructure

    P = 2 * EI / LENGTH**2
    load = LoadSpec(at="end", force=(0, -P, 0), ramp=0.2)
    spec = cantilever(kind="newmark", solver="modified", loads=[load])

    def run(beam, steps):
        for _ in range(steps):
            beam.advance(0.02)
        return beam.read("rod", "surface_position"), beam.model.integrator.counters["factor"]

    beam = BeamStructure(spec, dt=0.02)
    beam.initialize()
    _, f_0 = run(beam, 4)
    state = beam.save_state()
    assert state["model"]["factorization"] is not None
    blob = pickle.dumps(state)
    x_a, f_a = run(beam, 8)
    beam.restore_state(state)
    x_b, _ = run(beam, 8)
    fresh = BeamStructure(spec, dt=0.02)
    fresh.initialize()
    fresh.restore_state(pickle.loads(blob))
    x_c, _ = run(fresh, 8)
    assert f_a > f_0  # the original made a new factorization after the snapshot
    assert np.array_equal(x_a, x_b)
    assert np.array_equal(x_a, x_c)
    assert np.abs(x_a[-1, 1]) > 0.02 * LENGTH


def test_participant_rejects_bad_calls(cantilever):
    from gipsy_cosim.errors import ConfigError
    from gipsy_dolfinx.beam_structure import BeamStructure

    beam = BeamStructure(cantilever(count=2), dt=0.1)
    with pytest.raises(ConfigError, match="initialize"):
        beam.read("rod", "surface_position")
    beam.initialize()
    with pytest.raises(ConfigError, match="expected 'rod'"):
        beam.read("plate", "surface_position")
    with pytest.raises(ConfigError, match="contact_force"):
        beam.read("rod", "contact_force")
    with pytest.raises(ConfigError, match=r"shape \(5, 3\)"):
        beam.write("rod", "contact_force", np.zeros((4, 3)))
    with pytest.raises(ConfigError, match="finite"):
        beam.write("rod", "contact_force", np.full((5, 3), np.nan))


BAD = [
    (dict(geometry=dict(start=(0, 0, 0), end=(0, 0, 0))), "zero length"),
    (dict(geometry=dict(start=(0, 0, 0))), "expected start and end"),
    (dict(geometry=dict(polyline=((0, 0, 0),))), ">= 2 points"),
    (dict(section=dict(shape="hexagon", radius=1.0)), "circle or rectangle"),
    (dict(section=dict(shape="circle", radius=-1.0)), "section.radius"),
    (dict(section=dict(shape="rectangle", width=0.1)), "section.height"),
    (dict(elements=dict(count=0)), "elements.count"),
    (dict(elements=dict(count=4, nodes=4)), "elements.nodes"),
    (dict(material=dict(young=1e7, poisson=0.5, density=1.0)), "poisson"),
    (dict(material=dict(young=float("nan"), poisson=0.3, density=1.0)), "material.young"),
    (dict(integrator=dict(kind="euler")), "integrator.kind"),
    (dict(integrator=dict(rho_inf=1.5)), "rho_inf"),
    (dict(support=dict(at="middle")), "supports.at"),
    (dict(support=dict(fix=("ux", "spin"))), "supports.fix"),
    (dict(load=dict(at="end")), "expected one of them"),
    (dict(load=dict(at="end", force=(1.0, 2.0))), "loads.force"),
    (dict(coupling_points=(0.5, 2.0)), "coupling_points"),
]


@pytest.mark.parametrize("bad,message", BAD)
def test_spec_validation_says_given_and_expected(bad, message):
    from gipsy_cosim.errors import ConfigError
    from gipsy_dolfinx import beam_spec as bs

    def build():
        geo = bs.GeometrySpec(**bad.get("geometry", dict(start=(0, 0, 0), end=(1, 0, 0))))
        sec = bs.SectionSpec(**bad.get("section", dict(radius=0.01)))
        mat = bs.MaterialSpec(**bad.get("material", dict(young=1e7, poisson=0.3, density=1e3)))
        el = bs.ElementsSpec(**bad.get("elements", dict(count=4)))
        integ = bs.IntegratorSpec(**bad.get("integrator", {}))
        sup = bs.SupportSpec(**bad.get("support", {}))
        loads = (bs.LoadSpec(**bad["load"]),) if "load" in bad else ()
        return bs.BeamSpec(
            name="rod",
            geometry=geo,
            section=sec,
            material=mat,
            elements=el,
            integrator=integ,
            supports=(sup,),
            loads=loads,
            coupling_points=bad.get("coupling_points"),
        )

    with pytest.raises(ConfigError) as info:
        build()
    text = str(info.value)
    assert message in text and "given" in text and "expected" in text, text


def test_l_shaped_polyline_frame_under_out_of_plane_tip_load(cantilever):
    """Leg a along x (clamped at the start), leg b along y, tip force P along z: bending of both legs,
    torsion of leg a by P b, shear of both: w = P b^3/3EI + P a^3/3EI + P b^2 a/GJ + P (a + b)/kGA.
    """
    from gipsy_dolfinx.beam_spec import GeometrySpec, LoadSpec, SectionSpec

    a, b, P = 0.6, 0.4, 1e-4
    geo = GeometrySpec(polyline=((0.0, 0.0, 0.0), (a, 0.0, 0.0), (a, b, 0.0)))
    beam = _static(
        cantilever(count=10, model="linear", geometry=geo, loads=[LoadSpec(at="end", force=(0, 0, P))])
    )
    beam.step()
    s = SectionSpec(radius=RADIUS).properties(YOUNG, POISSON, DENSITY)
    exact = P * b**3 / (3 * s.EI2) + P * a**3 / (3 * s.EI2) + P * b**2 * a / s.GJ + P * (a + b) / s.GA2
    got = beam.node_displacements()[-1, 2]
    # quadratic reduced-integrated elements are nodally exact under end loads (observed ~1e-10)
    assert abs(got / exact - 1) < 1e-6, f"tip {got:.6e}, expected {exact:.6e}"


def test_space_frame_along_x_y_z_nonlinear_matches_linear_at_small_load(cantilever):
    """A polyline with legs along x, y and z (every section frame choice is exercised)."""
    from gipsy_dolfinx.beam_spec import GeometrySpec, LoadSpec

    geo = GeometrySpec(polyline=((0.0, 0.0, 0.0), (0.4, 0.0, 0.0), (0.4, 0.3, 0.0), (0.4, 0.3, 0.3)))
    P = 1e-6 * EI / LENGTH**2  # tip deflection ~1e-7 L: geometric nonlinearity ~1e-7 relative
    out = {}
    for model in ("linear", "nonlinear"):
        beam = _static(
            cantilever(
                count=10,
                model=model,
                geometry=geo,
                loads=[LoadSpec(at="end", force=(P, -P, 0.5 * P), moment=(0, 0, 0.1 * P))],
            )
        )
        beam.step()
        out[model] = beam.node_displacements()
    scale = np.abs(out["linear"]).max()
    assert np.all(np.isfinite(out["nonlinear"])) and scale > 0
    assert np.abs(out["nonlinear"] - out["linear"]).max() < 1e-5 * scale


@pytest.mark.parametrize("loads", ["mean", "end"])
def test_step_mean_loads_give_the_rod_the_impulse_written(cantilever, loads):
    """A free rod (no support) pushed by contact forces that change every step.

    Written as step means (``interface_loads="mean"``, what the coupling manager writes: the DEM's
    impulse / H), the rod's momentum after EVERY step is the impulse written so far, H sum(F_k), to
    round-off: the particles lose what the rod gains. Read as end-of-step loads (``"end"``), a Newmark
    step takes the trapezoid H (P_k-1 + P_k) / 2 instead: its closed form is checked too, and it
    differs from the DEM's book by H P_k / 2 at each step (the lag that made converged iterations
    create energy; tests/coupling/test_energy_consistency.py).
    """
    from gipsy_dolfinx.beam_structure import BeamStructure

    h = 1e-3
    spec = cantilever(model="linear", kind="newmark", supports=())
    beam = BeamStructure(spec, dt=h, interface_loads=loads)
    beam.initialize()
    x = beam.read("rod", "surface_position")[:, 0]
    le = np.diff(x[::2])
    rng = np.random.default_rng(7)
    history = rng.normal(size=(12, len(x), 3)) * 1e-3
    history[8:] = 0.0  # the contact ends: the momentum must stay
    prev = np.zeros(3)
    impulse = np.zeros(3)
    for f in history:
        beam.write("rod", "contact_force", f)
        beam.advance(h)
        total = f.sum(axis=0)
        impulse += h * total if loads == "mean" else h * 0.5 * (prev + total)
        prev = total
        v = beam.read("rod", "surface_velocity")  # P2 field: Simpson's rule per element is exact
        p = DENSITY * AREA * np.sum(le[:, None] / 6 * (v[0:-1:2] + 4 * v[1::2] + v[2::2]), axis=0)
        # round-off of a 60-dof solve relative to the impulse (observed 1e-14)
        assert np.allclose(p, impulse, rtol=0, atol=1e-10 * np.abs(impulse).max()), (p, impulse)
