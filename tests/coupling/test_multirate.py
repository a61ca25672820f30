# SPDX-License-Identifier: GPL-3.0-or-later
"""Multirate macro-steps (``coupling.multirate``): the reach decision, and case 6.1 on and off.

While nothing can touch the structure and no contact load is on it, the structure takes one step
of k H and the DEM k steps of H; the contact phase is stepped at H exactly as without multirate.
"""

from __future__ import annotations

import numpy as np
import pytest
from fakes import PenaltyDem, SpringMass

from gipsy_cosim.coupling import CouplingOptions, StaggeredCoupling, StructureLink
from gipsy_cosim.timing import StageTimers

M_P = 1300.0 * 4.0 / 3.0 * np.pi * 0.01**3
R_P, K_C, R_S, H = 0.01, 1.41e7, 0.025, 2e-6


def make(x0: float, ratio: int):
    st = SpringMass("s", 0.05, 2.0e6, (0.0, 0.0, 0.0), R_S)
    dem = PenaltyDem(M_P, R_P, [(x0, 0, 0)], [(-60.0, 0, 0)], K_C)
    dem.add_surface("s", R_S, 1)
    c = StaggeredCoupling(
        dem,
        [StructureLink(st, "s", contact_radius=R_S)],
        H,
        CouplingOptions(multirate=ratio),
        StageTimers(),
        particles=dem.reach,
    )
    dem.initialize()
    c.initialize()
    return c, st, dem


def run(x0: float, ratio: int, n: int):
    c, st, dem = make(x0, ratio)
    peak, amp = 0.0, 0.0
    while c.step_index < n:
        c.step(min(ratio, n - c.step_index))
        peak = max(peak, float(np.abs(c.buffers["s"].force).max()))
        amp = max(amp, abs(st.u[0]))
    return c, st, dem, peak, amp


def test_reach_decision():
    c, st, dem = make(0.2, 10)
    assert c._macro_ratio(10) == 10  # 0.165 m away, 10 steps travel 1.2 mm
    assert c._macro_ratio(1) == 1
    # Within reach: the gap (particle to the contact sphere) is 1 mm, below 2 x 60 m/s x 20 us = 2.4 mm.
    dem.x[0, 0] = R_S + R_P + 1e-3
    assert c._macro_ratio(10) == 1
    assert c._macro_ratio(4) == 4  # 4 steps: 2 x 60 x 8 us = 0.96 mm < 1 mm
    # A contact load on the structure (this interval's or the last applied one) forbids it.
    dem.x[0, 0] = 0.2
    c.buffers["s"].force[0, 0] = 1.0
    assert c._macro_ratio(10) == 1
    c.buffers["s"].force[0, 0] = 0.0
    c.buffers["s"].applied_prev[0, 0] = 1.0
    assert c._macro_ratio(10) == 1


def test_far_approach_gives_the_same_impact_with_fewer_solves():
    n = 3200  # 6.4 ms: approach over 0.163 m (2.7 ms), impact, 3.6 ms of free vibration
    off, st0, dem0, peak0, amp0 = run(0.2, 1, n)
    on, st1, dem1, peak1, amp1 = run(0.2, 10, n)
    assert on.macro_contacts == 0 and on.macro_steps > 250, (on.macro_contacts, on.macro_steps)
    # Approach and contact are the same operations in both (free flight in steps of H, the
    # structure at rest): rebound and peak contact force agree to round-off.
    assert abs(dem1.v[0, 0] - dem0.v[0, 0]) <= 1e-12 * 60.0, (dem0.v[0, 0], dem1.v[0, 0])
    assert abs(peak1 - peak0) <= 1e-12 * peak0, (peak0, peak1)
    assert on.links[0].solves < off.links[0].solves / 3, (on.links[0].solves, off.links[0].solves)
    # The spring's free vibration after the impact (omega = 6.3e3 rad/s) at kH = 20 us: Newmark's
    # period error (omega k H)^2 / 12 = 1.3e-3 per period, about 6 periods: phase drift ~5e-2 rad,
    # so a displacement difference within 10 % of its amplitude (observed 1.9 %).
    assert abs(st1.u[0] - st0.u[0]) <= 0.1 * amp0, (st0.u[0], st1.u[0], amp0)
    assert abs(amp1 - amp0) <= 0.01 * amp0, (amp0, amp1)  # the trapezoid keeps the amplitude (2e-5)


# ---------------------------------------------------------------------------- real engines: case 6.1
MR = ["coupling.multirate.max_ratio=10"]
SHORT = ["time.end=1.5e-3"]  # impact at 83-145 us, then 1.35 ms of free vibration


def _frame_peak(res) -> float:
    return float(np.max(np.abs(res["force"])))  # x component: the impact direction


@pytest.mark.engine
def test_case_6_1_default_path_is_the_single_step_loop(tmp_out):
    """Without ``multirate`` the run is the plain loop of single coupling steps, bitwise."""
    from mpi4py import MPI
    from test_engine_rod import CASE, run_case

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    res = run_case(tmp_out / "run", SHORT)
    assert "multirate_steps" not in res["attrs"]
    scene, raw = load_scene(CASE, SHORT)
    sim = build(scene, scene_to_yaml(raw), tmp_out / "manual", CASE.parent, comm=MPI.COMM_WORLD)
    forces = [sim.coupling.total_contact_force("rod")]
    try:
        sim.coupling.initialize()
        for i in range(1, scene.n_steps + 1):
            sim.coupling.step()
            if i % scene.output_every == 0:
                forces.append(sim.coupling.total_contact_force("rod"))
        state = sim.particles()
    finally:
        sim.finalize()
    assert state["velocity"][0, 0] == res["vp"][-1] and state["position"][0, 0] == res["xp"][-1]
    assert np.array_equal(np.array(forces)[:, 0], res["force"])  # the contact force at every frame


@pytest.mark.engine
def test_case_6_1_multirate_keeps_the_impact_and_frames(tmp_out):
    from test_engine_rod import run_case

    off = run_case(tmp_out / "off", SHORT)
    on = run_case(tmp_out / "on", SHORT + MR)
    assert np.array_equal(off["t"], on["t"])  # frames at the same times
    assert on["attrs"]["multirate_contacts"] == 0 and on["attrs"]["multirate_steps"] > 50
    # The rod is at rest until the impact and the impact is stepped at H in both: round-off only.
    assert abs(on["vp"][-1] - off["vp"][-1]) <= 1e-12 * 60.0, (off["vp"][-1], on["vp"][-1])
    assert abs(_frame_peak(on) - _frame_peak(off)) <= 1e-12 * _frame_peak(off)
    # After the impact (over by 145 us) the rod vibrates freely, stepped at up to 10 H = 20 us.
    # Average-acceleration Newmark conserves the energy of a free vibration at any step (exactly
    # for a linear model; to the Newton tolerance, 1e-8 relative here, for this nonlinear one), so
    # the macro-steps must keep the rod's kinetic + strain energy constant, at the value the
    # single-step run has after the same impact. 1e-6: the Newton tolerance's effect with margin
    # (measured 2e-8 with macro-steps, 2e-10 without).
    free = on["t"] > 2e-4
    e_on = (on["energy"]["kinetic_structures"] + on["energy"]["strain"])[free]
    e_off = (off["energy"]["kinetic_structures"] + off["energy"]["strain"])[free]
    assert np.ptp(e_on) < 1e-6 * e_on[0] and abs(e_on[0] - e_off[0]) < 1e-6 * e_off[0], (e_on, e_off)
    # Newmark's phase error (omega k H)^2 / 12 shrinks with the macro-step: the tip history is
    # nearer the single-step run's at max_ratio 2 than at 10 (measured 0.37 % and 1.7 % of the
    # tip's peak over this window; it is the modes the 62 us impact excites, omega k H ~ 2 at k = 10).
    two = run_case(tmp_out / "two", SHORT + ["coupling.multirate.max_ratio=2"])

    def tip_gap(r):
        return np.max(np.abs(r["tip"] - off["tip"])) / np.max(np.abs(off["tip"]))

    assert 0.0 < tip_gap(two) < tip_gap(on), (tip_gap(two), tip_gap(on))


@pytest.mark.engine
def test_case_6_1_multirate_misses_no_contact_from_far_away(tmp_out):
    from test_engine_rod import run_case

    far = ["time.end=3e-3", "dem.particles.0.position=[0.14, 0.0, 0.45]"]  # 10 cm further: 1.7 ms away
    off = run_case(tmp_out / "off", far)
    on = run_case(tmp_out / "on", far + MR)
    assert on["attrs"]["multirate_contacts"] == 0 and on["attrs"]["multirate_steps"] > 100
    assert _frame_peak(off) > 1e4  # it did strike (peak ~1.6e4 N)
    assert abs(on["vp"][-1] - off["vp"][-1]) <= 1e-12 * 60.0, (off["vp"][-1], on["vp"][-1])
    assert abs(_frame_peak(on) - _frame_peak(off)) <= 1e-12 * _frame_peak(off)
