# SPDX-License-Identifier: GPL-3.0-or-later
"""The Python API on the paper's case 6.1 (docs/python_api.md); CI runs it (tests/core/test_python_api.py).

Run it from the repository root: ``docker/env.sh python3 docs/examples/python_api.py [OUT_DIR]``.
It stops the impact when the particle has rebounded, reads the rod's nodes, the interface force and
the energy, then runs a second simulation in the same process by stepping it by hand.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import gipsy_cosim as gc

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())

# 1. Load the scene, override values (keys as in `gipsy run --set`), validate: no engine starts.
scene = gc.load("cases/rod_impact/case.yaml", {"time.end": 4.0e-4, "output.paraview": False})
for w in gc.validate(scene):
    print("warning:", w)

# 2. Simulate, and stop on a condition: the contact has ended (the force is back to zero).
peak = 0.0


def contact_over(sim: gc.Simulation) -> bool:
    """Called after every step; True stops the run."""
    global peak
    force = float(np.linalg.norm(sim.interface_force("rod"), axis=1).sum())
    peak = max(peak, force)
    return peak > 0.0 and force == 0.0


with gc.simulate(scene, out_dir=out / "impact") as sim:
    sim.run(callback=contact_over)
    p = sim.particles()
    rod = sim.nodes("rod")  # reference, displacement, velocity, rotation, cells
    e = sim.energy()
    vx, tip, q = p["velocity"][0, 0], rod.displacement[-1, 0], rod.rotation[-1]
    print(f"contact over at t = {sim.time:.3e} s (step {sim.step_index}): rebound {vx:.4f} m/s")
    print(f"peak interface force {peak:.1f} N; tip displacement {tip * 1e3:.4f} mm")
    print(f"tip rotation about y {np.degrees(np.arctan2(q[0, 2], q[0, 0])):.4f} deg")
    rod_e = e["kinetic_structures"] + e["strain"]
    print(f"energy: ball {e['kinetic_particles']:.4f} J, rod {rod_e:.4f} J, injected {e['injected']:.2e} J")

# 3. A second simulation in the same process, stepped by hand (the engines of the first are closed).
with gc.simulate(scene, {"time.end": 1.0e-4}, out_dir=out / "stepped") as sim:
    while sim.step_index < 50:
        sim.step()
    print(f"stepped to t = {sim.time:.3e} s; particle x = {sim.particles()['position'][0, 0]:.5f} m")
