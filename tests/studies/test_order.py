# SPDX-License-Identifier: GPL-3.0-or-later
"""Observed time-convergence order of the staggered scheme, with and without iterations.

Scene: the coupling core's analytic stand-ins (tests/coupling/fakes.py): the paper's particle
(1 cm, 1300 kg/m^3, -60 m/s, penalty 1.41e7 N/m) strikes a spring-mass structure, integrated with
Newmark (trapezoidal, second order) and velocity Verlet (second order). The reference is the
exact piecewise-linear solution (tests/coupling/reference.py). Fakes, not the real engines,
because the order needs several dt down to 5e-7 s and errors far below the engines' other error
sources (mesh, Newton tolerance); they run in about a second. The real-engine counterpart is the
dt rows of the case 6.1 study (cases/rod_impact/README.md) and tests/coupling/test_engine_rod.py.

Expected orders:

- explicit staggering (one pass per step): the structure gets the DEM load of the previous
  interval, a lag of one step: first order, whatever the load convention;
- iterated to convergence with the DEM's interval-average load (impulse / H, the LIGGGHTS adapter's
  default): the trapezoidal structure takes the average over [t_n, t_n+1] as its end-of-step load,
  a shift of H/2: still first order, with a smaller constant;
- iterated with the end-of-step load (``coupling.dem_loads: end_of_step``): the converged step is
  the monolithic trapezoidal/Verlet pair, second order.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "coupling"))
from fakes import PenaltyDem, SpringMass  # noqa: E402
from reference import exact_two_body  # noqa: E402

from gipsy_cosim.coupling import CouplingOptions, StaggeredCoupling, StructureLink  # noqa: E402

M_P = 1300.0 * 4.0 / 3.0 * np.pi * 0.01**3
R_P, K_C, R_S = 0.01, 1.41e7, 0.025
X_P0, V_P0 = 0.037, -60.0
M_S, K_S = 0.05, 2.0e6
T_END = 3.0e-4
DTS = [4e-6, 2e-6, 1e-6, 5e-7]


class EndOfStepDem(PenaltyDem):
    """The same DEM, handing the structure its contact force at the end of the step."""

    def read(self, mesh: str, field: str) -> np.ndarray:
        if field == "contact_force":
            return self.f_s[mesh].copy()
        return super().read(mesh, field)


def tip_error(H: float, iterations: int, dem_cls: type) -> float:
    """Max structure displacement error over [0, T_END] relative to the exact peak."""
    st = SpringMass("s", M_S, K_S, (0.0, 0.0, 0.0), R_S)
    dem = dem_cls(M_P, R_P, [(X_P0, 0, 0)], [(V_P0, 0, 0)], K_C)
    dem.add_surface("s", R_S, 1)
    opts = CouplingOptions(iterations=iterations, tolerance=1e-13)
    c = StaggeredCoupling(dem, [StructureLink(st, "s", contact_radius=R_S)], H, opts)
    dem.initialize()
    c.initialize()
    n = int(round(T_END / H))
    u = np.zeros(n)
    for i in range(n):
        c.step()
        u[i] = st.u[0]
    assert c.unconverged_steps == 0
    ref = exact_two_body(M_P, R_P, X_P0, V_P0, M_S, K_S, R_S, 0.0, K_C, H * np.arange(1, n + 1))
    return float(np.max(np.abs(u - ref[:, 2])) / np.max(np.abs(ref[:, 2])))


@pytest.mark.parametrize(
    ("iterations", "dem_cls", "order"),
    [
        (1, PenaltyDem, 1.0),  # explicit, impulse loads (observed 1.003)
        (1, EndOfStepDem, 1.0),  # explicit, end-of-step loads (observed 0.999)
        (50, PenaltyDem, 1.0),  # iterated, impulse loads (observed 0.992)
        (50, EndOfStepDem, 2.0),  # iterated, end-of-step loads (observed 1.962)
    ],
    ids=["explicit-impulse", "explicit-end", "iterated-impulse", "iterated-end"],
)
def test_time_order_of_the_staggered_scheme(iterations, dem_cls, order):
    errs = np.array([tip_error(H, iterations, dem_cls) for H in DTS])
    slope = float(np.polyfit(np.log(DTS), np.log(errs), 1)[0])
    # +-0.15: the contact's start and end fall at different places inside a step at each dt, which
    # perturbs the slope by a few hundredths (observed within 0.04 of the integer order); 0.15 still
    # tells first from second order.
    assert abs(slope - order) < 0.15, f"observed order {slope:.3f}, expected {order}; errors {errs}"


def test_iterations_lower_the_error_constant():
    # Same first order, but iterating removes the lag: the error drops ~3x at every dt (observed 3.1x).
    for H in DTS[:2]:
        e1, e50 = tip_error(H, 1, PenaltyDem), tip_error(H, 50, PenaltyDem)
        assert e50 < e1 / 2.5, (H, e1, e50)
