# SPDX-License-Identifier: GPL-3.0-or-later
"""An analytic many-point added-mass model: particles glued onto a chain of masses and springs.

N point masses m_s,i on the x axis, joined by springs k (both ends fixed), move along x; on each a
particle of mass m_a,i rests, glued by a contact stiffer than anything the step resolves, under a
body force g. The DEM side (:class:`GluedParticles`) answers an advance with the load that the
written surface velocity change implies, L_i = m_a,i (g - dv_i / H), where the manager writes the
velocity of the surface's straight motion over the step, (x1 - x0) / H (what a particle glued to
LIGGGHTS' interpolated mesh follows); the structure (:class:`SpringChain`) is integrated with
average-acceleration Newmark. One coupling step is the fixed point of the linear map x -> L(x) with
the Jacobian about -diag(m_a / m_s) / 4: its eigenvalues
spread over the particles' mass ratios, which a single relaxation factor (Aitken) cannot all damp
at once, while a quasi-Newton method learns them.

:func:`monolithic` integrates the combined system with the same Newmark rule in one solve per
step: the converged iterated coupling must reproduce it.
"""

from __future__ import annotations

import numpy as np

from gipsy_cosim.coupling import CouplingOptions, StaggeredCoupling, StructureLink
from gipsy_cosim.protocol import StructureNodes
from gipsy_cosim.timing import StageTimers

H = 1.0e-4
G = -10.0


def stiffness(n: int, k: float) -> np.ndarray:
    """The chain's stiffness matrix (springs k between neighbours and to both walls)."""
    K = 2.0 * k * np.eye(n) - k * np.eye(n, k=1) - k * np.eye(n, k=-1)
    return K


class SpringChain:
    """Masses on springs, Newmark (beta 1/4, gamma 1/2), loads along x at the step's end."""

    kind = "beam"
    switch_time = None

    def __init__(self, name: str, masses: np.ndarray, k: float, kick: float = 1e-3) -> None:
        self.name = name
        self.m = np.asarray(masses, dtype=float)
        n = len(self.m)
        self.K = stiffness(n, k)
        self.X = np.column_stack([np.arange(n, dtype=float), np.zeros(n), np.zeros(n)])
        self.u, self.v, self.a = np.zeros(n), np.full(n, kick), np.zeros(n)
        self.f_next = np.zeros(n)
        self.t = 0.0

    def initialize(self) -> None:
        pass

    def advance(self, dt: float) -> None:
        b, g = 0.25, 0.5
        keff = np.diag(self.m / (b * dt * dt)) + self.K
        rhs = self.f_next + self.m * (self.u / (b * dt * dt) + self.v / (b * dt) + (0.5 / b - 1) * self.a)
        u1 = np.linalg.solve(keff, rhs)
        a1 = (u1 - self.u) / (b * dt * dt) - self.v / (b * dt) - (0.5 / b - 1) * self.a
        self.v = self.v + dt * ((1 - g) * self.a + g * a1)
        self.u, self.a = u1, a1
        self.t += dt

    def read(self, mesh: str, field: str) -> np.ndarray:
        n = len(self.m)
        out = np.zeros((n, 3))
        if field == "surface_position":
            return self.X + np.column_stack([self.u, np.zeros(n), np.zeros(n)])
        if field == "surface_velocity":
            out[:, 0] = self.v
        return out

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        if field == "contact_force":
            self.f_next = np.asarray(values, dtype=float)[:, 0].copy()

    def save_state(self):
        return (self.u.copy(), self.v.copy(), self.a.copy(), self.t)

    def restore_state(self, s) -> None:
        self.u, self.v, self.a = (x.copy() for x in s[:3])
        self.t = s[3]

    def finalize(self) -> None:
        pass

    def energy(self) -> dict[str, float]:
        return {"kinetic": 0.5 * float(self.m @ self.v**2), "strain": 0.5 * float(self.u @ self.K @ self.u)}

    def nodes(self) -> StructureNodes:
        x = self.read(self.name, "surface_position")
        n = len(self.m)
        cells = np.column_stack([np.arange(n - 1), np.arange(1, n)])
        v = self.read(self.name, "surface_velocity")
        return StructureNodes(self.X, x - self.X, v, None, ("line", cells))

    def global_state(self, state):
        return state

    def local_state(self, state):
        return state


class GluedParticles:
    """The DEM side: per point, the load m_a,i (g - dv_i / H) of a particle moving with the surface."""

    name = "dem"
    version = "fake"
    interpolates = False

    def __init__(self, masses: np.ndarray, kick: float = 1e-3) -> None:
        self.m = np.asarray(masses, dtype=float)
        self.v0 = np.full(len(self.m), kick)
        self.v1 = self.v0.copy()
        self.load = self.m * G

    def initialize(self) -> None:
        pass

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        if field == "surface_velocity":
            self.v1 = np.asarray(values, dtype=float)[:, 0].copy()

    def advance(self, h: float) -> None:
        self.load = self.m * (G - (self.v1 - self.v0) / h)
        self.v0 = self.v1.copy()

    def read(self, mesh: str, field: str) -> np.ndarray:
        out = np.zeros((len(self.m), 3))
        if field == "contact_force":
            out[:, 0] = self.load
        return out

    def save_state(self):
        return (self.v0.copy(), self.v1.copy(), self.load.copy())

    def restore_state(self, s) -> None:
        self.v0, self.v1, self.load = (x.copy() for x in s)

    def finalize(self) -> None:
        pass


def masses(ratio: float, n: int = 6, m_s: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Structure masses (all m_s) and particle masses spread from ratio / 10 to ratio times them."""
    return np.full(n, m_s), m_s * ratio * np.geomspace(0.1, 1.0, n)


def coupled(ratio: float, steps: int, k: float = 1.0e4, **opts) -> tuple[np.ndarray, StaggeredCoupling, list]:
    """Displacement history (steps, n) from static equilibrium plus a 1 mm/s kick; the manager; reports."""
    ms, ma = masses(ratio)
    st = SpringChain("chain", ms, k)
    u0 = np.linalg.solve(st.K, ma * G)  # the springs carry the particles' weights
    st.u[:] = u0
    st.f_next[:] = ma * G
    st.a[:] = 0.0
    dem = GluedParticles(ma)
    c = StaggeredCoupling(
        dem, [StructureLink(st, "chain", contact_radius=0.1)], H, CouplingOptions(sleep=False, **opts),
        StageTimers(),
    )
    c.initialize()
    c.buffers["chain"].force[:, 0] = ma * G
    c.buffers["chain"].applied_prev[:, 0] = ma * G
    hist = np.zeros((steps, len(ms)))
    reports = []
    for i in range(steps):
        reports.append(c.step())
        hist[i] = st.u - u0
    return hist, c, reports


def monolithic(ratio: float, steps: int, k: float = 1.0e4) -> np.ndarray:
    """The combined system with the coupled scheme's rule, one solve per step (the reference).

    The structure: M a1 + K u1 = L with Newmark (the load at the step's end); the particles:
    L = m_a (g - (c1 - c0) / H) with the chord velocities c1 = (u1 - u0) / H of this step and c0 of
    the last. With u1 = p + b H^2 a1 (p: Newmark's predictor):
    (M + b M_a + b H^2 K) a1 = m_a g - M_a ((p - u0) / H - c0) / H - K p.
    """
    ms, ma = masses(ratio)
    K = stiffness(len(ms), k)
    u0 = np.linalg.solve(K, ma * G)
    u, v, a = u0.copy(), np.full(len(ms), 1e-3), np.zeros(len(ms))
    c = v.copy()  # the velocity first written to the DEM: the structure's initial one
    b, dt = 0.25, H
    hist = np.zeros((steps, len(ms)))
    for i in range(steps):
        pred = u + dt * v + dt * dt * (0.5 - b) * a
        A = np.diag(ms + b * ma) + b * dt * dt * K
        a1 = np.linalg.solve(A, ma * G - ma * ((pred - u) / dt - c) / dt - K @ pred)
        u1 = pred + b * dt * dt * a1
        v = v + 0.5 * dt * (a + a1)
        c = (u1 - u) / dt
        u, a = u1, a1
        hist[i] = u - u0
    return hist
