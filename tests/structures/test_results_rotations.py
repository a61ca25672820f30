# SPDX-License-Identifier: GPL-3.0-or-later
"""Nodal rotation vectors in results.h5, beams and shells, against closed forms (real dolfinx).

A cantilever under an end moment M bends into a circular arc: the section (director) turns by
``M s / EI`` at arc length s about the moment's axis, exactly. ``/structures/NAME/rotation`` holds
the rotation vector from the reference orientation at each output node, with ``units = rad``.
"""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

import gipsy_cosim as gc

pytestmark = pytest.mark.engine


def _scene(structure: dict) -> dict:
    return {"name": "rotations", "time": {"dt": 1.0, "end": 1.0}, "output": {"paraview": False},
            "structures": [structure]}


def test_beam_rotations_of_a_quarter_circle(tmp_path):
    E, r, L = 2.1e11, 0.01, 1.0
    ei = E * math.pi * r**4 / 4
    M = 0.5 * math.pi * ei / L  # the tip turns by pi/2
    beam = {
        "name": "rod", "kind": "beam",
        "material": {"young": E, "poisson": 0.3, "density": 8000.0},
        "geometry": {"start": [0, 0, 0], "end": [0, 0, L]},
        "section": {"shape": "circle", "radius": r},
        "elements": {"count": 8, "nodes": 3},
        "integrator": {"scheme": "static"},
        "supports": [{"at": "start", "fix": "all"}],
        "loads": [{"at": "end", "moment": [0.0, M, 0.0], "ramp": {"until": 1.0}}],  # cut as needed
    }
    with gc.simulate(_scene(beam), out_dir=tmp_path) as sim:
        sim.run()
    with h5py.File(tmp_path / "results.h5", "r") as f:
        rot = f["structures/rod/rotation"]
        assert rot.attrs["units"] == "rad" and rot.shape[0] == 2  # frames at t = 0 and 1
        theta = rot[-1]
        s = f["structures/rod/reference_position"][:, 2]
        assert np.all(rot[0] == 0.0)
        assert f["structures/rod/displacement"].attrs["units"] == "m"
    # at every output point (the contact-sphere centres, between the FE nodes too): about +y,
    # growing linearly to pi/2 (observed 4e-15 rad: the arc is exact in the beam's kinematics;
    # the tolerance is the Newton tolerance 1e-8 on the state)
    np.testing.assert_allclose(theta[:, 1], 0.5 * math.pi * s / L, rtol=0, atol=1e-8)
    np.testing.assert_allclose(theta[:, [0, 2]], 0.0, atol=1e-12)


def test_shell_rotations_of_a_plate_strip_under_an_end_moment(tmp_path):
    E, t, L, b = 1.0e9, 0.01, 1.0, 0.1
    D = E * t**3 / 12  # nu = 0
    M = 1.0e-3 * D * b / L  # a small rotation (the linear model): M L / (D b) = 1e-3 rad at the tip
    shell = {
        "name": "strip", "kind": "shell", "model": "linear",
        "material": {"young": E, "poisson": 0.0, "density": 1000.0},
        "geometry": {"kind": "plate", "length": L, "width": b, "divisions": [4, 1]},
        "thickness": t,
        "integrator": {"scheme": "static"},
        "supports": [{"group": "x0", "fix": "all"}],
        "loads": [{"group": "x1", "moment": [0.0, -M, 0.0]}],
    }
    with gc.simulate(_scene(shell), out_dir=tmp_path) as sim:
        sim.run()
    with h5py.File(tmp_path / "results.h5", "r") as f:
        rot = f["structures/strip/rotation"]
        assert rot.attrs["units"] == "rad"
        theta = rot[-1]
        x = f["structures/strip/reference_position"][:, 0]
        uz = f["structures/strip/displacement"][-1, :, 2]
    # pure bending: the normal turns by M x / (D b) about -y (the moment's axis), uniformly across
    # the width; P2 holds the linear rotation (observed 1e-10 of the tip rotation; asserted 1e-9)
    np.testing.assert_allclose(theta[:, 1], -M * x / (D * b), rtol=0, atol=1e-9 * M * L / (D * b) + 1e-15)
    np.testing.assert_allclose(theta[:, [0, 2]], 0.0, atol=1e-9)
    # and it is the slope of the deflection: w = M x^2 / (2 D b), dw/dx = -theta_y
    np.testing.assert_allclose(uz, M * x**2 / (2 * D * b), rtol=0, atol=1e-9 * M * L**2 / (D * b))


def test_a_shell_rotation_past_pi_is_written_as_its_principal_value():
    from gipsy_dolfinx.rotations import np_expm
    from gipsy_dolfinx.shell_structure import principal_rotation

    axis = np.array([0.0, 0.6, 0.8])
    angles = np.array([0.5, math.pi, 1.5 * math.pi, 2 * math.pi + 0.25, -4.0])
    p = principal_rotation(angles[:, None] * axis)
    # the same rotations, angle in [-pi, pi] along the same axis: 1.5 pi -> -0.5 pi, 2 pi + 0.25 -> 0.25
    np.testing.assert_allclose(p @ axis, [0.5, math.pi, -0.5 * math.pi, 0.25, 2 * math.pi - 4.0], atol=1e-14)
    np.testing.assert_allclose(np_expm(p), np_expm(angles[:, None] * axis), atol=1e-14)
