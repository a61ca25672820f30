# SPDX-License-Identifier: GPL-3.0-or-later
"""Edge/corner activity of a moving shell mesh, refreshed only when the shape may change it.

The helper applies LIGGGHTS' rule (an edge between two triangles whose normals are within
acos(curvature) = 0.256 degrees is inactive) only when the largest rotation of a normal or of an
edge direction since the last refresh could bring a dihedral or a pair of edge directions across
that threshold (``adapters/liggghts/helper/activity.cpp``). The reference is the rule applied at
every update (``activity_always``), the helper's behaviour before: the same shapes must give the
same activity, bit for bit, after every advance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import LiggghtsSpec, Particle, ShellSurface
from tests.support.liggghts_specs import box, steel

from .test_shell_plate import plate

H = 1e-4  # coupling interval: 10 DEM steps of 1e-5 s, nodes interpolated over them
MILD, RAMP = 10, 40  # advances of the 1 um bend and of each ramp
SHEAR = 4e-3  # the chevron's final slope: its boundary lines bend by 2 atan(0.004) = 0.46 degrees
DIMPLE = 2e-4  # the dimple's final depth [m]: 44 of the 176 inner edges past 0.256 degrees


def shapes(nodes: np.ndarray) -> list[np.ndarray]:
    """A 1 um bend (no activity can change); an in-plane chevron y -= s |x| (a shear of unit
    determinant: no normal turns, so only the corner test can see it) whose boundary lines bend at
    x = 0 past the threshold; then, flat again, a dimple of radius 20 mm inside the plate deepening
    to 0.2 mm, whose edges cross the threshold one after another (the dihedral test)."""
    out = []
    r = np.hypot(nodes[:, 0], nodes[:, 1])
    bump = np.clip(1 - (r / 0.02) ** 2, 0, None) ** 2
    for k in range(MILD):
        x = nodes.copy()
        x[:, 2] = -1e-6 * math.sin(math.pi * (k + 1) / MILD) * (1 - (nodes[:, 0] / 0.03) ** 2)
        out.append(x)
    for k in range(RAMP):
        x = nodes.copy()
        x[:, 1] -= SHEAR * (k + 1) / RAMP * np.abs(nodes[:, 0])
        out.append(x)
    for k in range(RAMP):
        x = nodes.copy()
        x[:, 2] = -DIMPLE * (k + 1) / RAMP * bump
        out.append(x)
    return out


def run(tmp_out, always: bool) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """Edge and corner activity and the refresh count after each advance."""
    nodes, tris = plate(4, 0.03)
    spec = LiggghtsSpec(
        domain=box(),
        dt=1e-5,
        output_dir=tmp_out / ("always" if always else "test"),
        materials={"s": steel()},
        particles=[Particle("s", 0.005, (0.0, 0.0, 0.02))],
        shells=[ShellSurface("sheet", nodes, tris, "s")],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    eng.lmp.activity_always(always)
    index = eng.surfaces["sheet"].index
    out = []
    for x in shapes(nodes):
        eng.write("sheet", "surface_position", x)
        eng.advance(H)
        edge, corner, refreshes, _, _ = eng.lmp.shell_activity(index, len(tris))
        out.append((edge, corner, refreshes))
    eng.finalize()
    return out


@pytest.mark.engine
@pytest.mark.mpi
def test_activity_refreshed_only_when_it_may_change_and_equal_to_every_step(tmp_out):
    ref = run(tmp_out, always=True)
    got = run(tmp_out, always=False)
    steps = np.diff([r[2] for r in ref])
    assert np.all(steps == 10), f"the reference refreshed {steps} times per advance, expected 10"
    for k, ((e0, c0, _), (e1, c1, _)) in enumerate(zip(ref, got, strict=True)):
        assert np.array_equal(e0, e1) and np.array_equal(c0, c1), (
            f"advance {k}: activity differs from a refresh at every step in "
            f"{np.count_nonzero(e0 != e1)} edges, {np.count_nonzero(c0 != c1)} corners"
        )
    # the 1 um bend: only the first update refreshes (the test's margins hold)
    assert got[MILD - 1][2] == 1, f"{got[MILD - 1][2]} refreshes during the 1 um bend, expected 1"
    # the chevron turns corners active, the dimple edges, one after another: the test must have
    # fired for each, and not at every update
    edges = [np.count_nonzero(r[0]) for r in ref]
    corners = [np.count_nonzero(r[1]) for r in ref]
    chevron, dimple = slice(MILD, MILD + RAMP), slice(MILD + RAMP, None)
    assert corners[MILD - 1] != corners[MILD + RAMP - 1], f"corners active over the chevron: {corners}"
    assert len(set(edges[dimple])) > 3, f"edges active over the dimple: {edges}"
    n = [got[s.stop - 1 if s.stop else -1][2] - got[s.start - 1][2] for s in (chevron, dimple)]
    assert all(0 < k < 10 * RAMP for k in n), f"refreshes over the chevron and the dimple: {n} of {10 * RAMP}"
