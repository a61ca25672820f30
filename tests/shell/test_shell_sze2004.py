# SPDX-License-Identifier: GPL-3.0-or-later
"""Geometrically nonlinear shell paths against Sze, Liu & Lo (2004) (real dolfinx, scene files).

The scenes are benchmarks/sze2004/*.yaml, run as ``gipsy run`` runs them (``gc.simulate``);
the reference paths and their sources are in tests/shell/_sze2004.py. The paper's meshes are
N x N four-node S4R quadrilaterals; the shell here has six-node triangles (P2 + cubic bubble,
PSRI), so "the paper's mesh" is taken as the same grid of nodes: N/2 x N/2 squares, each two
six-node triangles, have the (N+1) x (N+1) nodes of the paper's N x N quadrilaterals.

The tolerance is the issue's 2 %: the reference is itself a discrete S4R solution (Sze et al.
give it to 3-4 digits, a mesh whose own discretisation error is of the order of a per cent) and
no closer agreement can be claimed against it; the measured errors are stated at each assertion.
The roof's loads are compared at the reference's deflections, as a fraction of the reference's
limit load (the table's loads pass through zero for the thinner roof, so a per-point relative
error would be meaningless there); the limit points relative to themselves.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from . import _sze2004 as ref

pytestmark = pytest.mark.engine


def test_hinged_roof_snap_through_follows_table_9a(tmp_path: Path):
    # t 12.7, 8 x 8 (the nodes of the paper's 16 x 16 S4R), 36 arc-length steps (with the 4 x 4 run below
    # about 15 s of CPU)
    w, p = ref.roof_path(tmp_path / "n8")
    with h5py.File(tmp_path / "n8" / "results.h5", "r") as f:  # the path is in the results, lambda = 0 first
        np.testing.assert_array_equal(f["structures/roof/load_factor"][:], p)
    errors = ref.load_errors(w, p, ref.ROOF_12_7, ref.ROOF_12_7[:, 0].max())
    top, bottom = ref.roof_limits(w, p)
    top_ref, bottom_ref = ref.roof_limits(ref.ROOF_12_7[:, 1], ref.ROOF_12_7[:, 0])
    print(f"roof 12.7: loads off by at most {100 * abs(errors).max():.2f} % of the limit load; "
          f"limits {top:.4f} ({top_ref:.4f}), {bottom:.4f} ({bottom_ref:.4f})")
    # the whole table is passed: the snap-through and the rise after it, W_C to 29.37
    assert len(errors) == len(ref.ROOF_12_7)
    # every tabulated point: measured at most 0.43 % of the limit load (the path lies a little
    # below the S4R one before the limit point, on it after); 2 % (module docstring)
    assert np.all(np.abs(errors) <= 0.02), np.round(100 * errors, 2)
    # the limit loads (each a parabola through the extreme path point and its neighbours, for
    # both paths alike): upper measured -0.46 % (-0.24 % against the table's largest point,
    # 0.7421 P_max = 2226.3, the value quoted for this roof); lower -1.6 %, the same on 16 x 16
    # (-1.8 %): the difference of the converged models, not of the mesh
    assert top == pytest.approx(top_ref, rel=0.02)
    assert bottom == pytest.approx(bottom_ref, rel=0.02)
    # refinement (the error at the limit points on two meshes): on 4 x 4 the limit loads are
    # -0.49 % and -1.02 % off, so the mesh changes them by 0.03 % and 0.6 % from 4 to 8 (and by
    # 0.02 % and 0.14 % from 8 to 16, benchmarks/sze2004_paths.py): at the paper's mesh the path
    # is converged, and what remains is the difference between this shell and S4R 16 x 16.
    # Asserted: 4 x 4 within the same 2 %, and within 0.2 % / 1 % of the 8 x 8 limit loads.
    w4, p4 = ref.roof_path(tmp_path / "n4", {"structures.roof.geometry.divisions": [4, 4]})
    top4, bottom4 = ref.roof_limits(w4, p4)
    print(f"roof 12.7, 4 x 4: limits {top4:.4f}, {bottom4:.4f}")
    assert top4 == pytest.approx(top_ref, rel=0.02) and bottom4 == pytest.approx(bottom_ref, rel=0.02)
    assert top4 == pytest.approx(top, rel=2e-3) and bottom4 == pytest.approx(bottom, rel=1e-2)


@pytest.mark.slow
def test_thinner_hinged_roof_snaps_back_as_table_9d(tmp_path: Path):
    w, p = ref.roof_path(tmp_path, ref.THIN_ROOF, stop_w=38.5)
    tab = ref.ROOF_6_35
    got, want = ref.roof_thin_points(w, p), ref.roof_thin_points(tab[:, 1], tab[:, 0])
    # every tabulated point's distance from the path, W in the table's largest (38.45), P in the
    # upper limit load (0.1956): the path turns in W and P, so neither is interpolated in the other
    dist = ref.path_distances(w, p, tab, tab[:, 1].max(), want["upper limit P/P_max"])
    print(f"roof 6.35, {len(w) - 1} arc steps: path within {100 * dist.max():.2f} %; "
          + ", ".join(f"{k} {got[k]:.4f} ({want[k]:.4f})" for k in want))
    # the snap-through, the snap-back and the rise after it: all of Table 9d is passed
    assert w[-1] > tab[-1, 1]
    # 2 % (module docstring); measured (46 arc steps): at most 0.61 %
    assert np.all(dist <= 0.02), np.round(100 * dist, 2)
    # the four turning points, each within 2 %; measured -0.36 % (upper limit load), +0.03 % and
    # +0.33 % (W where W turns back and forward), -0.7 % (lower limit load)
    for k in want:
        assert got[k] == pytest.approx(want[k], rel=0.02), k


#: the semi-cylinder: the scene's 20 x 20 (the nodes of the paper's 40 x 40 S4R) in ten load
#: steps of 0.1 P_max (cut into sub-steps where Newton needs it), checked at the ten tabulated
#: loads they end on. Fewer steps cost more, not less (four steps of P_max / 4 had done one after
#: 7 minutes: each failed Newton attempt takes its 30 iterations before the cut); 10 x 10, four
#: times cheaper, is 7.1 % and 3.8 % off at 0.05 and 0.1 P_max (the small-deflection start, where
#: W is the local bending under the point load; 16 x 16: -2.5 %, -1.3 %; benchmarks/sze2004_paths.py).
SEMI_STEPS = {"time.dt": 0.1}


@pytest.mark.slow
def test_pinched_semicylinder_follows_the_reference_path(tmp_path: Path):
    p, w = ref.semi_path(tmp_path, SEMI_STEPS)
    errors = ref.stepped_errors(p, w, ref.SEMI_PATH)
    print("semi-cylinder: W / W_ref - 1 at P / P_max = 0.1 ... 1: "
          + ", ".join(f"{100 * e:+.2f} %" for e in errors))
    assert len(errors) == 10
    # 2 % (module docstring). Measured: -0.65, +0.40, +1.82, +0.71, +0.42, +0.35, +0.35, +0.35,
    # +0.34, +0.30 % (W at P_max 1.7202 against 1.7151); the largest at 0.3 P_max, where W grows
    # fastest (4.6 W per P_max: 1.8 % of W there is a shift of the path by 0.3 % of P_max). The
    # shell is a little softer than S4R under the point load (as on the linear pinched cylinder,
    # tests/shell/README.md).
    assert np.all(np.abs(errors) <= 0.02), np.round(100 * errors, 2)
