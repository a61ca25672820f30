# SPDX-License-Identifier: GPL-3.0-or-later
"""Exact (piecewise-linear ODE) solution of a sphere striking a spring-mass through a penalty spring.

Motion along x. Particle: mass m, radius r, position x_p; structure point: mass M on spring K,
contact sphere radius R at X + u. While the gap g = x_p - (X + u) - (r + R) is negative, a spring
k pushes them apart. Each phase is a linear ODE y' = A y + b solved with a matrix exponential;
contact start and end are located by bisection on the exact solution. This is the monolithic
reference for the staggered scheme and is independent of the coupling code.
"""

from __future__ import annotations

import numpy as np


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential (scaling and squaring with a 20-term Taylor series; exact to round-off here)."""
    norm = np.linalg.norm(a, 1)
    s = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0 else 0
    b = a / 2**s
    out = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for i in range(1, 21):
        term = term @ b / i
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def _system(contact: bool, m, M, K, k, X, rr):
    # y = [x_p, v_p, u, v_s, 1]
    a = np.zeros((5, 5))
    a[0, 1] = 1.0
    a[2, 3] = 1.0
    a[3, 2] = -K / M
    if contact:
        # f_p = -k g = -k (x_p - X - u - rr)
        a[1, 0] = -k / m
        a[1, 2] = k / m
        a[1, 4] = k * (X + rr) / m
        a[3, 0] = k / M
        a[3, 2] += -k / M
        a[3, 4] = -k * (X + rr) / M
    return a


def exact_two_body(m, r, xp0, vp0, M, K, R, X, k, times):
    """States [x_p, v_p, u, v_s] at ``times`` (sorted, starting >= 0)."""
    rr = r + R
    gap = lambda y: y[0] - (X + y[2]) - rr  # noqa: E731
    y = np.array([xp0, vp0, 0.0, 0.0, 1.0])
    t = 0.0
    contact = gap(y) < 0
    out = np.zeros((len(times), 4))
    i = 0
    times = np.asarray(times, dtype=float)
    while i < len(times):
        a = _system(contact, m, M, K, k, X, rr)
        # next sample time; check for a sign change of the gap before it
        t_next = times[i]
        h = t_next - t
        y_next = expm(a * h) @ y if h > 0 else y
        if (gap(y_next) < 0) != contact and h > 0:
            lo, hi = 0.0, h
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if (gap(expm(a * mid) @ y) < 0) != contact:
                    hi = mid
                else:
                    lo = mid
                if hi - lo < 1e-18:
                    break
            y = expm(a * hi) @ y
            t += hi
            contact = not contact
            continue
        y, t = y_next, t_next
        out[i] = y[:4]
        i += 1
    return out
