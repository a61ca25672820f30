# SPDX-License-Identifier: GPL-3.0-or-later
"""Large-rotation statics of the Simo-Reissner beam against closed forms and Mattiasson (1981).

References:
- End moment M on a cantilever: the axis bends into a circular arc of radius EI/M; at
  M = 2 pi EI/L it closes into a full circle and the tip returns to the root (the elastica).
- Tip load P, k = P L^2/EI: Mattiasson, Int. J. Numer. Meth. Eng. 17 (1981) 145-153, table of the
  elliptic-integral solution: k = 1: u/L 0.05643, v/L 0.30172, tip angle 0.46135 rad;
  k = 2: 0.16064, 0.49346, 0.78175.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from beam_cases import EI, LENGTH

pytestmark = [pytest.mark.engine]


def _run(spec, steps):
    from gipsy_dolfinx.beam_model import BeamModel

    beam = BeamModel(spec)
    beam.set_dt(1.0 / steps)
    beam.initialize()
    for _ in range(steps):
        beam.step()
    return beam


@pytest.mark.parametrize("nodes,count,turns", [(3, 10, 1.0), (2, 20, 1.0), (3, 10, 1.5)])
def test_end_moment_rolls_the_cantilever_into_circles(cantilever, nodes, count, turns):
    """M = 2 pi k EI/L: k = 1 closes a full circle (tip at the root), k = 1.5 passes 2 pi (tip at 2R)."""
    from gipsy_dolfinx.beam_spec import LoadSpec

    phi = 2 * math.pi * turns
    M = phi * EI / LENGTH
    spec = cantilever(count=count, nodes=nodes, loads=[LoadSpec(at="end", moment=(0, 0, M), ramp=1.0)])
    beam = _run(spec, steps=int(10 * turns))  # at most 0.2 pi of rotation increment at the tip per step
    R = LENGTH / phi
    exact = np.array([R * math.sin(phi), R * (1 - math.cos(phi)), 0.0])
    tip = beam.node_positions()[-1]
    err = np.linalg.norm(tip - exact) / LENGTH
    # the tolerance: 0.5 % of L (observed: round-off for 3-node, ~1e-3 % for 2-node)
    assert err < 5e-3, f"tip {tip}, expected {exact}: error {err:.2e} L"
    # the tip's total rotation is phi about z: the rotation matrix is a rotation by phi mod 2 pi
    Q = beam.node_rotations()[-1]
    expected_Q = np.array([[math.cos(phi), -math.sin(phi), 0], [math.sin(phi), math.cos(phi), 0], [0, 0, 1]])
    assert np.abs(Q - expected_Q).max() < 1e-3, f"tip rotation {Q}"
    # any axis point: on the circle, turned by phi s / L. Between nodes the interpolated position
    # deviates from the arc by at most the sagitta h^2 / (8 R) (2-node; far less for 3-node); the
    # interpolated rotation about a fixed axis is exact
    s = np.array([0.13, 0.5, 0.77]) * LENGTH
    pts = beam.points(s)
    a = phi * s / LENGTH
    on_circle = np.stack([R * np.sin(a), R * (1 - np.cos(a)), 0 * a], axis=1)
    h = LENGTH / count
    assert np.abs(beam.positions_at(pts) - on_circle).max() < h**2 / (8 * R)
    Qs = beam.rotations_at(pts)
    assert np.abs(Qs[:, 0, 0] - np.cos(a)).max() < 1e-6 and np.abs(Qs[:, 1, 0] - np.sin(a)).max() < 1e-6


def test_roll_up_is_objective_on_a_skew_axis(cantilever):
    """The same full roll-up with the beam along (1,1,1)/sqrt 3 and the moment about a normal."""
    from gipsy_dolfinx.beam_spec import GeometrySpec, LoadSpec

    d = np.ones(3) / math.sqrt(3)
    n = np.array([1.0, -1.0, 0.0]) / math.sqrt(2)
    M = math.pi * EI / LENGTH  # a half circle: tip at 2R along n x d from the root
    geo = GeometrySpec(start=(0.0, 0.0, 0.0), end=tuple(LENGTH * d))
    spec = cantilever(
        count=10, nodes=3, geometry=geo, loads=[LoadSpec(at="end", moment=tuple(M * n), ramp=1.0)]
    )
    beam = _run(spec, steps=5)
    R = LENGTH / math.pi
    exact = 2 * R * np.cross(n, d)
    tip = beam.node_positions()[-1]
    err = np.linalg.norm(tip - exact) / LENGTH
    assert err < 5e-3, f"tip {tip}, expected {exact}: error {err:.2e} L"


@pytest.mark.parametrize("nodes,count", [(3, 10), (2, 20)])
@pytest.mark.parametrize("k,ref", [(1.0, (0.05643, 0.30172, 0.46135)), (2.0, (0.16064, 0.49346, 0.78175))])
def test_tip_load_matches_mattiasson(cantilever, nodes, count, k, ref):
    from gipsy_dolfinx.beam_spec import LoadSpec

    P = k * EI / LENGTH**2
    spec = cantilever(count=count, nodes=nodes, loads=[LoadSpec(at="end", force=(0, -P, 0), ramp=1.0)])
    beam = _run(spec, steps=4)
    tip = beam.node_positions()[-1]
    Q = beam.node_rotations()[-1]
    got = ((LENGTH - tip[0]) / LENGTH, -tip[1] / LENGTH, -math.atan2(Q[1, 0], Q[0, 0]))
    for name, g, r in zip(("u/L", "v/L", "tip angle"), got, ref, strict=True):
        # the tolerance, 0.5 %; the 5-digit references carry ~1e-4 relative themselves
        assert abs(g - r) < 5e-3 * r, f"k={k}, {nodes}-node: {name} = {g:.5f}, Mattiasson {r}"
