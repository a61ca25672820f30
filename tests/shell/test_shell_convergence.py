# SPDX-License-Identifier: GPL-3.0-or-later
"""Mesh convergence order on a smooth linear problem with a closed-form solution.

A simply supported ("hard": the tangential rotation is held) square Reissner-Mindlin plate under
a uniform pressure; Navier's double series gives the exact centre deflection
``w = sum_{m,n odd} q_mn [1/(D pi^4 k^2) + 1/(kappa G t pi^2 k)] sin(m pi/2) sin(n pi/2)``,
``k = (m^2 + n^2)/a^2``, ``q_mn = 16 q / (pi^2 m n)``, ``kappa = 5/6``. Quarter model.
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import ShellLoad, ShellMaterial, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

from ._cases import STATIC, node_at

pytestmark = pytest.mark.engine

A, T, E, NU, Q = 1.0, 0.02, 1.0e7, 0.3, 1.0


def navier_centre_deflection(terms: int = 801) -> float:
    """Exact centre deflection of the hard simply supported Mindlin plate (series to ``terms``)."""
    m = np.arange(1, terms + 1, 2, dtype=float)
    M, N = np.meshgrid(m, m, indexing="ij")
    D = E * T**3 / (12 * (1 - NU**2))
    G = E / (2 * (1 + NU))
    k = (M**2 + N**2) / A**2
    q = 16 * Q / (np.pi**2 * M * N)
    sign = (-1.0) ** ((M - 1) / 2 + (N - 1) / 2)
    return float(np.sum(sign * q * (1 / (D * np.pi**4 * k**2) + 1 / (5 / 6 * G * T * np.pi**2 * k))))


def _centre(n: int) -> float:
    spec = ShellSpec(
        name="plate",
        thickness=T,
        material=ShellMaterial(E, NU, 1.0),
        surface=sm.plate(A / 2, A / 2, n, n),
        model="linear",
        integrator=STATIC,
        supports=(
            ShellSupport(group="x0", fix=("ux", "uy", "uz", "rx", "rz")),
            ShellSupport(group="y0", fix=("ux", "uy", "uz", "ry", "rz")),
            ShellSupport(group="x1", fix=("ux", "ry", "rz")),
            ShellSupport(group="y1", fix=("uy", "rx", "rz")),
        ),
        loads=(ShellLoad(group="all", pressure=Q),),
    )
    s = ShellStructure(spec)
    s.initialize()
    s.advance(1.0)
    w = s.node_values()[node_at(s.coupling.reference_points, (A / 2, A / 2, 0.0)), 2]
    s.finalize()
    return w


def test_mesh_convergence_order_simply_supported_plate():
    exact = navier_centre_deflection()
    ns = np.array([4, 8, 16])  # 32, 128, 512 six-node triangles on the quarter
    w = np.array([_centre(n) for n in ns])
    # the pressure acts along the mesh's normal (right-hand rule on the node order: +z here)
    assert np.all(w > 0), f"centre deflections {w}, expected along +z"
    errors = np.abs(w - exact) / exact
    slope = np.polyfit(np.log(1.0 / ns), np.log(errors), 1)[0]
    # P2 displacements: the deflection converges at least as h^2 (observed: 3.0e-2, 3.2e-3,
    # 2.9e-4, a fitted order of 3.35; PSRI's alpha = t^2/h^2 changes with h, so the order is
    # not exactly constant). Bound 2.0: clearly above a first-order (locking) behaviour.
    assert slope > 2.0, f"fitted order {slope:.2f}, relative errors {errors}"
    assert errors[-1] < 1e-3, f"finest mesh relative error {errors[-1]:.2e}"
