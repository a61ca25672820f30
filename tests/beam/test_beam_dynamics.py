# SPDX-License-Identifier: GPL-3.0-or-later
"""Beam dynamics: frequencies, energy conservation, time order, Rayleigh damping.

References: the Euler-Bernoulli cantilever, omega_i = (beta_i L)^2 / L^2 sqrt(EI / rho A) with
beta_1 L = 1.875104, beta_2 L = 4.694091, and mode shapes
phi(x) = cosh bx - cos bx - s (sinh bx - sin bx), s = (cosh bL + cos bL)/(sinh bL + sin bL).
The rod (L/r = 200) makes Timoshenko's shear and rotary-inertia corrections ~(r/L)^2 (beta L)^2
< 1e-4, so the Euler-Bernoulli values are the reference to far better than the 1 % asked.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import DENSITY, LENGTH, YOUNG

pytestmark = [pytest.mark.engine]

R_SLENDER = 0.005
EI = YOUNG * math.pi * R_SLENDER**4 / 4
RHOA = DENSITY * math.pi * R_SLENDER**2
BETA_L = (1.875104, 4.694091)


def _omega(bl):
    return bl**2 / LENGTH**2 * math.sqrt(EI / RHOA)


def _mode(bl, x):
    s = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))
    b = bl * x / LENGTH
    return np.cosh(b) - np.cos(b) - s * (np.sinh(b) - np.sin(b))


def _beam(cantilever, dt, model="nonlinear", kind="newmark", velocity_modes=((0, 1e-3),), **kw):
    """A cantilever starting straight with a transverse velocity sum_i amp_i omega_i phi_i(x)."""
    from gipsy_dolfinx.beam_model import BeamModel

    beam = BeamModel(cantilever(radius=R_SLENDER, model=model, kind=kind, **kw))
    beam.set_dt(dt)
    beam.initialize()
    x = beam.V.tabulate_dof_coordinates()[:, 0]
    v = beam.integrator.v_n.x.array.reshape(-1, 6)
    for i, amp in velocity_modes:
        v[:, 1] += amp * _omega(BETA_L[i]) * _mode(BETA_L[i], x)
    return beam


def _period(t, y):
    """Mean period from the linearly interpolated zero crossings of y(t) (least-squares slope)."""
    i = np.nonzero(np.sign(y[1:-1]) != np.sign(y[2:]))[0] + 1
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return 2 * np.polyfit(np.arange(tc.size), tc, 1)[0]


@pytest.mark.parametrize("mode", [0, 1])
def test_free_vibration_frequencies_of_a_slender_cantilever(cantilever, mode):
    """Nonlinear model, small amplitude, started in one mode shape: the period from zero crossings."""
    T = 2 * math.pi / _omega(BETA_L[mode])
    beam = _beam(cantilever, T / 60, velocity_modes=((mode, 1e-3),))
    t, y = [0.0], [0.0]
    for _ in range(200):  # 3.3 periods, >= 6 zero crossings
        beam.step()
        t.append(beam.integrator.t)
        y.append(beam.node_displacements()[-1, 1])
    err = _period(np.array(t), np.array(y)) / T - 1
    # 1 % asked; average-acceleration Newmark lengthens the period by (omega dt)^2/12 = 0.09 % at
    # 60 steps per period, the 10 quadratic elements add < 0.05 % for mode 2
    assert abs(err) < 1e-2, f"mode {mode + 1}: period error {err:.2e}"


def _energy(beam):
    k, s = beam.energies()
    return k + s


def test_linear_free_vibration_conserves_energy_under_average_acceleration(cantilever):
    T = 2 * math.pi / _omega(BETA_L[0])
    beam = _beam(cantilever, T / 40, model="linear", velocity_modes=((0, 1e-3), (1, 3e-4)))
    e0 = _energy(beam)
    drift = 0.0
    for _ in range(200):
        beam.step()
        drift = max(drift, abs(_energy(beam) / e0 - 1))
    # Newmark (1/4, 1/2) conserves the energy of an undamped linear system exactly; what remains is
    # round-off of the solves and of the energy sums, observed 5e-10 after 200 steps
    assert drift < 1e-8, f"relative energy drift {drift:.2e}"
    assert e0 > 0


def _tip_history(cantilever, kind, n_steps, t_end, samples=8):
    """Tip deflections at t_end k/samples, k = 1..samples."""
    beam = _beam(
        cantilever, t_end / n_steps, model="linear", kind=kind, velocity_modes=((0, 1e-3), (1, 3e-4))
    )
    out = []
    for i in range(1, n_steps + 1):
        beam.step()
        if i % (n_steps // samples) == 0:
            out.append(beam.node_displacements()[-1, 1])
    return np.array(out)


@pytest.mark.parametrize("kind", ["newmark", "generalized_alpha"])
def test_time_convergence_is_second_order(cantilever, kind):
    """Max tip error over 8 sample times against a run with 16x smaller steps: fitted log-log slope."""
    t_end = 2 * math.pi / _omega(BETA_L[0])  # one period of mode 1, ~6 of mode 2
    ns = np.array([120, 240, 480])  # >= 19 steps per period of mode 2
    ref = _tip_history(cantilever, kind, 16 * ns[-1], t_end)
    errs = np.array([np.abs(_tip_history(cantilever, kind, n, t_end) - ref).max() for n in ns])
    slope = np.polyfit(np.log(t_end / ns), np.log(errs), 1)[0]
    # second order; the bounds leave room for the pre-asymptotic part of mode 2 at 19 steps per period
    assert 1.8 < slope < 2.3, f"{kind}: fitted order {slope:.3f}, errors {errs}"


@pytest.mark.parametrize("alpha,beta", [(0.2, 0.0), (0.0, 0.02)])
def test_rayleigh_damping_gives_the_modal_decay_rate(cantilever, alpha, beta):
    """Mode 1 under C = alpha M + beta K decays as exp(-zeta omega t), zeta = alpha/2w + beta w/2."""
    from gipsy_dolfinx.beam_spec import DampingSpec

    w = _omega(BETA_L[0])
    T = 2 * math.pi / w
    beam = _beam(cantilever, T / 80, model="linear", damping=DampingSpec(alpha=alpha, beta=beta))
    t, y = [0.0], [0.0]
    for _ in range(240):
        beam.step()
        t.append(beam.integrator.t)
        y.append(beam.node_displacements()[-1, 1])
    t, y = np.array(t), np.array(y)
    zeta = alpha / (2 * w) + beta * w / 2
    # fit the envelope through the positive and negative peaks
    i = np.nonzero((np.abs(y[1:-1]) > np.abs(y[:-2])) & (np.abs(y[1:-1]) >= np.abs(y[2:])))[0] + 1
    rate = -np.polyfit(t[i], np.log(np.abs(y[i])), 1)[0]
    # peaks are taken on the time grid (80 steps per period): ~1 % scatter on the envelope fit, and
    # the period error of Newmark 0.05 %; 3 % covers both with margin
    assert abs(rate / (zeta * w) - 1) < 3e-2, f"decay rate {rate:.4f}, expected {zeta * w:.4f}"


def test_torque_free_tumbling_conserves_momenta_and_energy():
    """A free, stiff, disc-like beam spun about a non-principal axis (rotational inertia dominates).

    Exact dynamics conserves linear and angular momentum and energy. Simo & Vu-Quoc's Newmark update
    conserves linear momentum exactly and the others to O(dt^2): with omega dt = 0.05 rad per step,
    observed |dL|/L = 1.7e-5 and |dE|/E = 4.6e-6 after 200 steps (without the transport of the
    angular rates to the new frame: 2.9e-5 and 3.9e-5). The bounds are 3-6x the observed values.
    """
    from gipsy_dolfinx import beam_spec as bs
    from gipsy_dolfinx.beam_model import BeamModel

    spec = bs.BeamSpec(
        name="disc",
        geometry=bs.GeometrySpec(start=(-0.1, 0, 0), end=(0.1, 0, 0)),
        section=bs.SectionSpec(radius=0.3),
        material=bs.MaterialSpec(1e9, 0.3, 1000.0),
        elements=bs.ElementsSpec(2, 3),
        integrator=bs.IntegratorSpec(kind="newmark"),
    )
    beam = BeamModel(spec)
    beam.set_dt(1.0 / 200)
    beam.initialize()
    w0 = np.array([10.0, 3.0, 0.0])
    v = beam.integrator.v_n.x.array.reshape(-1, 6)
    v[:, :3] = np.cross(w0, beam.V.tabulate_dof_coordinates())
    v[:, 3:] = w0
    beam.integrator.solve_initial_acceleration()  # again, now with the initial velocity
    P0, L0 = beam.momenta()
    E0 = sum(beam.energies())
    for _ in range(200):
        beam.step()
    P1, L1 = beam.momenta()
    E1 = sum(beam.energies())
    dL = np.linalg.norm(L1 - L0) / np.linalg.norm(L0)
    assert np.abs(P1 - P0).max() < 1e-10 * np.linalg.norm(L0) / 0.3, (P0, P1)
    assert dL < 1e-4, f"angular momentum drift {dL:.2e}"
    assert abs(E1 / E0 - 1) < 2e-5, f"energy drift {E1 / E0 - 1:.2e}"
    # it did tumble: the axis left its initial direction
    assert np.linalg.norm(np.diff(beam.node_positions()[[0, -1]], axis=0)[0] / 0.2 - [1, 0, 0]) > 0.1


def test_generalized_alpha_damps_unresolved_modes_and_keeps_resolved_ones(cantilever):
    """rho_inf = 0.5: modes with omega dt >= 10 lose ~rho^2 of their energy per step, while a mode
    resolved with 60 steps per period keeps its energy to O((omega dt)^3) per period (Chung-Hulbert).
    """
    T2 = 2 * math.pi / _omega(BETA_L[1])
    beam = _beam(
        cantilever,
        10 * T2,
        model="linear",
        kind="generalized_alpha",
        velocity_modes=((1, 1e-3),),
        integrator={"rho_inf": 0.5},
    )
    e0 = _energy(beam)
    for _ in range(15):
        beam.step()
    # spectral radius -> rho_inf = 0.5 as omega dt -> infinity: energy x ~0.25-0.4 per step; observed
    # 4.5e-5 after 10 steps, so < 1e-4 after 15 has a wide margin
    assert _energy(beam) / e0 < 1e-4, f"unresolved mode kept {_energy(beam) / e0:.2e} of its energy"
    T1 = 2 * math.pi / _omega(BETA_L[0])
    beam = _beam(cantilever, T1 / 60, model="linear", kind="generalized_alpha", integrator={"rho_inf": 0.5})
    e0 = _energy(beam)
    for _ in range(60):
        beam.step()
    loss = 1 - _energy(beam) / e0
    # third-order numerical damping: ~(omega dt)^3 = (2 pi/60)^3 ~ 1e-3 per period (observed 1.5e-3)
    assert 0 < loss < 1e-2, f"resolved mode lost {loss:.2e} of its energy in one period"
