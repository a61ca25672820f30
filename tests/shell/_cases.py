# SPDX-License-Identifier: GPL-3.0-or-later
"""Benchmark shells shared by the shell tests (specs only; no engine work at import)."""

from __future__ import annotations

import numpy as np

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import (
    ShellIntegrator,
    ShellLoad,
    ShellMaterial,
    ShellNewton,
    ShellSpec,
    ShellSupport,
)

STATIC = ShellIntegrator("quasi_static")


def scordelis_lo(n: int, model: str = "linear") -> ShellSpec:
    """Quarter Scordelis-Lo roof (R 25, L 50, 40 deg, t 0.25, E 4.32e8, nu 0, 90 per unit area)."""
    surf = sm.cylinder_panel(25.0, 25.0, 40.0, n, n)
    thickness = 0.25
    # self-weight 90 per unit area = rho t g with g = 1: density 360
    return ShellSpec(
        name="roof",
        thickness=thickness,
        material=ShellMaterial(4.32e8, 0.0, 90.0 / thickness),
        surface=surf,
        model=model,
        integrator=STATIC,
        gravity=(0.0, 0.0, -1.0),
        supports=(
            ShellSupport(group="x0", fix=("uy", "uz")),  # rigid diaphragm
            ShellSupport(group="x1", fix=("ux", "ry", "rz")),  # symmetry x = L/2
            ShellSupport(group="crown", fix=("uy", "rx", "rz")),  # symmetry y = 0
        ),
    )


def cantilever(nx: int, ny: int, model: str = "nonlinear", modified: bool = False) -> ShellSpec:
    """Sze's cantilever plate: L 10, b 1, t 0.1, E 1.2e6, nu 0, end shear P_max = 4 (ramped to t = 1)."""
    return ShellSpec(
        name="plate",
        thickness=0.1,
        material=ShellMaterial(1.2e6, 0.0, 1.0),
        surface=sm.plate(10.0, 1.0, nx, ny),
        model=model,
        integrator=STATIC,
        newton=ShellNewton(modified=modified, max_iterations=60),
        supports=(ShellSupport(group="x0"),),
        loads=(ShellLoad(group="x1", force=(0.0, 0.0, 4.0), ramp_until=1.0),),
    )


def hemisphere(n: int, load: float, model: str) -> ShellSpec:
    """Quarter pinched hemisphere with an 18 deg hole (R 10, t 0.04, E 6.825e7, nu 0.3).

    ``load`` is the force at each of A (+x) and B (-y) of the quarter model, that is half the
    force of the full hemisphere (A and B lie on the symmetry planes).
    """
    surf = sm.hemisphere(10.0, 18.0, n)
    mid = surf.points[surf.groups["equator"][n]]  # equator at 45 deg: removes the rigid z motion
    return ShellSpec(
        name="hemisphere",
        thickness=0.04,
        material=ShellMaterial(6.825e7, 0.3, 1.0),
        surface=surf,
        model=model,
        integrator=STATIC,
        bubble=True,  # P2 + B3: far less membrane locking under these point loads
        newton=ShellNewton(max_iterations=40),
        supports=(
            ShellSupport(group="y0", fix=("uy", "rx", "rz")),
            ShellSupport(group="x0", fix=("ux", "ry", "rz")),
            ShellSupport(box=(tuple(mid - 1e-6), tuple(mid + 1e-6)), fix=("uz",)),
        ),
        loads=(
            ShellLoad(group="A", force=(load, 0.0, 0.0), ramp_until=1.0),
            ShellLoad(group="B", force=(0.0, -load, 0.0), ramp_until=1.0),
        ),
    )


def node_at(points: np.ndarray, p) -> int:
    """Index of the node at point p (raises if there is none)."""
    d = np.linalg.norm(points - np.asarray(p, float), axis=1)
    i = int(np.argmin(d))
    if d[i] > 1e-9 * max(1.0, np.abs(points).max()):
        raise AssertionError(f"no node at {p}")
    return i
