# SPDX-License-Identifier: GPL-3.0-or-later
"""Prescribed support motion of a shell (supports[j].motion) on the real engine.

A strip [0, L] x [0, B] in the xy plane whose edge x = 0 is clamped and turned about y by a
prescribed angle table: quasi-statically the strip turns rigidly with it (the exact answer: every
node at ``Ry(theta) X``, rotation ``(0, theta, 0)``, no strain), for any angle through the
multiplicative rotation update (nonlinear) and for a small angle (linear). Then the same motion
under Newmark: a snapshot restored mid-run repeats the continuous run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_cosim.scene.motion import DofMotion
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import ShellIntegrator, ShellMaterial, ShellNewton, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

pytestmark = pytest.mark.engine

L, B, T, E = 1.0, 0.2, 0.02, 1.0e6


def _strip(model: str, table: DofMotion, scheme: str = "quasi_static") -> ShellStructure:
    spec = ShellSpec(
        name="strip",
        thickness=T,
        material=ShellMaterial(E, 0.3, 100.0),
        surface=sm.plate(L, B, 6, 1),
        model=model,
        integrator=ShellIntegrator(scheme),
        newton=ShellNewton(tolerance=1e-10, max_iterations=30),
        supports=(ShellSupport(group="x0", fix="all", motion=(("ry", table),)),),
    )
    s = ShellStructure(spec)
    s.initialize()
    return s


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["nonlinear", "linear"])
def test_an_edge_turned_by_a_table_turns_the_strip_rigidly(model):
    """Edge ``ry``: 0 -> 2.5 rad over t in [0, 1] (nonlinear; 0.01 rad linear), 5 load steps.

    Tolerances: positions 1e-8 L and rotations 1e-8 rad (Newton to 1e-10 on an unstrained state:
    rounding only); strain energy below 1e-12 of ``E t L B`` (a strain of 1e-6 would give 5e-13).
    The linear model prescribes the total small rotation: the tip goes to ``(L, y, -theta L)``.
    """
    top = 2.5 if model == "nonlinear" else 0.01
    table = DofMotion(table=[[0.0, 0.0], [1.0, top]])
    s = _strip(model, table)
    X = s.coupling.reference_points
    for _ in range(5):
        s.advance(0.2)
        theta = table.value(s.integrator.t)
        q = s.node_values()
        if model == "nonlinear":
            c, s_ = math.cos(theta), math.sin(theta)
            Ry = np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]])
            assert np.abs(X + q[:, :3] - X @ Ry.T).max() < 1e-8 * L, theta
        else:
            zero = 0 * X[:, 0]
            assert np.abs(q[:, :3] - np.stack([zero, zero, -theta * X[:, 0]], 1)).max() < 1e-8 * L
        assert np.abs(q[:, 3:] - (0.0, theta, 0.0)).max() < 1e-8, theta
        assert s.energy()["strain"] < 1e-12 * E * T * L * B
    assert theta == top
    s.finalize()


def test_a_restored_snapshot_repeats_the_moving_support():
    """Newmark with the edge turning by a table (0 -> 0.5 rad over 1 s): save after 3 steps, run 3
    more, restore and run them again: the same values (1e-12: the same operations on the same
    numbers; the step's rotation increment is recomputed from the restored time)."""
    table = DofMotion(table=[[0.0, 0.0], [1.0, 0.5]])
    s = _strip("nonlinear", table, scheme="newmark")
    dt = 0.05
    for _ in range(3):
        s.advance(dt)
    snap = s.save_state()
    runs = []
    for _ in range(2):
        for _ in range(3):
            s.advance(dt)
        runs.append(s.node_values())
        s.restore_state(snap)
    assert np.abs(runs[0] - runs[1]).max() < 1e-12
    # the edge is where the table says, at t = 6 dt
    edge = np.flatnonzero(s.coupling.reference_points[:, 0] < 1e-12)
    assert np.abs(runs[0][edge, 4] - table.value(6 * dt)).max() < 1e-12
    s.finalize()
