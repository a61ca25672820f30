# SPDX-License-Identifier: GPL-3.0-or-later
"""The relaxation objects of gipsy_cosim.acceleration against factors derived by hand."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim.acceleration import AitkenRelaxation, ConstantRelaxation, Relaxation, make_relaxation


def _factors(relax: Relaxation, residuals: list[list[float]]) -> list[float]:
    x = np.zeros(2)
    out = []
    for r in residuals:
        r = np.array(r, dtype=float)
        x_new = relax.next_input(x, r)
        np.testing.assert_array_equal(x_new, x + relax.factor * r)  # x + w r, nothing else
        out.append(relax.factor)
        x = x_new
    return out


def test_aitken_follows_the_hand_derived_sequence():
    # w0 = 0.5 (the initial factor); then w_k = -w_k-1 (r_k-1 . dr) / |dr|^2, dr = r_k - r_k-1:
    #   r1 = (0.25, 0): dr = (-0.75, 0), r0.dr = -0.75, |dr|^2 = 0.5625 -> w1 = 0.5 * 0.75 / 0.5625 = 2/3
    #   r2 = (0.05, 0): dr = (-0.2, 0),  r1.dr = -0.05, |dr|^2 = 0.04   -> w2 = (2/3) * 0.05 / 0.04 = 5/6
    #   r3 = (-0.2, 0): dr = (-0.25, 0), r2.dr = -0.0125, |dr|^2 = 0.0625 -> w3 = (5/6) * 0.2 = 1/6
    w = _factors(AitkenRelaxation(0.5, 1.0), [[1.0, 0.0], [0.25, 0.0], [0.05, 0.0], [-0.2, 0.0]])
    np.testing.assert_allclose(w, [0.5, 2 / 3, 5 / 6, 1 / 6], rtol=1e-14)


def test_aitken_clips_at_max_factor_both_ways_and_keeps_the_factor_on_an_unchanged_residual():
    # r1 = (0.9, 0): dr = -0.1, r0.dr = -0.1, |dr|^2 = 0.01 -> -0.5 (-0.1) / 0.01 = 5, clipped to 1
    # r2 = r1: |dr| = 0 -> the last factor, 1
    # r3 = (1, 0): dr = 0.1, r2.dr = 0.09 -> -1 * 0.09 / 0.01 = -9, clipped to -1
    w = _factors(AitkenRelaxation(0.5, 1.0), [[1.0, 0.0], [0.9, 0.0], [0.9, 0.0], [1.0, 0.0]])
    assert w == [0.5, 1.0, 1.0, -1.0]


def test_aitken_starts_each_step_from_the_initial_factor():
    a = AitkenRelaxation(0.3, 2.0)
    _factors(a, [[1.0, 0.0], [0.25, 0.0]])
    assert a.factor != 0.3
    a.start()
    assert _factors(a, [[4.0, 1.0]]) == [0.3]  # no memory of the previous step's residuals


def test_constant_and_none():
    assert _factors(ConstantRelaxation(0.2), [[1.0, 2.0], [3.0, 4.0]]) == [0.2, 0.2]
    assert _factors(Relaxation(), [[1.0, 2.0], [3.0, 4.0]]) == [1.0, 1.0]
    assert isinstance(make_relaxation("aitken", 0.5, 1.0), AitkenRelaxation)
    with pytest.raises(ValueError, match="expected none, constant, aitken or iqn-ils"):
        make_relaxation("iqn", 0.5, 1.0)
