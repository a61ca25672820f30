# SPDX-License-Identifier: GPL-3.0-or-later
"""Prescribed support motion of a beam (supports[j].motion) against closed forms, on the real engine.

The rod of :mod:`beam_cases` (slender: Euler-Bernoulli references hold to ~1e-4), clamped at
x = 0, first bending frequency ``omega_1 = 1.8751^2 sqrt(EI / (rhoA L^4))`` = 1.758 rad/s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import DENSITY, EI, LENGTH, RADIUS
from scipy.integrate import quad

from gipsy_cosim.scene.motion import DofMotion

RHOA = DENSITY * math.pi * RADIUS**2
BETA_L = (1.875104068711961, 4.694091132974175, 7.854757438237613, 10.99554073487547)
OMEGA1 = BETA_L[0] ** 2 * math.sqrt(EI / (RHOA * LENGTH**4))


def _one_minus_cos(amplitude: float, omega: float) -> DofMotion:
    """``A (1 - cos(omega t))``: starts at rest (value and velocity 0) as ``A + A sin(omega t - pi/2)``."""
    return DofMotion(sine={"amplitude": amplitude, "frequency": omega / (2 * math.pi), "phase": -math.pi / 2,
                           "offset": amplitude})


def _support(**motion):
    from gipsy_dolfinx.beam_spec import SupportSpec

    return (SupportSpec(at="start", fix="all", motion=tuple(motion.items())),)


@pytest.mark.engine
def test_a_slowly_moving_root_carries_the_beam_rigidly(cantilever):
    """Root ``uy = A (1 - cos w t)``, ``A = 0.1 L``, ``w = omega_1 / 10``, for half a period (root 0 -> 2A).

    The beam translates rigidly, up to the small deflection of the inertia load ``rhoA u_b''``
    (quasi-static: tip ``rhoA A w^2 L^4 / (8 EI)`` = 0.0155 A, with the start-up overshoot up to ~2x).
    Reference: the linear modal base-excitation solution :func:`_modal_tip` (the relative deflection
    is ~0.003 L: linear). Tolerance 5 % of its peak: Newmark's period error at 80 steps per period,
    ``(omega_1 dt)^2 / 12`` = 5e-4, accumulates over the 5 periods run to ~1.6 % of the
    free-vibration part. The strain energy stays below 1e-3 of ``1.5 EI (2A)^2 / L^3``, the energy
    of the same tip displacement as a deflection of a clamped beam (expected: ~3e-4).
    """
    from gipsy_dolfinx.beam_model import BeamModel

    A, w = 0.1 * LENGTH, OMEGA1 / 10
    beam = BeamModel(cantilever(kind="newmark", supports=_support(uy=_one_minus_cos(A, w))))
    dt = 2 * math.pi / OMEGA1 / 80
    beam.set_dt(dt)
    beam.initialize()
    n = round(math.pi / w / dt)
    ts, tip, strain = np.zeros(n), np.zeros(n), 0.0
    for k in range(n):
        beam.step()
        d = beam.node_displacements()
        ts[k], tip[k] = beam.integrator.t, d[-1, 1] - d[0, 1]
        strain = max(strain, beam.energies()[1])
    t = beam.integrator.t
    d = beam.node_displacements()
    assert abs(d[0, 1] - A * (1 - math.cos(w * t))) < 1e-12 * A  # the root is where it is prescribed
    assert d[0, 1] > 1.99 * A  # half a period: the root went 0 -> 2A, and the tip with it:
    ref = _modal_tip(A, w, ts)
    peak = np.abs(ref).max()
    clamped = 1.5 * EI * (2 * A) ** 2 / LENGTH**3
    print(f"slow root: peak {peak / A:.4f} A, error {np.abs(tip - ref).max() / peak:.3g} of it; "
          f"strain energy {strain / clamped:.3g} of the clamped reference")
    assert 0.01 * A < peak < 0.04 * A  # the quasi-static deflection, 1x..2x
    assert np.abs(tip - ref).max() < 0.05 * peak, (np.abs(tip - ref).max() / peak)
    assert strain < 1e-3 * 1.5 * EI * (2 * A) ** 2 / LENGTH**3, strain / (1.5 * EI * (2 * A) ** 2 / LENGTH**3)
    assert np.abs(d[:, 0]).max() < 1e-3 * A and np.abs(d[:, 2]).max() < 1e-12  # no axial, no out-of-plane


def _modal_tip(A: float, w: float, t: np.ndarray, modes: int = 4) -> np.ndarray:
    """Tip deflection relative to the root of a clamped-free Euler-Bernoulli beam, base ``A (1 - cos w t)``.

    Linear modal base excitation, from rest: ``q_n'' + w_n^2 q_n = -Gamma_n u_b''`` with
    ``Gamma_n = int phi_n / int phi_n^2``, so ``q_n = -Gamma_n A w^2 (cos w t - cos w_n t) / (w_n^2 - w^2)``;
    the mode shapes are the closed-form cantilever functions, integrated by quadrature.
    """
    out = np.zeros_like(t)
    for bl in BETA_L[:modes]:
        b = bl / LENGTH
        s = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))

        def phi(x, b=b, s=s):
            return math.cosh(b * x) - math.cos(b * x) - s * (math.sinh(b * x) - math.sin(b * x))

        gamma = quad(phi, 0, LENGTH)[0] / quad(lambda x, phi=phi: phi(x) ** 2, 0, LENGTH, limit=200)[0]
        wn = b**2 * math.sqrt(EI / RHOA)
        out += phi(LENGTH) * -gamma * A * w**2 * (np.cos(w * t) - np.cos(wn * t)) / (wn**2 - w**2)
    return out


@pytest.mark.engine
@pytest.mark.mpi
def test_a_root_shaken_near_the_first_frequency_follows_the_modal_solution(cantilever, comm):
    """Root ``uy = A (1 - cos w t)``, ``w = 0.8 omega_1``, ``A = 1e-4 L`` (linear), for 2 forcing periods.

    Reference: :func:`_modal_tip` (4 modes; the 5th would change it by < 1e-4 of its peak).
    Tolerance 1.5 % of the peak: Newmark's period error ``(omega_1 dt)^2 / 12`` = 3.3e-4 at 100 steps
    per period accumulates to ~0.5 % of the free-vibration part over the 2.5 periods run; nonlinear
    terms are ~(u/L)^2 ~ 1e-6; serial and on 2 ranks (a distributed mesh) alike.
    """
    from gipsy_dolfinx.beam_model import BeamModel

    A, w = 1e-4 * LENGTH, 0.8 * OMEGA1
    beam = BeamModel(cantilever(kind="newmark", supports=_support(uy=_one_minus_cos(A, w))), comm)
    dt = 2 * math.pi / OMEGA1 / 100
    beam.set_dt(dt)
    beam.initialize()
    n = round(2 * 2 * math.pi / w / dt)
    ts, tip = np.zeros(n), np.zeros(n)
    for k in range(n):
        beam.step()
        d = beam.node_displacements()
        ts[k], tip[k] = beam.integrator.t, d[-1, 1] - d[0, 1]
    ref = _modal_tip(A, w, ts)
    peak = np.abs(ref).max()
    err = np.abs(tip - ref).max() / peak
    print(f"root near resonance: peak {peak / A:.3f} A, error {err:.3g} of it")
    assert peak > 4 * A  # the resonance amplifies (about 5.6 A here)
    assert err < 0.015, err
    # the root's velocity follows the Newmark update of the prescribed values: w A sin(w t), to O(dt^2)
    v_root = beam.node_velocities()[0, 1]
    assert abs(v_root - A * w * math.sin(w * ts[-1])) < 1e-3 * A * w
    # the moving root's work (reactions times its increments, booked as external work) is the energy
    # the beam holds: average-acceleration Newmark conserves energy (to round-off for a linear model;
    # the nonlinear terms here are ~(u/L)^2 = 1e-7)
    from gipsy_dolfinx.work_books import booked_work

    kinetic, strain = beam.energies()
    work = booked_work(beam.integrator)["external_work"]
    print(f"energy {kinetic + strain:.6e} J, support work {work:.6e} J")
    assert kinetic + strain > 0 and abs(kinetic + strain - work) < 1e-5 * (kinetic + strain)


@pytest.mark.engine
@pytest.mark.parametrize("model", ["nonlinear", "linear"])
def test_a_root_rotated_by_a_table_turns_the_beam_rigidly(cantilever, model):
    """Root ``rz`` by a table 0 -> 4 rad over t in [0, 1], held after (its last value); quasi-static,
    8 load steps of 0.5 rad, then 4 more at rest (the static predictor does not extrapolate there).

    The exact answer is the rigid rotation (tip at ``L (cos theta, sin theta, 0)``, every node's
    rotation ``Rz(theta)``, no strain): the multiplicative update reproduces it for any angle
    (tolerance 1e-9 L: Newton converged to 1e-8 relative on an unstrained state). The linear model
    prescribes the total rotation; small angle only (0.01 rad: its tip moves to (L, 0.01 L)).
    """
    from gipsy_dolfinx.beam_model import BeamModel

    top = 4.0 if model == "nonlinear" else 0.01
    table = DofMotion(table=[[0.0, 0.0], [1.0, top]])
    beam = BeamModel(cantilever(model=model, kind="static", supports=_support(rz=table)))
    beam.set_dt(0.125)
    beam.initialize()
    for _ in range(12):  # to t = 1.5: the table ends at 1
        beam.step()
        theta = table.value(beam.integrator.t)
        x = beam.node_positions()
        if model == "nonlinear":
            c, s = math.cos(theta), math.sin(theta)
            assert np.abs(x[-1] - LENGTH * np.array([c, s, 0])).max() < 1e-9 * LENGTH
            Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
            assert np.abs(beam.node_rotations() - Rz).max() < 1e-9
            assert beam.energies()[1] < 1e-12 * EI / LENGTH
        else:
            assert np.abs(x[-1] - np.array([LENGTH, theta * LENGTH, 0])).max() < 1e-9 * LENGTH
    assert theta == top


def test_a_beam_support_motion_is_checked():
    """The adapter's own spec refuses what the scene refuses (a free dof, two rotation axes)."""
    from gipsy_cosim.errors import ConfigError
    from gipsy_dolfinx.beam_spec import SupportSpec

    sine = DofMotion(sine={"amplitude": 0.1, "frequency": 1.0})
    with pytest.raises(ConfigError, match="does not fix"):
        SupportSpec(at="start", fix="translations", motion=(("rz", sine),))
    with pytest.raises(ConfigError, match="at most one prescribed rotation"):
        SupportSpec(at="start", fix="all", motion=(("rx", sine), ("rz", sine)))
    with pytest.raises(ConfigError, match="fix the other rotations"):
        SupportSpec(at="start", fix=("ux", "uy", "uz", "rz"), motion=(("rz", sine),))
    with pytest.raises(ConfigError, match="one of them"):
        SupportSpec(at="start", fix="all", displacement=(0, 0.1, 0), motion=(("uy", sine),))
