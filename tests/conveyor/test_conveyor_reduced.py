# SPDX-License-Identifier: GPL-3.0-or-later
"""The conveyor belt case reduced (cases/conveyor_belt/case_reduced.yaml) through LIGGGHTS and dolfinx.

A belt 0.15 m long over three supports runs at 1 m/s under a feed of 0.2 kg/s (glass beads r 3 mm,
entering at belt speed); they ride to its head and fall into an outlet box. Checked, serially and on
2 ranks (marked mpi):

* the books balance by count at every frame: inserted - removed (outlet and boundary) = the beads in
  the domain, each of them on the belt or in flight between its head and the outlet (or just inside
  it, removed at the next step), none lost over its sides;
* before the first bead reaches the head the mass on the belt is the mass fed, which is feed x t to
  within one batch of the inlet (its schedule: the mass by t lies between rate x t less one sphere
  and rate x (t + period + dt), docs/scenes_and_results.md "Inlets and outlets");
* the belt carries them: the beads on it past the feed zone move at the belt speed (2 %, the case's
  tolerance: README.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.support.results import run_and_read

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "cases" / "conveyor_belt" / "case_reduced.yaml"


@pytest.fixture(scope="module")
def run(tmp_path_factory, comm):
    out = tmp_path_factory.mktemp("conveyor") if comm.rank == 0 else None
    out = Path(comm.bcast(str(out) if out else None, root=0))
    return run_and_read(SCENE, None, out, comm)


def _scene() -> dict:
    return yaml.safe_load(SCENE.read_text())


@pytest.mark.engine
@pytest.mark.mpi
def test_inserted_less_removed_is_on_the_belt_or_falling_off_its_head(run):
    sc = _scene()
    length = sc["structures"][0]["geometry"]["u"][0]
    outlet_x = sc["dem"]["outlets"][0]["box"][0][0]
    x = run["particles/position"]
    here = np.all(np.isfinite(x), axis=2)
    c_in = run["flows/inlets/count_total"][:, 0]
    c_out = run["flows/outlets/count_total"][:, 0]
    c_lost = run["flows/boundary/count_total"]
    print(f"inserted {c_in[-1]}, removed {c_out[-1]}, lost {c_lost[-1]}, here {here[-1].sum()}")
    assert c_out[-1] > 50, "the outlet removed the beads that rode the belt"
    assert np.array_equal(c_in - c_out - c_lost, here.sum(axis=1))
    assert c_lost[-1] == 0, "beads fell over the belt's sides or out of the domain"
    xs = np.where(here, x[..., 0], np.nan)
    on = here & (np.nan_to_num(xs, nan=np.inf) < length)
    flying = here & (np.nan_to_num(xs, nan=-np.inf) >= length)
    # a bead is removed at the start of the step after the one that took it into the outlet box, so
    # a frame may hold it up to one step's travel inside (1.5: the bead's speed is the belt's, 1 m/s)
    step = sc["time"]["dt"] * sc["structures"][0]["surface_velocity"][0]
    assert np.all(np.nan_to_num(xs, nan=0.0)[flying] < outlet_x + 1.5 * step)
    assert np.array_equal(on.sum(axis=1) + flying.sum(axis=1), here.sum(axis=1))


@pytest.mark.engine
@pytest.mark.mpi
def test_mass_on_the_belt_rises_as_feed_times_t_until_the_head(run):
    sc = _scene()
    inlet = sc["dem"]["inlets"][0]
    length = sc["structures"][0]["geometry"]["u"][0]
    rate, dt = inlet["mass_rate"], sc["time"]["dt"]
    rho = sc["dem"]["materials"]["bead"]["density"]
    m_one = rho * 4.0 / 3.0 * math.pi * inlet["radius"] ** 3
    box = np.array(inlet["region"]["box"])
    # the inlet's period: its box's length along the belt at the inlet's speed (+1e-9, flows.py)
    period = (box[1, 0] - box[0, 0]) / inlet["velocity"][0] * (1 + 1e-9)
    t, x, r = run["time"], run["particles/position"], run["particles/radius"]
    here = np.all(np.isfinite(x), axis=2)
    m = rho * 4.0 / 3.0 * math.pi * r**3
    on = here & (np.nan_to_num(x[..., 0], nan=np.inf) < length)
    mass_on = (on * m).sum(axis=1)
    m_in = run["flows/inlets/mass_total"][:, 0]
    # before any bead reaches the head (x = L) every bead fed is on the belt
    reached = np.nan_to_num(x[..., 0], nan=-np.inf).max(axis=1) >= length
    before = ~np.maximum.accumulate(reached)
    assert t[before][-1] > 0.09, f"a bead reached the head already at {t[before][-1]:.3g} s"
    # mass sums of ~100 beads of 0.28 g: round-off 1e-16 relative each
    assert np.abs(mass_on[before] - m_in[before]).max() <= 1e-12 * m_in[-1]
    lo = rate * t[before] - m_one * (1 + 1e-9)
    hi = rate * (t[before] + period + dt) + 1e-12
    print("feed x t:", np.c_[t[before], mass_on[before], rate * t[before]][::5])
    assert np.all(mass_on[before] >= lo) and np.all(mass_on[before] <= hi)
    assert mass_on[before][-1] > 0.5 * rate * t[before][-1]  # not vacuous: the belt filled


@pytest.mark.engine
@pytest.mark.mpi
def test_the_beads_ride_at_the_belt_speed(run):
    sc = _scene()
    length = sc["structures"][0]["geometry"]["u"][0]
    speed = sc["structures"][0]["surface_velocity"][0]
    x, v, t = run["particles/position"], run["particles/velocity"], run["time"]
    xs = np.nan_to_num(x[..., 0], nan=-1.0)
    # past the feed zone (x > 0.06 m), before the head, once the beads fed at t = 0 are there
    ride = (xs > 0.06) & (xs < length - 0.01) & (t[:, None] > 0.05)
    vx = v[..., 0][ride]
    print(
        f"{vx.size} bead-frames, mean vx {vx.mean():.5f} m/s (belt {speed}), 1-99 %: "
        f"{np.percentile(vx, 1):.4f} .. {np.percentile(vx, 99):.4f}"
    )
    assert vx.size > 500
    assert abs(vx.mean() / speed - 1) < 0.02
