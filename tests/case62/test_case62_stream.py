# SPDX-License-Identifier: GPL-3.0-or-later
"""Case 6.2 with a stream, shortened: the load on the chute against the weight of the grains on it.

``cases/grains_on_shell/case_stream.yaml`` (the reduced chute inclined 15 degrees by gravity, an
inlet feeding 4 g/s) run here on every rank of the world communicator (marked mpi: 1 and 2
ranks), with the inlet moved to x = 0.13 m so that the grains roll 20 mm to the free end and
the stream is steady after about 0.08 s, to 0.15 s. The balance is
``cases/grains_on_shell/stream_balance.py`` (its docstring has the equations):

- (1)/(2) exactly, frame to frame, before any grain has left the chute: the impulse the chute
  receives is the weight of the grains on it less their momentum change, to round-off;
- once grains leave, (2) over the steady window to the contacts between grains inside the
  counting box and grains that just left it;
- the steady normal load exceeds the normal weight of the grains on the chute by the stream's
  impact, bounded by the fastest landing the inlet allows; the downhill load (the grains' friction
  on the chute) is positive and within Coulomb's bound, friction x normal load.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from gipsy_cosim import api

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "grains_on_shell" / "case_stream.yaml"
SETTINGS = ["time.end=0.15", "dem.inlets.0.region.rectangle.center=[0.13, 0.0, 0.0057]"]
DENSITY, LENGTH, RADIUS, HALF_T = 2000.0, 0.15, 1.0e-3, 0.5e-3
BOX = ((0.1, -0.05, -0.003), (LENGTH + 0.004, 0.05, 0.05))  # the grains that can touch the chute
WINDOW = (0.08, 0.15)  # steady: the first grains leave at about 0.05 s, the hold-up is level by 0.08 s
FRICTION = 0.3  # grain-chute (case_stream.yaml)
TOP_CELL = 0.0022 + 1.5 * 0.0026  # the inlet's upper row of cells: 6.1 mm above the lowest line (+- 0.3 mm)

pytestmark = [pytest.mark.engine, pytest.mark.mpi]


def _balance_module():
    """``cases/grains_on_shell/stream_balance.py`` (the cases are not a package)."""
    name = "grains_on_shell_stream_balance"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            name, ROOT / "cases" / "grains_on_shell" / "stream_balance.py"
        )
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod  # before running it: its dataclasses look their module up
        spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return sys.modules[name]


@pytest.fixture(scope="module")
def stream(tmp_path_factory):
    from mpi4py import MPI

    world = MPI.COMM_WORLD
    name = world.bcast(str(tmp_path_factory.mktemp("stream")) if world.rank == 0 else None, root=0)
    out = Path(name)
    with api.simulate(CASE, SETTINGS, out, comm=world) as sim:
        sim.run()
    world.Barrier()
    sb = _balance_module()
    b = world.bcast(sb.balance(out, DENSITY, BOX) if world.rank == 0 else None, root=0)
    return sb, b


def test_the_balance_is_exact_before_grains_leave(stream):
    sb, b = stream
    gone = b.last[(b.last >= 0) & (b.last < len(b.t) - 1)]
    assert gone.size > 20, "grains must leave over the free end in the window"
    before = np.arange(len(b.t)) < gone.min()
    wn = np.linalg.norm(b.weight_on, axis=1)
    busy = before & (b.n_on > 0)
    assert busy.sum() > 20
    rel = np.linalg.norm(b.residual[busy], axis=1) / wn[busy]
    # (1) holds per interval in the DEM (impulse-averaged loads, velocity Verlet), summed in double
    # precision: round-off only (observed ~1e-15); a load missed or counted twice, or an inserted
    # grain given another momentum than the inlet's, would be O(1)
    assert rel.max() < 1e-9, rel.max()


def test_the_steady_load_is_the_weight_on_the_chute(stream):
    sb, b = stream
    w = sb.window(b, *WINDOW, blocks=6)
    g = b.gravity
    theta = math.atan2(g[0], -g[2])
    assert abs(math.degrees(theta) - 15.0) < 1e-3
    # (2) over the window: its only error is the grains just gone over the free end still touching
    # the ones behind them (observed 1e-3 of W here, 3e-5 over the full case's 0.5 s window): 1 % bounds it
    gap = np.linalg.norm(w.load - w.weight_on + w.momentum_rate) / np.linalg.norm(w.weight_on)
    assert gap < 1e-2, gap
    # normal: load = weight + the stream's impact mdot v_land,n (the leavers roll off along the
    # chute) +- the window's noise. No grain lands faster than falling from the inlet's top row onto
    # the chute's face (a centre r + t/2 above the lowest line): the impact's bound
    mdot = w.mass_rate
    v_max = math.sqrt(2.0 * -g[2] * (TOP_CELL + 0.0003 - RADIUS - HALF_T))
    fn, wn, sem = -w.load[2], -w.weight_on[2], math.hypot(w.load_sem[2], w.weight_sem[2])
    assert wn > 20 * 8.38e-6 * 9.81 * 0.9, wn  # a stream of at least 20 grains is on the chute
    assert fn - wn > -3 * sem, (fn, wn, sem)
    assert fn - wn < mdot * v_max + 3 * sem, (fn - wn, mdot * v_max, sem)
    # downhill: the grains' friction drags the chute downhill (F_x > 0, beyond the noise), at most
    # Coulomb's friction x the normal load (per contact |f_t| <= mu f_n; the grains touch the trough
    # within 14 degrees of its lowest line, so the contact normals are within 3 % of z; observed
    # F_x / F_n 0.2 here, 0.135 in the full case)
    fx = w.load[0]
    assert 3 * w.load_sem[0] < fx < FRICTION * fn, (fx, w.load_sem[0], fn)
    assert w.leavings_tip >= 0.8 * w.leavings, (w.leavings_tip, w.leavings)  # most leave over the end
