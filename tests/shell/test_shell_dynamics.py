# SPDX-License-Identifier: GPL-3.0-or-later
"""Shell dynamics: first natural frequency of a cantilever plate, energy of linear free vibration."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import (
    ShellDamping,
    ShellIntegrator,
    ShellLoad,
    ShellMaterial,
    ShellNewton,
    ShellSpec,
    ShellSupport,
)
from gipsy_dolfinx.shell_structure import ShellStructure

from ._cases import node_at

pytestmark = pytest.mark.engine

L, B, T, E, RHO = 1.0, 0.1, 0.01, 7.0e10, 2700.0
BETA_L = 1.875104068711961


def _first_mode(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Euler-Bernoulli first cantilever mode (clamped at x = 0) and its slope, tip value 2."""
    k = BETA_L / L
    sigma = (np.cosh(BETA_L) + np.cos(BETA_L)) / (np.sinh(BETA_L) + np.sin(BETA_L))
    w = np.cosh(k * x) - np.cos(k * x) - sigma * (np.sinh(k * x) - np.sin(k * x))
    dw = k * (np.sinh(k * x) + np.sin(k * x) - sigma * (np.cosh(k * x) - np.cos(k * x)))
    return w, dw


F_REF = BETA_L**2 / (2 * np.pi * L**2) * np.sqrt(E * T**2 / (12 * RHO))


def _free_vibration(steps_per_period: int, periods: float, damping=None, period=1.0 / F_REF):
    spec = ShellSpec(
        name="plate",
        thickness=T,
        material=ShellMaterial(E, 0.0, RHO),
        surface=sm.plate(L, B, 10, 1),
        model="linear",
        integrator=ShellIntegrator("newmark"),
        damping=damping or ShellDamping(),
        supports=(ShellSupport(group="x0"),),
    )
    f_ref = F_REF
    dt = period / steps_per_period
    s = ShellStructure(spec)
    s.initialize()
    X = s.coupling.reference_points
    w, dw = _first_mode(X[:, 0])
    q0 = np.zeros((len(X), 6))
    q0[:, 2] = 0.005 * w  # tip deflection 1 cm
    q0[:, 4] = -0.005 * dw  # director follows the slope: theta_y = -dw/dx
    s.set_initial(q0)
    tip = node_at(X, (L, B / 2, 0.0))
    times, tip_w, energy = [0.0], [q0[tip, 2]], [s.strain_energy()]
    for _ in range(int(round(periods * steps_per_period))):
        s.advance(dt)
        times.append(s.time)
        tip_w.append(s.node_values()[tip, 2])
        energy.append(s.strain_energy() + s.kinetic_energy())
    s.finalize()
    return f_ref, np.array(times), np.array(tip_w), np.array(energy)


def test_first_frequency_and_energy_of_linear_free_vibration():
    f_ref, t, w, energy = _free_vibration(steps_per_period=60, periods=2.2)
    # zero crossings of the tip deflection, interpolated linearly
    i = np.flatnonzero(np.sign(w[:-1]) * np.sign(w[1:]) < 0)
    tz = t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])
    assert len(tz) >= 4, f"only {len(tz)} zero crossings"
    period = 2 * np.mean(np.diff(tz))
    f = 1 / period
    # 1 %: the tolerance. Expected error: Newmark period elongation (w dt)^2/12 = 0.09 %
    # at 60 steps per period, plus Reissner-Mindlin shear and rotary inertia ~ (t/L)^2 = 1e-4.
    assert f == pytest.approx(f_ref, rel=0.01), f"f1 = {f:.4f} Hz, Euler-Bernoulli {f_ref:.4f} Hz"
    # average-acceleration Newmark conserves the energy of a linear undamped system exactly;
    # 1e-8 leaves room for the round-off of the LU solves and of the energy assembly (observed 5e-10).
    drift = np.max(np.abs(energy - energy[0])) / energy[0]
    assert drift < 1e-8, f"relative energy drift {drift:.2e}"


def test_rayleigh_damping_decay_rate():
    # mass-proportional Rayleigh damping C = a M gives the first mode the damping ratio
    # zeta = a / (2 omega); over two damped periods the energy (same phase) falls by exp(-2 zeta omega t)
    zeta = 0.02
    omega = 2 * np.pi * F_REF
    damped = 1.0 / F_REF / np.sqrt(1 - zeta**2)
    _, t, _, energy = _free_vibration(60, 2.0, ShellDamping(mass=2 * zeta * omega), period=damped)
    got = -np.log(energy[-1] / energy[0]) / (2 * omega * t[-1])
    # 3 %: observed -1.3 %; the discrete first frequency is 0.06 % off the analytic one, and the
    # higher modes excited by the P2 interpolant of the mode shape are damped differently.
    assert got == pytest.approx(zeta, rel=0.03), f"damping ratio {got:.5f}, expected {zeta}"


def _tip_loaded_steps(modified: bool, scheme: str):
    spec = ShellSpec(
        name="plate",
        thickness=T,
        material=ShellMaterial(E, 0.3, RHO),
        surface=sm.plate(L, B, 8, 1),
        integrator=ShellIntegrator(scheme),
        newton=ShellNewton(modified=modified),
        supports=(ShellSupport(group="x0"),),
        loads=(ShellLoad(group="x1", force=(0.0, 0.0, -20.0)),),
    )
    s = ShellStructure(spec)
    s.initialize()
    for _ in range(4):
        s.advance(2e-3)
    out = (s.node_values(), s.node_velocities(), s.integrator.counters)
    s.finalize()
    return out


@pytest.mark.parametrize("scheme", ["newmark", "generalized_alpha"])
def test_modified_newton_follows_full_newton_in_nonlinear_dynamics(scheme):
    # a sudden tip load of 20 N on the nonlinear model: the tip moves 1.5 mm in 8 ms.
    # Modified Newton keeps the factorization across iterations and steps; both stop at 1e-8.
    u, v, full = _tip_loaded_steps(False, scheme)
    um, vm, mod = _tip_loaded_steps(True, scheme)
    np.testing.assert_allclose(um, u, rtol=0, atol=1e-6 * np.abs(u).max())
    np.testing.assert_allclose(vm, v, rtol=0, atol=1e-6 * np.abs(v).max())
    assert mod["factor"] < full["factor"], (mod, full)
