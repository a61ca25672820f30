# SPDX-License-Identifier: GPL-3.0-or-later
"""IQN-ILS against Aitken on the analytic many-point added-mass model (added_mass_chain.py).

Six glued particles of mass ratios r/10 .. r on a chain of six unit masses: each coupling step is a
linear fixed point whose Jacobian has six different eigenvalues, about -m_a,i / (4 m_s). The
converged iterated coupling must reproduce the monolithic solution of the combined system
(:func:`added_mass_chain.monolithic`); IQN-ILS must get there in fewer iterations than Aitken.

Tolerance 1e-8: the map's own evaluation is noisy at about 3e-10 of the load at r = 100 (the
structure's acceleration comes from (u1 - u) / (beta dt^2) of positions near 0.1 m), so a tighter
tolerance measures the noise floor, not the method (both then "stall").
"""

from __future__ import annotations

import numpy as np
import pytest
from added_mass_chain import coupled, monolithic

STEPS = 100


def _run(ratio: float, **opts) -> tuple[float, float, int]:
    h, c, reports = coupled(ratio, STEPS, iterations=100, tolerance=1e-8, factor=0.1, **opts)
    ref = monolithic(ratio, STEPS)
    err = float(np.abs(h - ref).max() / np.abs(ref).max())
    return float(np.mean([r.iterations for r in reports])), err, c.unconverged_steps


@pytest.mark.parametrize("ratio", [3, 30, 100])
def test_iqn_ils_converges_to_the_monolithic_solution_in_fewer_iterations_than_aitken(ratio):
    it_a, err_a, bad_a = _run(ratio, relaxation="aitken")
    it_q, err_q, bad_q = _run(ratio, relaxation="iqn-ils")
    # measured (mean iterations per step): Aitken 5.8 / 7.3 / 8.7, IQN-ILS 3.0 / 3.5 / 3.4 at
    # r = 3 / 30 / 100; both reproduce the monolithic history to < 3e-7 of its amplitude
    assert bad_a == 0 and bad_q == 0
    assert err_q < 1e-6 and err_a < 1e-6, (err_q, err_a)
    assert it_q < 4.0, it_q
    assert it_q < 0.6 * it_a, (it_q, it_a)


def test_reuse_of_past_steps_is_what_makes_it_cheap():
    # without reuse IQN-ILS needs about N + 1 iterations for N independent modes (here 6: 8.7
    # measured at r = 100, like Aitken's 8.7); reusing 8 past steps' secants, 3.4
    it_0, err_0, _ = _run(100, relaxation="iqn-ils", reuse=0)
    it_8, err_8, _ = _run(100, relaxation="iqn-ils", reuse=8)
    assert it_8 < 0.5 * it_0 and max(err_0, err_8) < 1e-6, (it_0, it_8)


def test_a_contact_switch_resets_the_history_and_is_counted():
    """Particles that lift off (zero load at a point) change the interface map: the past steps'
    columns go (this step's stay)."""
    from gipsy_cosim.acceleration import IQNILS

    h, c, _ = coupled(3, 5, iterations=20, tolerance=1e-8, relaxation="iqn-ils")
    assert c.qn_resets == 0 and isinstance(c.relaxation, IQNILS)
    dem = c.dem
    dem.m[0] = 0.0  # the first particle is gone: its point carries no load from now on
    c.step()
    assert c.qn_resets == 1 and c.relaxation.resets == 1


def test_the_linear_predictor_saves_iterations():
    # measured at r = 30: 3.5 iterations per step without, 2.3 with the predictor 2 F_n - F_n-1
    it_none, err_none, _ = _run(30, relaxation="iqn-ils")
    it_lin, err_lin, _ = _run(30, relaxation="iqn-ils", predictor="linear")
    assert it_lin <= it_none and max(err_none, err_lin) < 1e-6, (it_none, it_lin)
