# SPDX-License-Identifier: GPL-3.0-or-later
"""Serial and distributed runs agree: the same beam on COMM_SELF and on COMM_WORLD, in one run.

Under ``mpirun -n 2`` the world run is distributed over 2 ranks while the self run is serial on
each rank, so the comparison is serial vs parallel; serially both are the same (and must agree).
Differences come only from the order of floating-point sums in assembly and LU (~1e-14), passed
through Newton iterations converged to 1e-8 relative: 1e-9 of L leaves a wide margin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import EI, LENGTH

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def _static(cantilever, comm):
    from gipsy_dolfinx.beam_model import BeamModel
    from gipsy_dolfinx.beam_spec import LoadSpec

    P = EI / LENGTH**2
    beam = BeamModel(
        cantilever(loads=[LoadSpec(at="end", force=(0, -P, 0.2 * P), moment=(0, 0, 0.5 * EI), ramp=1.0)]),
        comm,
    )
    beam.set_dt(0.25)
    beam.initialize()
    for _ in range(4):
        beam.step()
    return beam.node_positions(), beam.node_rotations()


def _dynamic(cantilever, comm, model):
    from gipsy_dolfinx.beam_structure import BeamStructure

    spec = cantilever(
        nodes=2, count=7, kind="generalized_alpha", model=model, coupling_points=(0.3, 0.71, 1.0)
    )
    beam = BeamStructure(spec, comm, dt=5e-3)
    beam.initialize()
    beam.write("rod", "contact_force", np.array([[0, 1e-3, 0], [0, 0, -2e-3], [1e-4, -1e-3, 0]]))
    beam.write("rod", "contact_moment", np.array([[0, 0, 0], [1e-5, 0, 0], [0, 0, 0]]))
    for _ in range(5):
        beam.advance(5e-3)
    out = [beam.read("rod", f) for f in ("surface_position", "surface_velocity", "surface_angular_velocity")]
    # the frames' rotations (compiled on each rank's points, then gathered, for the nonlinear beam)
    # are the numpy path's to rounding (tests/beam/test_rotations_native.py: 1e-13)
    from gipsy_dolfinx.beam_output import output_rotations
    from gipsy_dolfinx.rotations import np_logm

    nodes, m = beam.nodes(), beam._ensure()
    if m.nonlinear:  # the compiled path is the one taken (points between nodes, a finished step)
        from gipsy_dolfinx.beam_output import _KERNELS

        assert m.contact.node_blocks is None and _KERNELS.get(m.contact) is not None
        assert m.contact._serial == (comm.size == 1)  # under mpirun: the gathered branch
    R = output_rotations(m, m.contact)
    assert np.abs(nodes.rotation - R).max() < 1e-13
    assert np.abs(nodes.rotation_vector - np_logm(R)).max() < 1e-13
    out += [nodes.rotation.reshape(-1, 9), nodes.rotation_vector]
    beam.finalize()
    return out


def test_static_large_deflection_agrees(cantilever, comm):
    from mpi4py import MPI

    xw, Qw = _static(cantilever, comm)
    xs, Qs = _static(cantilever, MPI.COMM_SELF)
    assert np.abs(xw - xs).max() < 1e-9 * LENGTH
    assert np.abs(Qw - Qs).max() < 1e-9
    assert abs(np.linalg.norm(xw[-1] - [LENGTH, 0, 0])) > 0.1 * LENGTH  # a large deflection indeed
    gathered = comm.allgather(xw)
    assert all(np.array_equal(g, xw) for g in gathered)  # identical on every rank


@pytest.mark.parametrize("model", ["nonlinear", "linear"])
def test_dynamic_coupled_loads_agree(cantilever, comm, model):
    from mpi4py import MPI

    world = _dynamic(cantilever, comm, model)
    serial = _dynamic(cantilever, MPI.COMM_SELF, model)
    for w, s in zip(world, serial, strict=True):
        scale = max(np.abs(s).max(), 1e-30)
        assert np.abs(w - s).max() < 1e-9 * max(scale, math.ulp(1.0)), (w, s)
