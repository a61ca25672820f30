# SPDX-License-Identifier: GPL-3.0-or-later
"""ScalarForms (several scalar forms, one reduction) against dolfinx's assemble_scalar and an allreduce each.

Tolerance 0: the same packed data, the same assembly and, per value, the same sum over the ranks,
so the same floats (serial and on 2 ranks, where the values are sums of two partitions' parts).
The forms hold a coefficient that changes between calls (packed anew each call) and a constant.
"""

from __future__ import annotations

import numpy as np
import pytest
import ufl
from dolfinx import fem, mesh
from dolfinx.fem import assemble_scalar
from mpi4py import MPI

from gipsy_dolfinx.scalar_forms import ScalarForms

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def test_scalar_forms_are_assemble_scalar_and_allreduce_bit_for_bit():
    comm = MPI.COMM_WORLD
    msh = mesh.create_unit_interval(comm, 12)
    V = fem.functionspace(msh, ("Lagrange", 2))
    u = fem.Function(V)
    c = fem.Constant(msh, 0.5)
    x = ufl.SpatialCoordinate(msh)[0]
    forms = [fem.form(0.5 * u * u * ufl.dx), fem.form((c * ufl.sin(u) + x) * ufl.dx),
             fem.form(x * x * ufl.dx)]
    sums = ScalarForms(forms, comm)
    rng = np.random.default_rng(comm.rank)
    for k in range(3):
        u.x.array[:] = rng.normal(size=u.x.array.size)
        u.x.scatter_forward()
        c.value = 0.5 + k
        got = sums()
        ref = tuple(float(comm.allreduce(assemble_scalar(f), op=MPI.SUM)) for f in forms)
        assert np.array(got).tobytes() == np.array(ref).tobytes(), (got, ref)
    assert abs(got[2] - 1.0 / 3.0) < 1e-14  # int x^2 on [0, 1]: exact for P2 geometry to rounding
