# SPDX-License-Identifier: GPL-3.0-or-later
"""Independent reference: a particle striking a clamped linear Timoshenko rod through a penalty spring.

Written from the textbook, sharing no code with the adapters: the rod (along z, bending in x-z)
is discretized in numpy with the same element as the scene asks for (3-node Lagrange elements,
unknowns w and theta per node, shear strain w' - theta, 2-point reduced integration of the
strain energy, 3-point consistent mass with rotary inertia), and clamped at z = 0. The particle
(mass m, radius r) touches the contact sphere (radius R) of one node j through the penalty k.

Time is exact: each phase (free flight / contact) is a linear undamped system solved by modal
superposition, and contact start/end are found by bisection on the exact solution. The only
differences to a coupled run are therefore the time integration and the staggering.
"""

from __future__ import annotations

import numpy as np


def rod_matrices(L, radius, E, nu, rho, n_el):
    """Mass and stiffness of the clamped rod, dofs (w, theta) of nodes 1..2 n_el (node 0 removed)."""
    A, inertia = np.pi * radius**2, np.pi * radius**4 / 4
    G = E / (2 * (1 + nu))
    kappa = 6 * (1 + nu) / (7 + 6 * nu)
    n_nodes = 2 * n_el + 1
    K = np.zeros((2 * n_nodes, 2 * n_nodes))
    M = np.zeros_like(K)
    le = L / n_el
    g2 = np.array([-1, 1]) / np.sqrt(3.0), np.array([1.0, 1.0])
    g3 = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]), np.array([5, 8, 5]) / 9

    def shape(xi):
        n = np.array([xi * (xi - 1) / 2, 1 - xi * xi, xi * (xi + 1) / 2])
        dn = np.array([xi - 0.5, -2 * xi, xi + 0.5]) * 2 / le
        return n, dn

    for e in range(n_el):
        nodes = [2 * e, 2 * e + 1, 2 * e + 2]
        wd = [2 * i for i in nodes]
        td = [2 * i + 1 for i in nodes]
        ke = np.zeros((6, 6))
        me = np.zeros((6, 6))
        for xi, wt in zip(*g2, strict=True):
            n, dn = shape(xi)
            jac = wt * le / 2
            bb = np.concatenate([np.zeros(3), dn])  # theta'
            bs = np.concatenate([dn, -n])  # w' - theta
            ke += jac * (E * inertia * np.outer(bb, bb) + kappa * G * A * np.outer(bs, bs))
        for xi, wt in zip(*g3, strict=True):
            n, _ = shape(xi)
            jac = wt * le / 2
            nw = np.concatenate([n, np.zeros(3)])
            nt = np.concatenate([np.zeros(3), n])
            me += jac * (rho * A * np.outer(nw, nw) + rho * inertia * np.outer(nt, nt))
        idx = np.array(wd + td)
        K[np.ix_(idx, idx)] += ke
        M[np.ix_(idx, idx)] += me
    keep = np.arange(2, 2 * n_nodes)  # clamp node 0: w = theta = 0
    return M[np.ix_(keep, keep)], K[np.ix_(keep, keep)]


class _Modal:
    """Exact solution of M q'' + K q = b from (q0, v0) by modal superposition."""

    def __init__(self, M, K, b):
        Lc = np.linalg.cholesky(M)
        Li = np.linalg.inv(Lc)
        lam, V = np.linalg.eigh(Li @ K @ Li.T)
        self.w = np.sqrt(lam)
        self.phi = Li.T @ V  # mass-normalized modes
        self.qs = np.linalg.solve(K, b)
        self.M = M

    def start(self, q0, v0):
        self.a = self.phi.T @ self.M @ (q0 - self.qs)
        self.c = self.phi.T @ self.M @ v0 / self.w

    def at(self, t):
        t = np.atleast_1d(t)[:, None]
        cs, sn = np.cos(self.w * t), np.sin(self.w * t)
        q = self.qs + (cs * self.a + sn * self.c) @ self.phi.T
        v = (-self.w * sn * self.a + self.w * cs * self.c) @ self.phi.T
        return q, v


def particle_on_rod(
    times, *, L=0.5, radius=0.025, E=2.1e11, nu=0.3, rho=8000.0, n_el=10, z_hit=0.45, m, r, x0, v0, k
):
    """Tip deflection w(L), particle position and velocity, and contact force at ``times``.

    Returns a dict of arrays: ``tip``, ``xp``, ``vp``, ``force`` (on the rod, along x), and the
    contact interval ``t_contact`` = (start, end).
    """
    M, K = rod_matrices(L, radius, E, nu, rho, n_el)
    n = M.shape[0]
    j = int(round(z_hit / (L / (2 * n_el))))  # node index of the contact sphere
    jw = 2 * (j - 1)  # its w dof after removing node 0
    tip = n - 2
    d = r + radius
    # contact phase: q = [rod dofs, x_p]
    Mc = np.zeros((n + 1, n + 1))
    Mc[:n, :n] = M
    Mc[n, n] = m
    Kc = np.zeros_like(Mc)
    Kc[:n, :n] = K
    e = np.zeros(n + 1)
    e[n], e[jw] = 1.0, -1.0
    Kc += k * np.outer(e, e)
    bc = k * d * e
    contact = _Modal(Mc, Kc, bc)
    free = _Modal(M, K, np.zeros(n))
    t1 = (x0 - d) / -v0  # the rod is at rest until the particle arrives
    q1 = np.zeros(n + 1)
    q1[n] = d
    qd1 = np.zeros(n + 1)
    qd1[n] = v0
    contact.start(q1, qd1)
    gap = lambda s: contact.at(s)[0][0, n] - contact.at(s)[0][0, jw] - d  # noqa: E731
    s = np.linspace(0.0, 20 * np.pi / np.sqrt(k / m), 20001)[1:]
    qs, _ = contact.at(s)
    g = qs[:, n] - qs[:, jw] - d
    i = int(np.argmax(g > 0))
    assert g[i] > 0, "the particle did not separate within the search window"
    lo, hi = s[i - 1], s[i]
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) < 0 else (lo, mid)
    t2 = t1 + hi
    q2, v2 = contact.at(hi)
    free.start(q2[0, :n], v2[0, :n])
    xp2, vp2 = q2[0, n], v2[0, n]
    times = np.asarray(times, dtype=float)
    out = {k_: np.zeros(len(times)) for k_ in ("tip", "xp", "vp", "force")}
    for i, t in enumerate(times):
        if t <= t1:
            out["xp"][i], out["vp"][i] = x0 + v0 * t, v0
        elif t <= t2:
            q, v = contact.at(t - t1)
            out["tip"][i], out["xp"][i], out["vp"][i] = q[0, tip], q[0, n], v[0, n]
            out["force"][i] = -k * max(d - (q[0, n] - q[0, jw]), 0.0)
        else:
            q, _ = free.at(t - t2)
            out["tip"][i], out["xp"][i], out["vp"][i] = q[0, tip], xp2 + vp2 * (t - t2), vp2
    out["t_contact"] = (t1, t2)
    return out
