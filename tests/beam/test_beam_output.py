# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's rotations for output (gipsy_dolfinx.beam_output) against the model's own rotations_at.

Case 6.1's rod (nonlinear, contact points between its FE nodes) after a few coupled steps: after a
finished step the shortcut (``Q_nodes`` as it is) gives rotations_at's matrices bit for bit (the
tolerance is zero: the shortcut claims identity, not closeness); with a pending increment, a
non-finite value or a negative zero in ``Q_nodes`` it defers to rotations_at. The frames' compiled
rotations and rotation vectors (output_rotations_and_vectors) equal those and their np_logm to
1e-13 (rounding of different sums, see tests/beam/test_rotations_native.py), and with a pending
increment are them exactly. The rod's energies (one ScalarForms call) are those of assemble_scalar
per form, bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gipsy_cosim as gc
from gipsy_dolfinx.beam_output import _as_is, output_rotations, output_rotations_and_vectors
from gipsy_dolfinx.rotations import np_logm

pytestmark = pytest.mark.engine

CASE = Path(__file__).resolve().parents[2] / "cases" / "rod_impact" / "case.yaml"


def test_output_rotations_are_rotations_at_bit_for_bit(tmp_path):
    with gc.simulate(CASE, {"time.end": 2e-4, "output.paraview": "none"}, out_dir=tmp_path) as sim:
        sim.run()
        m = sim.structures[0]._ensure()
        pts = m.contact
        assert m.nonlinear and pts.node_blocks is None  # the interpolating path, the one 6.1 takes
        from dolfinx.fem import assemble_scalar

        energies = m.energies()
        assert energies == tuple(float(m.comm.allreduce(assemble_scalar(f))) for f in m._energy_forms)
        assert min(energies) > 0  # the particle has struck: kinetic and strain energy in the rod
        psi = m._blocks(m.w)[:, 3:]
        assert not psi.any()  # a finished step
        # rotate the nodes away from the identity (a rod after impact) so that Q has no exact zeros
        Q0 = m.Q_nodes.copy()
        turn = np.linspace(0.1, 0.7, len(Q0))[:, None] * np.array([0.3, -0.5, 0.8])
        from gipsy_dolfinx.rotations import np_expm

        m.Q_nodes[:] = np_expm(turn) @ Q0
        assert _as_is(m.Q_nodes)  # the shortcut is taken
        assert output_rotations(m, pts).tobytes() == m.rotations_at(pts).tobytes()
        R, vec = output_rotations_and_vectors(m, pts)
        ref = m.rotations_at(pts)
        assert np.abs(R - ref).max() < 1e-13 and np.abs(vec - np_logm(ref)).max() < 1e-13
        assert np.abs(vec).max() > 0.5  # turned: the comparison is of real rotations
        # a negative zero: defers (I Q would turn it into +0)
        m.Q_nodes[0, 0, 2] = -0.0
        assert not _as_is(m.Q_nodes)
        assert output_rotations(m, pts).tobytes() == m.rotations_at(pts).tobytes()
        # a pending increment: defers
        m.Q_nodes[:] = np_expm(turn) @ Q0
        m._blocks(m.w)[:, 3:] = 1e-3
        try:
            assert output_rotations(m, pts).tobytes() == m.rotations_at(pts).tobytes()
            R, vec = output_rotations_and_vectors(m, pts)
            assert R.tobytes() == m.rotations_at(pts).tobytes()
            assert vec.tobytes() == np_logm(R).tobytes()
        finally:
            m._blocks(m.w)[:, 3:] = 0.0
            m.Q_nodes[:] = Q0
