# SPDX-License-Identifier: GPL-3.0-or-later
"""The stored rotation evaluated once per step at the quadrature points (session 9).

``adapters/dolfinx/shell_stored_points.py`` evaluates the stored rotation's frame, director and
director gradient at the quadrature points when the stored rotations change, and the nonlinear
shell's energy reads them there instead of evaluating the interpolated field ``expm(phi) R_c``
(and its gradient) at every assembly. The energy is the same function of the unknown, so the
residual and the Jacobian must be the same as those of the field (``ShellModel.stored_at_points
= False``, the code before), checked with real dolfinx at a state far from the reference (stored
rotations up to 0.5 rad varying over the panel, a step's increment of 0.1 rad and 5 % of the
size), after an accepted step (the stored rotations change: the points are evaluated anew) and
after a restore. On one and two ranks (``-m mpi``).
"""

from __future__ import annotations

import numpy as np
import pytest
from mpi4py import MPI
from petsc4py import PETSc

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_model import ShellModel
from gipsy_dolfinx.shell_spec import ShellIntegrator, ShellMaterial, ShellNewton, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

DT = 1e-4
#: the two kernels evaluate the same function in a different order: round-off (1e-16) amplified
#: by the cancellation in the strains (F.F - 1 of strains of about 1e-2 here) and by the sums
#: over cells; observed 2.0e-16 (residual), 9.3e-17 (Jacobian) and 3.9e-16 (after the accepted
#: step) on one rank and on two. A wrong or stale term changes the residual at order 1
TOL = 1e-12


def _panel() -> ShellSpec:
    # a curved panel (the director varies: its gradient is not zero), clamped on one edge
    return ShellSpec(
        name="panel", thickness=0.01, material=ShellMaterial(7.0e10, 0.3, 2700.0),
        surface=sm.cylinder_panel(1.0, 1.0, 60.0, 3, 2), model="nonlinear",
        integrator=ShellIntegrator("newmark"), newton=ShellNewton(modified=True),
        supports=(ShellSupport(group="x0"),),
    )


def _shell(stored: bool, monkeypatch) -> ShellStructure:
    monkeypatch.setattr(ShellModel, "stored_at_points", stored)
    s = ShellStructure(_panel(), MPI.COMM_WORLD)
    s.initialize()
    s.integrator = s._make_integrator(DT)
    return s


def _state(s: ShellStructure) -> None:
    """Stored rotations up to 0.5 rad and a step's increment (u, psi) at every node."""
    m = s.model
    x = m.nodes.x[m.nodes.owned]
    theta = np.stack([0.5 * x[:, 0], 0.3 * x[:, 0] * x[:, 1], 0.2 * np.sin(3 * x[:, 2])], 1)
    m.rotations.set_total(m.nodes.owned, theta)
    q = np.concatenate([0.05 * np.stack([x[:, 0] ** 2, x[:, 1] * x[:, 0], -x[:, 0]], 1),
                        0.1 * np.stack([x[:, 1], x[:, 0] ** 2, x[:, 2] * x[:, 0]], 1)], 1)
    m.set_nodal(m.w, q)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    comm = MPI.COMM_WORLD
    num = comm.allreduce(float(np.sum((a - b) ** 2)))
    den = comm.allreduce(float(np.sum(b**2)))
    return float(np.sqrt(num / den))


def _residual(s: ShellStructure) -> np.ndarray:
    return s.integrator.solver.assemble_rhs().array.copy()


def _jacobian_difference(a: ShellStructure, b: ShellStructure) -> float:
    for s in (a, b):
        s.integrator.solver.assemble_jacobian()
    A, B = a.integrator.solver.A, b.integrator.solver.A
    D = A.duplicate(copy=True)
    D.axpy(-1.0, B)
    out = D.norm(PETSc.NormType.FROBENIUS) / B.norm(PETSc.NormType.FROBENIUS)
    D.destroy()
    return out


@pytest.mark.engine
@pytest.mark.mpi
def test_stored_points_give_the_fields_residual_and_jacobian(monkeypatch):
    new, old = _shell(True, monkeypatch), _shell(False, monkeypatch)
    assert new.model.stored_points is not None and old.model.stored_points is None
    for s in (new, old):
        _state(s)
        s.model.set_time(DT, DT)
    r_old = _residual(old)
    assert MPI.COMM_WORLD.allreduce(float(np.abs(r_old).max()), op=MPI.MAX) > 1.0  # a loaded state [N]
    assert _relative(_residual(new), r_old) <= TOL
    assert _jacobian_difference(new, old) <= TOL
    # an accepted step changes the stored rotations (R_n <- expm(psi) R_n, psi = 0): the points
    # are evaluated anew; then a new increment on top
    saved = [s.model.save_state() for s in (new, old)]
    for s in (new, old):
        s.model.accept_step()
        _state_increment(s)
    assert _relative(_residual(new), _residual(old)) <= TOL
    # back to the saved rotations (a restart, a coupling iteration's restore)
    for s, st in zip((new, old), saved, strict=True):
        s.model.restore_state(st)
    assert _relative(_residual(new), _residual(old)) <= TOL
    for s in (new, old):
        s.finalize()


def _state_increment(s: ShellStructure) -> None:
    m = s.model
    x = m.nodes.x[m.nodes.owned]
    q = np.concatenate([0.02 * np.stack([x[:, 1], x[:, 0], x[:, 0] * x[:, 2]], 1),
                        0.05 * np.stack([x[:, 0], -x[:, 1], x[:, 0] ** 2], 1)], 1)
    m.set_nodal(m.w, q)
