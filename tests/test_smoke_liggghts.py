# SPDX-License-Identifier: GPL-3.0-or-later
"""Smoke test of the LIGGGHTS side through the project's ctypes binding: a sphere bounces on a plane.

A sphere dropped from rest at height h0 (gap between sphere and plane) onto a rigid plane with
Hertz contact and coefficient of restitution e leaves the plane at speed e * v_impact, so the next
apex is at e^2 h0 (no air drag; friction plays no part in a normal impact). LIGGGHTS' Hertz damping
is calibrated to give exactly e at the contact level; the tolerance of 2 % on the apex ratio
covers the velocity-Verlet sampling of the apex (dt * v / h0 ~ 1e-4) and the fact that the
calibration is exact only in the limit of a short contact.
"""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def test_sphere_bounces_to_e_squared_height(comm, tmp_out):
    from gipsy_liggghts.binding import Liggghts

    r, h0, e, g, dt = 0.01, 0.05, 0.7, 9.81, 1e-6
    lmp = Liggghts(tmp_out, comm)
    try:
        lmp.commands([
            "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
            "communicate single vel yes", "units si",
            "region box block -0.05 0.05 -0.05 0.05 0 0.1 units box", "create_box 1 box",
            "neighbor 0.002 bin", "neigh_modify delay 0",
            "fix m1 all property/global youngsModulus peratomtype 1e7",
            "fix m2 all property/global poissonsRatio peratomtype 0.3",
            f"fix m3 all property/global coefficientRestitution peratomtypepair 1 {e}",
            "fix m4 all property/global coefficientFriction peratomtypepair 1 0.5",
            "pair_style gran model hertz tangential history", "pair_coeff * *",
            f"timestep {dt}",
            "fix floor all wall/gran model hertz tangential history primitive type 1 zplane 0.0",
            f"fix grav all gravity {g} vector 0 0 -1",
            "fix integr all nve/sphere",
            f"create_atoms 1 single 0 0 {r + h0} units box",
            f"set atom 1 diameter {2 * r} density 2500",
        ])
        t_fall = np.sqrt(2 * h0 / g)
        lmp.command(f"run {int(1.2 * t_fall / dt)}")   # past the impact, on the way up
        apex = 0.0
        chunk = 500
        for _ in range(int(1.5 * t_fall / dt) // chunk):
            lmp.command(f"run {chunk} pre no post no")
            state = lmp.gather(np.array([1]))
            apex = max(apex, state["x"][0, 2] - r)
            if state["v"][0, 2] < 0:                   # falling again: the apex has passed
                break
    finally:
        lmp.close()
    ratio = apex / h0
    print(f"apex/h0 = {ratio:.5f}, e^2 = {e**2:.5f}")
    assert 0 < ratio < 1, f"rebound apex/h0 = {ratio:.4f} outside (0, 1): energy was created"
    assert ratio == pytest.approx(e**2, rel=0.02), f"apex/h0 = {ratio:.4f}, expected e^2 = {e**2:.4f}"
