# SPDX-License-Identifier: GPL-3.0-or-later
"""The bound exchange (gipsy_liggghts.bound): one helper call per step, the same numbers as write/read.

Two engines of the same scene (grains on a moving shell, a moving rod, a floor) take the same
targets, one through ``write``/``advance``/``read``, the other through arrays bound once and
``advance_bound``. The helper does the same copies, sums and divisions as the separate calls, so
loads, works and particle states must agree bit for bit (tolerance 0).
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import PlaneWall
from tests.support.liggghts_specs import grain_pack, grains_spec, penalty, plate, rod, rod_line

ROD = rod_line(9, 0.02, z=0.004)


def _engine(out) -> LiggghtsEngine:
    spec = grains_spec(
        out,
        0.4,
        packs=[grain_pack(30, (-0.03, -0.03, 0.005), (0.03, 0.03, 0.05), seed=11, velocity=(0.2, 0.0, -2.0))],
        walls=[PlaneWall("floor", "z", -0.02, "grain")],
        shells=[plate("grain", 4, 0.04)],
        beams=[rod(ROD, "grain")],
        contacts=[penalty(("grain", "sheet"), 5e3, restitution=0.5)],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    return eng


def _targets(nodes: np.ndarray, k: int) -> tuple[np.ndarray, ...]:
    x = nodes.copy()
    x[:, 2] = -0.003 * np.sin(200.0 * (k + 1) * 1e-4)
    v = np.zeros_like(x)
    v[:, 2] = -0.003 * 200.0 * np.cos(200.0 * (k + 0.5) * 1e-4)
    xr = ROD.copy()
    xr[:, 2] += 0.002 * np.sin(300.0 * (k + 1) * 1e-4)
    vr = np.zeros_like(xr)
    vr[:, 2] = 0.002 * 300.0 * np.cos(300.0 * (k + 0.5) * 1e-4)
    wr = np.zeros_like(xr)
    wr[:, 1] = 5.0 * np.cos(300.0 * (k + 0.5) * 1e-4)
    return x, v, xr, vr, wr


@pytest.mark.engine
@pytest.mark.mpi
def test_bound_advance_is_bitwise_the_separate_calls(tmp_out):
    a, b = _engine(tmp_out / "a"), _engine(tmp_out / "b")
    try:
        nodes = np.array(a.spec.shells[0].nodes, dtype=float)
        n_s, n_r = len(nodes), ROD.shape[0]
        # the manager's arrays, bound once
        xs, vs, fs = np.zeros((n_s, 3)), np.zeros((n_s, 3)), np.zeros((n_s, 3))
        xr, vr, wr, fr, mr = (np.zeros((n_r, 3)) for _ in range(5))
        b.bind("sheet", xs, vs, None, fs, None)
        b.bind("rod", xr, vr, wr, fr, mr)
        write = np.ones(2, dtype=np.intc)
        seen = 0.0
        for k in range(40):
            x, v, x2, v2, w2 = _targets(nodes, k)
            a.write("sheet", "surface_position", x)
            a.write("sheet", "surface_velocity", v)
            moving_rod = k % 3 != 2  # on every third step the rod is not written (a sleeping structure)
            if moving_rod:
                a.write("rod", "surface_position", x2)
                a.write("rod", "surface_velocity", v2)
                a.write("rod", "surface_angular_velocity", w2)
            a.advance(1e-4)
            xs[...], vs[...] = x, v
            if moving_rod:
                xr[...], vr[...], wr[...] = x2, v2, w2
            write[1] = int(moving_rod)
            b.advance_bound(1e-4, write)
            for name, f_b, m_b in (("sheet", fs, None), ("rod", fr, mr)):
                f_a = a.read(name, "contact_force")
                assert f_a.tobytes() == f_b.tobytes(), (k, name)
                assert b.read(name, "contact_force").tobytes() == f_b.tobytes()
                if m_b is not None:
                    assert a.read(name, "contact_moment").tobytes() == m_b.tobytes(), (k, name)
                seen = max(seen, float(np.abs(f_b).max()))
        assert seen > 0.0  # the grains did load both surfaces
        assert a.time == b.time and a.steps == b.steps
        pa, pb = a.particles(), b.particles()
        assert pa.position.tobytes() == pb.position.tobytes()
        assert pa.velocity.tobytes() == pb.velocity.tobytes()
        ea, eb = a.energy(), b.energy()
        assert ea["work_sheet"] == eb["work_sheet"] and ea["work_rod"] == eb["work_rod"]
        t = b.coupling_timers()
        assert t["steps"] > 0.0 and t["surface_update"] > 0.0 and t["load_read"] > 0.0
        assert a.coupling_timers()["steps"] == 0.0  # no bound advance in engine a
    finally:
        a.finalize()
        b.finalize()


@pytest.mark.engine
def test_bound_target_outside_the_domain_is_refused_as_by_write(tmp_out):
    eng = _engine(tmp_out)
    try:
        nodes = np.array(eng.spec.shells[0].nodes, dtype=float)
        xs, vs, fs = nodes.copy(), np.zeros_like(nodes), np.zeros_like(nodes)
        xr, vr, wr, fr, mr = ROD.copy(), *(np.zeros_like(ROD) for _ in range(4))
        eng.bind("sheet", xs, vs, None, fs, None)
        with pytest.raises(ConfigError, match="before advance_bound"):  # every surface must be bound
            eng.advance_bound(1e-4, np.ones(1, dtype=np.intc))
        eng.bind("rod", xr, vr, wr, fr, mr)
        with pytest.raises(ConfigError, match="twice"):
            eng.bind("rod", xr, vr, wr, fr, mr)
        xr[3, 2] = 10.0  # far outside the box
        with pytest.raises(ConfigError, match=r"rod.surface_position: given point 3"):
            eng.advance_bound(1e-4, np.ones(2, dtype=np.intc))
        assert eng.steps == 0  # nothing ran
        xr[3, 2] = ROD[3, 2]
        vr[0, 0] = np.nan
        with pytest.raises(ConfigError, match="non-finite"):
            eng.advance_bound(1e-4, np.ones(2, dtype=np.intc))
        vr[0, 0] = 0.0
        eng.advance_bound(1e-4, np.ones(2, dtype=np.intc))
        assert eng.steps == round(1e-4 / eng.spec.dt)
        with pytest.raises(ConfigError, match=r"float64 \(9, 2\)"):
            eng.unbind()
            eng.bind("rod", np.zeros((9, 2)), vr, wr, fr, mr)
    finally:
        eng.finalize()
