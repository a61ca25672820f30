# SPDX-License-Identifier: GPL-3.0-or-later
"""Places by mesh entities, tractions and arc-length path following: serial and 2 ranks agree.

Each rank solves alone on COMM_SELF and together with the others on COMM_WORLD (as
tests/shell/test_shell_mpi.py); on one rank both are the same run, so the tests hold serially too.
"""

from __future__ import annotations

import numpy as np
import pytest
from mpi4py import MPI

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.load_control import LoadControlSpec
from gipsy_dolfinx.shell_spec import (
    ShellIntegrator,
    ShellLoad,
    ShellMaterial,
    ShellNewton,
    ShellSpec,
    ShellSupport,
)
from gipsy_dolfinx.shell_structure import ShellStructure
from tests.structures.test_scene_loads import slit_surface

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def _run(spec: ShellSpec, comm, steps: int) -> tuple[np.ndarray, float | None]:
    s = ShellStructure(spec, comm)
    s.initialize()
    for _ in range(steps):
        s.advance(1.0)
    out = s.node_values(), s.nodes().load_factor
    s.finalize()
    return out


def test_slit_clamped_by_group_and_traction_serial_and_parallel_agree():
    pts, cells, low, high = slit_surface()
    groups = {"lip_low": np.unique(low), "lip_high": np.unique(high)}
    surf = sm.SurfaceMesh(pts, cells, groups, {"all": np.arange(len(cells))})
    spec = ShellSpec(name="slit", thickness=0.01, material=ShellMaterial(1e9, 0.3, 1000.0), surface=surf,
                     model="linear", integrator=ShellIntegrator("quasi_static"),
                     supports=(ShellSupport(group="lip_low"),),
                     loads=(ShellLoad(traction=(0.0, 0.0, -1.0)),))
    alone, _ = _run(spec, MPI.COMM_SELF, 1)
    together, _ = _run(spec, MPI.COMM_WORLD, 1)
    free = np.setdiff1d(groups["lip_high"], groups["lip_low"])
    for u in (alone, together):  # on every partition: one lip clamped, the other free
        assert np.all(u[groups["lip_low"]] == 0.0)
        assert np.all(np.abs(u[free, 2]) > 1e-3 * np.abs(u[:, 2]).max())
    # LU of differently ordered systems: round-off times the condition number (as test_shell_mpi)
    np.testing.assert_allclose(together, alone, rtol=0, atol=1e-7 * np.abs(alone).max())


def test_arc_length_on_a_shell_serial_and_parallel_agree():
    # a nonlinear cantilever strip under an end force, three arc-length steps
    spec = ShellSpec(name="strip", thickness=0.1, material=ShellMaterial(1.2e6, 0.0, 1.0),
                     surface=sm.plate(10.0, 1.0, 8, 2), model="nonlinear",
                     integrator=ShellIntegrator("quasi_static",
                                                control=LoadControlSpec(method="arc_length", initial=0.5)),
                     newton=ShellNewton(max_iterations=30),
                     supports=(ShellSupport(group="x0"),),
                     loads=(ShellLoad(group="x1", force=(0.0, 0.0, 4.0)),))
    alone, lam1 = _run(spec, MPI.COMM_SELF, 3)
    together, lam2 = _run(spec, MPI.COMM_WORLD, 3)
    assert lam1 is not None and lam1 > 0.5  # three steps along the path, the load rising
    assert abs(lam2 - lam1) < 1e-7 * lam1, (lam1, lam2)
    np.testing.assert_allclose(together, alone, rtol=0, atol=1e-7 * np.abs(alone).max())
