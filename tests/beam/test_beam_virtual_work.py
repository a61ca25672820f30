# SPDX-License-Identifier: GPL-3.0-or-later
"""The nonlinear beam's written-out internal virtual work against UFL's derivative of its strain energy.

:meth:`.BeamForms.internal_virtual_work` (what the model solves with) and
:meth:`.BeamForms.internal_form` (``derivative(W dx, w, test)``, the reference) are the same
function of the state; both are compiled by FFCx and assembled by dolfinx here at states far from
the reference one (rotations of the history up to ~1 rad, step rotations from 1e-6 rad, on the
Taylor branch of ``exp``, to 0.5 rad, past it), on a rod oblique to every axis.
"""

from __future__ import annotations

import numpy as np
import pytest


def _rotations(rng, n: int, scale: float) -> np.ndarray:
    """``n`` rotation tensors of angles ~``scale`` (Rodrigues' formula, numpy)."""
    out = np.empty((n, 3, 3))
    for i in range(n):
        p = rng.normal(size=3) * scale
        t = np.linalg.norm(p)
        P = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
        out[i] = np.eye(3) + np.sin(t) / t * P + (1 - np.cos(t)) / t**2 * P @ P
    return out


@pytest.mark.parametrize("nodes", [2, 3])
def test_virtual_work_is_the_derivative_of_the_strain_energy(cantilever, nodes):
    from dolfinx import fem
    from mpi4py import MPI

    from gipsy_dolfinx import beam_spec as bs
    from gipsy_dolfinx.beam_model import BeamModel

    geometry = bs.GeometrySpec(start=(0.0, 0.0, 0.0), end=(0.6, 0.5, 0.3))
    model = BeamModel(cantilever(count=4, nodes=nodes, geometry=geometry), MPI.COMM_WORLD)
    assert model.internal_form(model.w) is not None and not model.energy_derivative
    z = fem.Function(model.V)
    reference = fem.form(model.forms.internal_form(model.w, z))
    written = fem.form(model.forms.internal_virtual_work(model.w))
    rng = np.random.default_rng(7)
    x = model.w.x.array
    worst = 0.0
    for psi_scale in (1e-6, 1e-3, 0.5):
        x[:] = rng.normal(size=x.size) * 1e-2
        x.reshape(-1, 6)[:, 3:] = rng.normal(size=(x.size // 6, 3)) * psi_scale
        for f in (model.Qn, model.Qm):
            f.x.array.reshape(-1, 9)[:] = _rotations(rng, f.x.array.size // 9, 0.8).reshape(-1, 9)
        model.kn.x.array[:] = rng.normal(size=model.kn.x.array.size)
        b_ref = fem.assemble_vector(reference).array
        b = fem.assemble_vector(written).array
        scale = np.max(np.abs(b_ref))
        assert scale > 0
        worst = max(worst, float(np.max(np.abs(b - b_ref)) / scale))
    # the two kernels sum the same ~100 products per entry in different orders: rounding of
    # ~1e-16 each (measured 3e-16 on case 6.1's rod); 1e-13 leaves room, and any error in the
    # written-out variation (a sign, a frame, a missing term) shows at 1e-3 or more
    assert worst < 1e-13, worst
