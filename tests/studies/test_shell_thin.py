# SPDX-License-Identifier: GPL-3.0-or-later
"""Shell thickness down to L/t = 1e4: no locking.

A cantilever plate (L = 0.2 m, b = 0.1 m, 8 x 2 cells, Poisson 0) under an end line force, solved
statically through a scene (structures only). With Poisson 0 the plate bends as a beam, so the
reference is Euler-Bernoulli, w = F L^3 / (3 E I), I = b t^3 / 12; shear deformation adds
(t/L)^2-order terms (1e-4 at L/t = 1e2). The force scales with t^3 so that w = 1e-3 L at every
thickness. A locking element's deflection would fall like (t/L)^2: 1e-4 of the reference at
L/t = 1e4 on this mesh.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene

pytestmark = [pytest.mark.engine, pytest.mark.mpi]

L, B, E = 0.2, 0.1, 7.0e10


@pytest.mark.parametrize("model", ["linear", "nonlinear"])
@pytest.mark.parametrize("ratio", [1e2, 1e3, 1e4])
def test_thin_plate_bends_without_locking(tmp_out, ratio, model):
    t = L / ratio
    force = 1e-3 * L * 3.0 * E * (B * t**3 / 12.0) / L**3
    d = {
        "name": "thin",
        "time": {"dt": 1.0, "end": 1.0},
        "output": {"dir": "o", "every": 1.0, "paraview": False},
        "structures": [
            {
                "name": "plate",
                "kind": "shell",
                "model": model,
                "material": {"young": E, "poisson": 0.0, "density": 2700.0},
                "geometry": {
                    "kind": "rectangle",
                    "origin": [0, 0, 0],
                    "u": [L, 0, 0],
                    "v": [0, B, 0],
                    "divisions": [8, 2],
                },
                "thickness": t,
                "integrator": {"scheme": "static"},
                "gravity": False,
                "supports": [{"box": [[-1e-3, -1e-3, -1e-3], [1e-3, B + 1e-3, 1e-3]], "fix": "all"}],
                "loads": [
                    {"box": [[L - 1e-3, -1e-3, -1e-3], [L + 1e-3, B + 1e-3, 1e-3]], "force": [0, 0, force]}
                ],
            }
        ],
    }
    sim = build(parse_scene(d), yaml.safe_dump(d), tmp_out, Path("."))
    try:
        sim.run()
    finally:
        sim.finalize()
    if sim.rank != 0:
        return
    with h5py.File(tmp_out / "results.h5", "r") as f:
        x0 = f["structures/plate/reference_position"][()]
        u = f["structures/plate/displacement"][-1]
    w = float(u[np.isclose(x0[:, 0], L), 2].mean()) / (1e-3 * L)
    # 1 %: the mesh's discretisation error is 0.2 % (observed 0.9985, 0.9978, 0.9977 for the linear
    # model at L/t = 1e2, 1e3, 1e4); locking would show as a fall with L/t, not 1 % scatter.
    assert w == pytest.approx(1.0, rel=0.01), f"L/t = {ratio:g}: tip deflection {w:.4f} of Euler-Bernoulli"
