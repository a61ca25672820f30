# SPDX-License-Identifier: GPL-3.0-or-later
"""Particles resting on a lighter structure: the added-mass instability of the plain staggered
scheme, and its two cures (explicit relaxation, iterations), with analytic stand-in engines.

A particle of mass m_a = 3 m_s lies, under a body force, on a structure of mass m_s on a spring,
glued to it by a contact stiffer than anything the step resolves; it starts at static equilibrium,
disturbed by a 1 mm/s kick. The load the structure receives answers the previous interval's
acceleration, L_n+1 = -m_a (a_n-1 + a_n) / 2 with a_n = L_n / m_s: the roots of
lambda^2 + (r/2) lambda + r/2 = 0 (r = m_a/m_s) leave the unit circle once r > 2, whatever the step
size (case 6.2's grains pile like this on the chute: locally r is about 3.6). Explicit relaxation
w, L_n+1 = (1 - w) L_n + w F_dem,n, has the product of roots w r / 2: stable for w < 2 / r.
"""

from __future__ import annotations

import numpy as np
import pytest
from fakes import SpringMass

from gipsy_cosim.coupling import CouplingOptions, StaggeredCoupling, StructureLink
from gipsy_cosim.timing import StageTimers

M_S, K_S = 1.0, 1.0e4  # structure: omega 100 rad/s alone, 50 rad/s with the particle
M_A, G = 3.0, -10.0  # particle mass [kg], body force per mass along x [m/s^2]
H = 1.0e-4


class GluedParticle:
    """The DEM side of a particle that follows the structure's surface exactly (a contact much
    stiffer than anything the step resolves): over an advance it receives the written surface
    velocity change, so the load on the structure is m_a (g - dv/H)."""

    def __init__(self) -> None:
        self.v0 = self.v1 = 0.0
        self.x = 0.0
        self.load = M_A * G

    def initialize(self) -> None:
        pass

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        if field == "surface_velocity":
            self.v1 = float(np.asarray(values)[0, 0])
        elif field == "surface_position":
            self.x = float(np.asarray(values)[0, 0])

    def advance(self, h: float) -> None:
        self.load = M_A * (G - (self.v1 - self.v0) / h)
        self.v0 = self.v1

    def read(self, mesh: str, field: str) -> np.ndarray:
        out = np.zeros((1, 3))
        if field == "contact_force":
            out[0, 0] = self.load
        return out

    def save_state(self):
        return (self.v0, self.v1, self.load)

    def restore_state(self, s) -> None:
        self.v0, self.v1, self.load = s

    def reach(self):
        return np.array([[self.x, 0.0, 0.0]]), np.array([0.1]), np.array([[self.v0, 0.0, 0.0]])

    def finalize(self) -> None:
        pass


def run(steps: int, **opts) -> np.ndarray:
    """Structure displacement history, from static equilibrium plus a 1 mm/s kick."""
    u0 = M_A * G / K_S  # the spring carries the particle's weight
    st = SpringMass("s", M_S, K_S, (0.0, 0.0, 0.0), 0.1, v0=(1e-3, 0.0, 0.0))
    st.u[0] = u0
    st.f[0] = st.f_next[0] = u0 * K_S  # the weight, on the structure
    st.a[:] = 0.0
    dem = GluedParticle()
    dem.v0 = dem.v1 = 1e-3
    c = StaggeredCoupling(
        dem,
        [StructureLink(st, "s", contact_radius=0.1)],
        H,
        CouplingOptions(sleep=False, **opts),
        StageTimers(),
        particles=dem.reach,
    )
    c.initialize()
    c.buffers["s"].force[0, 0] = st.f[0]
    c.buffers["s"].applied_prev[0, 0] = st.f[0]
    hist = np.zeros(steps)
    for i in range(steps):
        c.step()
        hist[i] = st.u[0] - u0
    return hist


def test_plain_staggering_grows_at_the_added_mass_rate():
    h = run(400)
    growth = (np.abs(h[-1]) / np.abs(h[-101])) ** 0.01  # per step, over the last 100 steps
    # the model's sqrt(r / 2) = 1.22; 1.1 leaves room for the spring and the start-up
    assert growth > 1.1, growth


@pytest.mark.parametrize("w", [0.1, 0.2, 0.4, 0.6])
def test_explicit_relaxation_is_stable_below_two_over_the_mass_ratio(w):
    # 2 / r = 0.67: all four are below it
    ref = run(400, iterations=30, tolerance=1e-12, relaxation="aitken")
    h = run(400, relaxation="constant", factor=w)
    amp = np.abs(ref).max()  # the kick on the combined mode (50 rad/s): 2e-5 m
    assert amp == pytest.approx(1e-3 / 50.0, rel=0.02)  # the iterated solution is the exact one
    # the load lags the iterated one by about H (1 - w) / w, which shifts the phase of the
    # combined mode by omega H (1 - w) / w <= 0.045 rad here (measured 3.3 % of the amplitude at
    # w = 0.1, 0.6 % at 0.6): 10 % of the amplitude
    assert np.abs(h - ref).max() < 0.1 * amp, np.abs(h - ref).max() / amp


def test_explicit_relaxation_above_the_bound_grows():
    h = run(400, relaxation="constant", factor=0.9)
    assert np.abs(h[-1]) > 1e3 * np.abs(h[:10]).max()
