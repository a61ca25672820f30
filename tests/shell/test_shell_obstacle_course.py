# SPDX-License-Identifier: GPL-3.0-or-later
"""The linear shell obstacle course (MacNeal & Harder 1985; Belytschko et al. 1985), real dolfinx.

The pinched cylinder with rigid end diaphragms (1.8248e-5 under the load), the Scordelis-Lo roof
(0.3024 at the midpoint of the free edge) and the pinched hemisphere with an 18 degree hole (0.094
at the load points), each on the N x N quarter (eighth) meshes of the obstacle course, N = 4, 8, 16
(2 N^2 six-node triangles), regular and distorted (Lee & Bathe 2004: every edge divided in the
ratio 1 : 2 : ... : N, opposite edges in reverse), with the element these bending-dominated shells
need: P2 + cubic bubble displacement (``bubble=True``), P2 rotation, PSRI. Each case asserts the
value at N = 8 and 16 and how fast the error falls between N and 2N. The table of all of them
(and of the other locking treatments) is made by ``benchmarks/shell_convergence.py``; see
tests/shell/README.md.
"""

from __future__ import annotations

import functools

import pytest

from ._cases import OBSTACLE_COURSE, obstacle_course

pytestmark = pytest.mark.engine


@functools.cache
def _errors(case: str, distorted: bool) -> dict[int, float]:
    """Relative errors against the published reference at N = 4, 8, 16."""
    return {
        n: obstacle_course(case, n, distorted, bubble=True) / OBSTACLE_COURSE[case] - 1 for n in (4, 8, 16)
    }


def _check(case, distorted, bound8, bound16, ratio_from, min_ratio):
    e = _errors(case, distorted)
    msg = f"{case} ({'distorted' if distorted else 'regular'}): errors {e}"
    assert abs(e[8]) < bound8, msg
    assert abs(e[16]) < bound16, msg
    n = ratio_from
    ratio = abs(e[n]) / abs(e[2 * n])
    assert ratio > min_ratio, f"{msg}; e({n})/e({2 * n}) = {ratio:.2f}, expected > {min_ratio}"


def test_pinched_cylinder_regular():
    # Observed +2.50 % (N 8), +2.47 % (N 16), then +1.97 % (32), +1.80 % (64): the element
    # converges from above towards about 1.856e-5 (Richardson from 16, 32, 64), 1.7 % above the
    # thin-shell reference (a shear-deformable shell is softer under a point load). Bounds 3 %.
    # Order: the error falls 2.7x from N 4 to 8 (-6.7 % -> +2.5 %; bound 2); N 8 -> 16 changes the
    # value by 3e-4 of itself only, asserted below as the Cauchy difference.
    _check("pinched cylinder", False, 0.03, 0.03, 4, 2.0)
    e = _errors("pinched cylinder", False)
    assert abs(e[16] - e[8]) < abs(e[8] - e[4]) / 16, f"successive differences {e}"


def test_pinched_cylinder_distorted():
    # Observed -4.88 % (N 8), +2.61 % (N 16): the same limit as the regular mesh. Bounds 6 %, 3 %.
    # Order: 6.6x from N 4 to 8 (bound 4).
    _check("pinched cylinder", True, 0.06, 0.03, 4, 4.0)


def test_scordelis_lo_regular():
    # Observed -0.41 % (N 8), -0.26 % (N 16); 0.3024 is itself a deep-shell value that the
    # shear-deformable shells approach from about 0.2 % below, which limits the ratio at N 8 -> 16.
    # Bounds 1 % (the issue's). Order: 3.5x from N 4 to 8 (-1.41 % -> -0.41 %; bound 3).
    _check("Scordelis-Lo", False, 0.01, 0.01, 4, 3.0)


def test_scordelis_lo_distorted():
    # Observed -1.96 % (N 8), -0.64 % (N 16). Bounds 2.5 %, 1 %. Order: 3.0x from N 8 to 16 (bound 2.5).
    _check("Scordelis-Lo", True, 0.025, 0.01, 8, 2.5)


def test_pinched_hemisphere_regular():
    # Observed -17.1 % (N 8), -3.4 % (N 16): membrane locking not yet gone at N 8 (h = 2 R / N
    # against a bending wavelength of about sqrt(R t) = 0.63). Bounds 20 %, 4 %.
    # Order: 5.0x from N 8 to 16 (bound 4).
    _check("pinched hemisphere", False, 0.20, 0.04, 8, 4.0)


def test_pinched_hemisphere_distorted():
    # Observed -61.8 % (N 8), -21.1 % (N 16): the distortion puts the largest cells (2/(N+1) of
    # the side instead of 1/N) at both load points, so N 16 resolves them like a regular N 8.5.
    # Bounds 65 %, 25 %: what the element does, not a target. Order: 2.9x from N 8 to 16 (bound 2.5).
    _check("pinched hemisphere", True, 0.65, 0.25, 8, 2.5)


def test_the_bubble_relieves_membrane_locking():
    # The plain P2 element (the default) on the pinched cylinder, N 8: observed -32.1 % against
    # +2.5 % with the bubble (13x smaller). Bound: at least 5x smaller, and plain P2 over 20 % stiff
    # (the locking the bubble is for; a test that it is still there to be relieved).
    plain = (
        obstacle_course("pinched cylinder", 8, False, bubble=False) / OBSTACLE_COURSE["pinched cylinder"] - 1
    )
    bubble = _errors("pinched cylinder", False)[8]
    assert plain < -0.2, f"plain P2 error {plain:+.2%}"
    assert abs(bubble) < abs(plain) / 5, f"with the bubble {bubble:+.2%}, plain P2 {plain:+.2%}"
