# SPDX-License-Identifier: GPL-3.0-or-later
"""A converged iterated coupling step creates no energy beyond its integrators' own error.

The scene is paper case 6.1 with the rod made as light as the particle (density 5.55 kg/m^3: rod
5.45 g, particle 5.45 g), the linear rod, and iterations to 1e-10 with Aitken. The system is
conservative (no damping, frictionless penalty contact, restitution 1), so the audit's
``injected`` (the change of kinetic + strain + contact energy) must go to zero with the step.

Until the structures took the interface load as the step's mean (gipsy_dolfinx.mean_loads), the
rod applied the DEM's interval-mean load as its end-of-step load: at dt = 2e-6 s the converged run
created 20 % of the impact energy, 8.4 % at 1e-6 s (measured in the same scene).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_engine_rod import E0, run_case

pytestmark = pytest.mark.engine

LIGHT = [
    "structures.rod.model=linear",
    "structures.rod.material.density=5.55",
    "time.end=1.2e-3",  # the contact and the rod's free swing after it
    "coupling.iterations=40",
    "coupling.tolerance=1e-10",
    "coupling.relaxation=aitken",
    "output.paraview=false",
]


def test_light_rod_impact_energy_error_converges_with_the_step(tmp_out):
    worst = {}
    for dt in (4e-6, 2e-6, 1e-6):
        res = run_case(tmp_out / f"dt{dt:g}", [*LIGHT, f"time.dt={dt}", f"output.every={dt}"])
        assert res["attrs"]["unconverged_steps"] == 0
        assert np.max(np.abs(res["force"])) > 1e3  # there was an impact (peak about 10 kN)
        worst[dt] = float(np.max(np.abs(res["energy"]["injected"]))) / E0
    # At the paper's step the largest energy error over the run is below 1 % of the impact
    # energy (observed 0.33 %; 20 % before). Halving the step divides it by more than 2 each time
    # (observed 9.3e-3, 3.3e-3, 8.4e-4: ratios 2.8 and 3.9, between first and second order; the
    # DEM's Verlet step and the penalty contact's resolution, omega dt = 0.2 at 4e-6 s, remain).
    assert worst[2e-6] < 0.01, worst
    assert worst[4e-6] / worst[2e-6] > 2.0 and worst[2e-6] / worst[1e-6] > 2.0, worst
