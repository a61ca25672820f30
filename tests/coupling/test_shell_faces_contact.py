# SPDX-License-Identifier: GPL-3.0-or-later
"""Contact at a shell's faces (``contact_side``), real LIGGGHTS + the dolfinx shell, coupled.

A grain of radius r on a flat plate of thickness t whose nodes are all clamped (so the mid-surface
stays at z = 0 and the director at e_z), with a linear penalty contact of stiffness k and damping
near critical. Closed forms:

- at rest on the top face it sits at z = r + t/2 - m g / k (its overlap is m g / k); on the
  mid-surface (``contact_side: mid``, the former contact) at z = r - m g / k;
- sliding, the friction force at the face is mu m g and the nodal moments on the mid-surface sum
  to (t/2 e_z) x F: M_y = t/2 F_x;
- a grain coming from below passes through a ``top`` face untouched (free flight, no spin), and
  bounces off a ``bottom`` face (and off ``both``).

This file also runs under ``mpirun -n 2`` (LIGGGHTS and the shell split, the same closed forms).
"""

from __future__ import annotations

import numpy as np
import pytest

import gipsy_cosim as gc

pytestmark = [pytest.mark.engine, pytest.mark.mpi]  # the same closed forms on 1 and 2 ranks

R, T, RHO, K, G, MU = 1.0e-3, 1.0e-3, 2000.0, 298.0, 9.81, 0.3
M = RHO * 4.0 / 3.0 * np.pi * R**3
END = 0.01  # [s]: 100 coupling steps


def _scene(side: str, z0: float, velocity=(0.0, 0.0, 0.0), friction: float = 0.0) -> gc.SceneFile:
    return gc.load(
        {
            "name": f"faces_{side}",
            "time": {"dt": 1.0e-4, "end": END},
            "output": {"dir": "out", "every": 1.0e-3, "paraview": False},
            "dem": {
                "domain": [[-0.005, -0.005, -0.01], [0.025, 0.025, 0.01]],
                "gravity": [0.0, 0.0, -G],
                "materials": {"grain": {"young": 1.0e6, "poisson": 0.3, "density": RHO, "friction": MU}},
                # inside a sub-triangle, away from its edges (a flat mesh's shared edges and nodes
                # are LIGGGHTS' business, not this test's)
                "particles": [
                    {
                        "material": "grain",
                        "radius": R,
                        "position": [0.0071, 0.0043, z0],
                        "velocity": [float(c) for c in velocity],
                    }
                ],
            },
            "structures": [
                {
                    "name": "plate",
                    "kind": "shell",
                    "model": "linear",
                    "contact_side": side,
                    "material": {"young": 7.0e10, "poisson": 0.3, "density": 2700.0},
                    "geometry": {
                        "kind": "rectangle",
                        "origin": [0, 0, 0],
                        "u": [0.02, 0, 0],
                        "v": [0, 0.02, 0],
                        "divisions": [2, 2],
                    },
                    "thickness": T,
                    "supports": [{"box": [[-1e-3, -1e-3, -1e-3], [0.021, 0.021, 1e-3]], "fix": "all"}],
                }
            ],
            # damping 0.1 N s/m: critical (2 sqrt(k m) = 0.0999), so the grain is at rest to
            # round-off within the run (omega t ~ 50)
            "contact": [
                {
                    "between": ["grain", "plate"],
                    "model": "penalty",
                    "stiffness": K,
                    "damping": 0.1,
                    "friction": friction,
                }
            ],
            "coupling": {"substeps": 10},
        }
    )


def _run(tmp_out, scene: gc.SceneFile):
    with gc.simulate(scene, out_dir=tmp_out / scene.scene.name) as sim:
        sim.run()
        p = sim.particles()
        plate = sim.structure("plate")
        return (
            p["position"][0],
            p["velocity"][0],
            p["spin"][0],
            plate.read("plate", "contact_force").sum(axis=0),
            plate.read("plate", "contact_moment").sum(axis=0),
        )


def test_grain_rests_on_the_top_face(tmp_out):
    x_face, v, _, f, m = _run(tmp_out, _scene("both", R + T / 2))
    x_mid, *_ = _run(tmp_out, _scene("mid", R))
    # round-off of z ~ 1.5e-3 m after 1000 DEM steps (observed 2e-18 m); a contact on the wrong
    # surface would be off by t/2 = 5e-4 m, a wrong overlap by m g / k = 2.8e-7 m
    assert abs(x_face[2] - (R + T / 2 - M * G / K)) < 1e-15, x_face[2]
    assert abs(x_mid[2] - (R - M * G / K)) < 1e-15, x_mid[2]
    assert abs(v[2]) < 1e-12
    np.testing.assert_allclose(f, [0.0, 0.0, -M * G], rtol=1e-12, atol=1e-20)  # the plate carries m g
    np.testing.assert_array_equal(m, 0.0)  # a normal force has no lever about the director


def test_friction_at_the_face_loads_the_mid_surface_with_its_moment(tmp_out):
    # dragged at 0.5 m/s: it slides for 2 v / (7 mu g) = 49 ms, longer than the run
    _, v, _, f, m = _run(tmp_out, _scene("both", R + T / 2, (0.5, 0.0, 0.0), friction=MU))
    assert 0.3 < v[0] < 0.5  # still sliding
    # Coulomb: F_x = mu m g on the plate, in the drag direction (observed to 1 ulp)
    assert abs(f[0] / (MU * M * G) - 1.0) < 1e-12, f[0] / (MU * M * G)
    # the moment sum is (t/2 e_z) x F: M_y = t/2 F_x to round-off, the rest zero
    assert abs(m[1] / (T / 2 * f[0]) - 1.0) < 1e-12, m[1] / (T / 2 * f[0])
    assert m[0] == 0.0 and m[2] == 0.0


@pytest.mark.parametrize("side", ["top", "bottom", "both"])
def test_grain_from_below(tmp_out, side):
    z0, v0 = -R - T / 2 - 1e-4, np.array([0.1, 0.0, 0.6])
    x, v, w, *_ = _run(tmp_out, _scene(side, z0, tuple(v0), friction=MU))
    free_v = v0 + [0.0, 0.0, -G * END]
    if side == "top":
        # the top face pushes only what comes from above: free flight (velocity Verlet is exact
        # for constant gravity: round-off), no spin left by the friction it met from behind (the
        # torque of a contact is 70 rad/s here; what is left is the torque formula's round-off)
        np.testing.assert_allclose(v, free_v, rtol=0, atol=1e-12)
        assert abs(x[2] - (z0 + v0[2] * END - 0.5 * G * END**2)) < 1e-15
        assert np.abs(w).max() < 1e-9, w
    else:
        assert v[2] < 0.0 and x[2] < -T / 2 - R + 1e-6  # bounced back down off the bottom face
        assert np.abs(w).max() > 1.0  # and friction set it spinning
