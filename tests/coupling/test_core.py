# SPDX-License-Identifier: GPL-3.0-or-later
"""The coupling core against analytic stand-in engines (no LIGGGHTS, no dolfinx).

Paper-like numbers: a 1 cm, 1300 kg/m^3 particle at -60 m/s hits, through the paper's penalty
1.41e7 N/m, the contact sphere (R = 2.5 cm) of a point mass on a spring. The reference is the exact
piecewise-linear solution of the same two-body problem (tests/coupling/reference.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from fakes import PenaltyDem, SpringMass
from reference import exact_two_body

from gipsy_cosim.coupling import CouplingOptions, StaggeredCoupling, StructureLink
from gipsy_cosim.timing import StageTimers

M_P = 1300.0 * 4.0 / 3.0 * np.pi * 0.01**3  # particle mass [kg]
R_P, K_C, R_S = 0.01, 1.41e7, 0.025
X_P0, V_P0 = 0.037, -60.0  # 2 mm gap, contact after ~33 us
M_S, K_S = 0.05, 2.0e6  # structure: omega_s = 6.3e3 rad/s, contact omega = 5.1e4 rad/s
T_END = 3.0e-4


def make(H=2e-6, M=M_S, K=K_S, substeps=1, iterations=1, tol=1e-10, relax="none", dem_dt=None, damping=0.0):
    st = SpringMass("s", M, K, (0.0, 0.0, 0.0), R_S)
    dem = PenaltyDem(M_P, R_P, [(X_P0, 0, 0)], [(V_P0, 0, 0)], K_C, damping=damping, dt=dem_dt)
    dem.add_surface("s", R_S, 1)
    opts = CouplingOptions(
        substeps=substeps, iterations=iterations, tolerance=tol, relaxation=relax, factor=0.5
    )
    c = StaggeredCoupling(
        dem, [StructureLink(st, "s", contact_radius=R_S)], H, opts, StageTimers(), particles=dem.reach
    )
    dem.initialize()
    c.initialize()
    return c, st, dem


def run(H=2e-6, T=T_END, record=None, **kw):
    c, st, dem = make(H=H, **kw)
    n = int(round(T / H))
    hist = np.zeros((n, 4))
    for i in range(n):
        c.step()
        hist[i] = dem.x[0, 0], dem.v[0, 0], st.u[0], st.v[0]
        if record is not None:
            record(i, c, st, dem)
    return hist, c, st, dem


def exact(H, T=T_END, M=M_S, K=K_S):
    t = H * np.arange(1, int(round(T / H)) + 1)
    return exact_two_body(M_P, R_P, X_P0, V_P0, M, K, R_S, 0.0, K_C, t)


def errors(hist, ref):
    """(rebound velocity error [m/s], max structure displacement error relative to its peak)."""
    return abs(hist[-1, 1] - ref[-1, 1]), np.max(np.abs(hist[:, 2] - ref[:, 2])) / np.max(np.abs(ref[:, 2]))


def test_reference_conserves_energy():
    # The exact solution itself: elastic contact, so kinetic + spring energy is conserved.
    ref = exact(1e-6)
    e = 0.5 * M_P * ref[:, 1] ** 2 + 0.5 * M_S * ref[:, 3] ** 2 + 0.5 * K_S * ref[:, 2] ** 2
    gap = ref[:, 0] - ref[:, 2] - R_P - R_S
    e += 0.5 * K_C * np.minimum(gap, 0.0) ** 2
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-9  # round-off of the 20-term Taylor matrix exponential
    assert ref[-1, 1] > 0  # the particle rebounds


def test_staggered_matches_exact_solution_first_order():
    errs = []
    hs = [4e-6, 2e-6, 1e-6]
    for H in hs:
        hist, *_ = run(H=H)
        errs.append(errors(hist, exact(H)))
    ev = np.array([e[0] for e in errs])
    slope = np.polyfit(np.log(hs), np.log(ev), 1)[0]
    # The explicit staggering lags the load by one step: first order in H (observed 0.93-0.98).
    assert 0.85 < slope < 1.15, f"observed order {slope:.3f}, errors {ev}"
    # At the paper's dt the rebound speed is within 3 % of the exact 48.28 m/s (observed 2.6 %),
    # and the structure's displacement history within 2 % of its peak (observed 1.7 %).
    assert errs[1][0] / 48.28 < 0.03, errs[1]
    assert errs[1][1] < 0.02, errs[1]


def test_iterations_approach_iterated_solution_and_exact():
    ref = exact(2e-6)
    h_conv, c_conv, *_ = run(iterations=60, tol=1e-13)
    assert c_conv.unconverged_steps == 0
    prev = np.inf
    for it in (1, 2, 3):
        hist, *_ = run(iterations=it, tol=1e-13)
        d = np.max(np.abs(hist[:, 2] - h_conv[:, 2])) / np.max(np.abs(h_conv[:, 2]))
        assert d < prev, f"iterations={it}: distance to the iterated solution {d:.3e} >= {prev:.3e}"
        prev = d
    assert prev < 1e-4  # 3 iterations: the fixed point contracts ~1e-2 per iteration here (weak coupling)
    e1 = errors(run()[0], ref)
    ec = errors(h_conv, ref)
    # Iterating removes the one-step lag: the error to the exact solution drops ~3x (observed 3.4x).
    assert ec[0] < e1[0] / 2.5 and ec[1] < e1[1] / 2.5, (e1, ec)


def test_substeps_approach_fine_dem_solution():
    # A coarse coupling step, omega_c H = 0.5: the DEM needs sub-steps. Reference: 32 sub-steps.
    H = 1e-5
    kw = dict(H=H, iterations=40, tol=1e-12)
    fine, *_ = run(substeps=32, **kw)
    prev = np.inf
    for m in (1, 2, 4, 8, 16):
        hist, *_ = run(substeps=m, **kw)
        # Distance of the structure's displacement history to the fine-DEM iterated solution
        # (observed 6.2e-3, 6.3e-4, 5.6e-4, 7.7e-5, 7.8e-6 of the peak). The distance to the exact
        # solution stays ~2.8 %: that part is the structure's step H, which sub-steps do not change.
        d = np.max(np.abs(hist[:, 2] - fine[:, 2])) / np.max(np.abs(fine[:, 2]))
        assert d < prev, f"substeps={m}: distance {d:.3e} did not shrink ({prev:.3e})"
        prev = d
    assert prev < 5e-5


@pytest.mark.parametrize("substeps", [1, 4])
def test_interface_balance_each_step(substeps):
    # Action = reaction: what the structure receives at step n+1 is exactly minus the particle's
    # momentum change over step n divided by H (Verlet's impulse), sub-steps included.
    H = 2e-6
    rows = []

    def rec(i, c, st, dem):
        rows.append((dem.momentum()[0], c.buffers["s"].force[0, 0], st.f_next[0]))

    c, st, dem = make(H=H, substeps=substeps)
    p0 = dem.momentum()[0]
    run(H=H, substeps=substeps, record=rec)
    p = np.array([p0] + [r[0] for r in rows])
    f_dem = np.array([r[1] for r in rows])
    applied = np.array([r[2] for r in rows])
    dp = np.diff(p)
    assert np.max(np.abs(f_dem)) > 1e3  # there was a contact
    scale = np.max(np.abs(dp / H))
    assert np.max(np.abs(f_dem + dp / H)) < 1e-10 * scale  # round-off of the accumulation
    assert np.array_equal(applied[1:], f_dem[:-1])  # the structure gets it one step later, bit for bit


def test_momentum_free_floating_structure():
    # K = 0: a free point mass. Total momentum after the contact equals the initial one.
    hist, c, st, dem = run(K=0.0, M=0.02)
    p0 = M_P * V_P0
    p_end = M_P * hist[-1, 1] + 0.02 * hist[-1, 3]
    # Exact impulse transfer: only round-off of ~150 summed impulses (observed 1.5e-12 relative).
    assert abs(p_end - p0) < 1e-11 * abs(p0)
    assert hist[-1, 3] < 0 and hist[-1, 1] > V_P0  # the structure was pushed, the particle slowed


def _energy_run(H, iterations):
    out = []

    def rec(i, c, st, dem):
        ed, es = dem.energy(), st.energy()
        total = ed["kinetic"] + ed["contact"] + es["kinetic"] + es["strain"]
        out.append((total, es["kinetic"] + es["strain"], c.interface_work()["s"]))

    run(H=H, iterations=iterations, tol=1e-12, record=rec)
    return np.array(out)


@pytest.mark.parametrize("iterations", [1, 30])
def test_energy_audit_closes_and_staggering_energy_bounded(iterations):
    e0 = 0.5 * M_P * V_P0**2
    injected = []
    hs = [2e-6, 1e-6, 5e-7]
    for H in hs:
        o = _energy_run(H, iterations)
        # Structure side closes to round-off: its energy change is the interface work the manager
        # books (trapezoidal, as average-acceleration Newmark applies loads).
        assert np.max(np.abs(o[:, 1] - o[:, 2])) < 1e-10 * e0
        injected.append(abs(o[-1, 0] - e0))
    injected = np.array(injected)
    # The energy the scheme injects (total - E0 after the contact; both engines alone conserve it):
    # bounded at the paper's dt (observed 4.3 % explicit, 1.25 % iterated), and first order in H.
    assert injected[0] < (0.05 if iterations == 1 else 0.015) * e0, injected / e0
    slope = np.polyfit(np.log(hs), np.log(injected), 1)[0]
    assert 0.85 < slope < 1.15, f"observed order {slope:.3f} of the injected energy {injected / e0}"


def test_iterations_reduce_injected_energy():
    """Iterated to convergence (tol 1e-12) the step is the implicit scheme's fixed point: the same
    energy for any number of iterations past convergence, and without the explicit scheme's load
    lag of one step (measured: 4.26 % of E0 injected explicitly, 1.25 % iterated)."""
    e0 = 0.5 * M_P * V_P0**2
    injected = {n: abs(_energy_run(2e-6, n)[-1, 0] - e0) for n in (1, 5, 30)}
    # the fixed point does not depend on the iteration count (1e-9: the tolerance's effect)
    assert abs(injected[5] - injected[30]) < 1e-9 * e0, injected
    assert injected[30] < injected[1], injected


def test_iterated_residual_relaxation_kinds_agree():
    ref, c0, *_ = run(iterations=80, tol=1e-10, relax="none")
    totals = {}
    for relax in ("constant", "aitken"):
        hist, c, *_ = run(iterations=80, tol=1e-10, relax=relax)
        assert c.unconverged_steps == 0
        # Same fixed point: the three agree to the tolerance's effect (1e-10 on the force).
        assert np.max(np.abs(hist[:, 2] - ref[:, 2])) < 1e-7 * np.max(np.abs(ref[:, 2]))
        totals[relax] = c.iterations_total
    # Aitken needs far fewer iterations than a constant factor 0.5.
    assert totals["aitken"] < totals["constant"] / 2, totals


def test_sleeping_structure_is_not_solved_until_reached():
    hist, c, st, dem = run()
    n = len(hist)
    # The structure is at rest and out of reach for the first ~16 steps (2 mm gap at 60 m/s).
    assert n - 20 < c.links[0].solves < n
    # Sleeping changes nothing: same answer as with sleeping off.
    c2, st2, dem2 = make()
    c2 = StaggeredCoupling(
        dem2,
        [StructureLink(st2, "s", contact_radius=R_S)],
        2e-6,
        CouplingOptions(sleep=False),
        particles=dem2.reach,
    )
    c2.initialize()
    for _ in range(n):
        c2.step()
    assert c2.links[0].solves == n
    assert abs(dem2.v[0, 0] - hist[-1, 1]) < 1e-12 * 60


def test_structure_only_and_dem_only():
    st = SpringMass("s", 1.0, 1.0, (0, 0, 0), 0.1, v0=(1.0, 0, 0))
    c = StaggeredCoupling(None, [StructureLink(st, "s")], 0.01)
    for _ in range(100):
        c.step()
    assert abs(st.u[0] - np.sin(1.0)) < 1e-4  # Newmark phase error (omega dt)^2/12 ~ 1e-5 relative
    dem = PenaltyDem(M_P, R_P, [(0, 0, 0)], [(1.0, 0, 0)], K_C)
    c = StaggeredCoupling(dem, [], 1e-3, CouplingOptions(substeps=10))
    for _ in range(10):
        c.step()
    assert abs(dem.x[0, 0] - 1e-2) < 1e-15
    assert dem.steps == 100


def test_dem_that_interpolates_itself_gets_one_exchange_per_step():
    # A DEM that moves written surfaces linearly over its own steps (as the LIGGGHTS adapter does)
    # gets the end state once per coupling step: the same answer as the manager's own sub-cycling.
    H, m = 1e-5, 4
    out = {}
    for own in (False, True):
        st = SpringMass("s", M_S, K_S, (0.0, 0.0, 0.0), R_S)
        dem = PenaltyDem(M_P, R_P, [(X_P0, 0, 0)], [(V_P0, 0, 0)], K_C, dt=H / m, interpolate=own)
        dem.add_surface("s", R_S, 1)
        opts = CouplingOptions(substeps=m, dem_interpolates=own)
        c = StaggeredCoupling(
            dem, [StructureLink(st, "s", contact_radius=R_S)], H, opts, particles=dem.reach
        )
        dem.initialize()
        calls = {"n": 0}
        adv = dem.advance

        def counted(h, adv=adv, calls=calls):
            calls["n"] += 1
            adv(h)

        dem.advance = counted
        hist = []
        for _ in range(30):
            c.step()
            hist.append((dem.v[0, 0], st.u[0]))
        out[own] = (np.array(hist), calls["n"], dem.steps)
    (a, na, sa), (b, nb, sb) = out[False], out[True]
    assert sa == sb == 30 * m and na == 30 * m and nb == 30
    assert np.max(np.abs(a - b)) < 1e-12 * np.max(np.abs(a))  # same positions at every DEM step


def test_manager_state_round_trip_repeats_bitwise():
    # Checkpoint support: 2N steps equal N steps, save (manager + engines), N more steps from a
    # restored copy, bit for bit.
    c, st, dem = make(iterations=5, relax="aitken")
    for _ in range(25):
        c.step()
    snap = (c.save_state(), st.save_state(), dem.save_state())
    for _ in range(25):
        c.step()
    straight = (dem.v.copy(), st.u.copy(), c.buffers["s"].force.copy(), c.interface_work()["s"])
    c2, st2, dem2 = make(iterations=5, relax="aitken")
    c2.restore_state(snap[0])
    st2.restore_state(snap[1])
    dem2.restore_state(snap[2])
    for _ in range(25):
        c2.step()
    again = (dem2.v.copy(), st2.u.copy(), c2.buffers["s"].force.copy(), c2.interface_work()["s"])
    for a, b in zip(straight, again, strict=True):
        assert np.array_equal(a, b)
    assert c2.step_index == 50 and c2.time == c.time


def test_non_finite_force_stops_the_run():
    from gipsy_cosim.errors import DivergenceError

    c, st, dem = make()
    c.step()
    dem.read = lambda mesh, field: np.full((1, 3), np.nan)  # an engine that blew up
    with pytest.raises(DivergenceError, match="non-finite contact force") as info:
        for _ in range(3):
            c.step()
    assert info.value.step >= 2
