# SPDX-License-Identifier: GPL-3.0-or-later
"""Heavy particles on light structures: iterated coupling (IQN-ILS) against closed forms.

A tungsten ball of 3.77 kg is released at rest on the tip of a steel cantilever of 0.123 kg (mass
ratio 30.6; tests/coupling/scenes/heavy_on_cantilever.yaml). The plain staggering is unstable there
at any step (the load answers the last step's acceleration; see gipsy_cosim/coupling.py). With
the beam's mass negligible the ball and the rod are a mass on a spring released from the unloaded
position: the tip swings between 0 and twice the static deflection ``P L^3 / (3 EI) + P L / (k G A)``
(P = m g, Timoshenko, Cowper's k), with the period ``2 pi sqrt((m + 33/140 m_rod) / (3 EI / L^3))``.

A tungsten ball of 2.18 kg thrown at 1 m/s at a clamped steel plate of 0.312 kg, 1 mm thick (a
rockfall on a light panel; tests/coupling/scenes/heavy_on_plate.yaml): the system is conservative,
so once the ball has left, the energy audit must close.
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from gipsy_cosim.cli import main as gipsy

pytestmark = pytest.mark.engine

SCENE = Path(__file__).parent / "scenes" / "heavy_on_cantilever.yaml"
PLATE = Path(__file__).parent / "scenes" / "heavy_on_plate.yaml"
L, R_ROD, E, NU, RHO_ROD = 0.2, 0.005, 2.1e11, 0.3, 7850.0
M_BALL = 19300.0 * 4.0 / 3.0 * math.pi * 0.036**3
EI = E * math.pi * R_ROD**4 / 4.0
KGA = 6 * (1 + NU) / (7 + 6 * NU) * E / (2 * (1 + NU)) * math.pi * R_ROD**2


def test_heavy_ball_on_light_cantilever_tip(tmp_out):
    out = tmp_out / "heavy"
    assert gipsy(["run", str(SCENE), "--out", str(out), "--set", "output.every=2e-4"]) == 0
    with h5py.File(out / "results.h5", "r") as f:
        t = f["time"][()]
        tip = f["structures/rod/displacement"][:, -1, 2]
        attrs = dict(f.attrs)
    m_rod = RHO_ROD * math.pi * R_ROD**2 * L
    assert 29.0 < M_BALL / m_rod < 32.0
    static = M_BALL * 9.81 * L**3 / (3 * EI) + M_BALL * 9.81 * L / KGA  # 0.96 mm
    period = 2 * math.pi * math.sqrt((M_BALL + 33 / 140 * m_rod) / (3 * EI / L**3))  # 62.3 ms
    assert attrs["unconverged_steps"] == 0
    # IQN-ILS converges in a few iterations per step (observed 3.1 on average, 4 history resets:
    # the first contact and the switches of the contact set at the tip)
    steps = round(t[-1] / 1e-4)  # coupling steps (frames are every second step)
    assert attrs["iterations_total"] / steps < 6.0, attrs["iterations_total"] / steps
    lowest = int(np.argmin(tip))
    back = t > 0.75 * period  # the swing back up, after the lowest point
    # The mid-point of the swing is the static deflection: within 1 % (observed 4e-5; the rod's
    # own modes, excited by the sudden load, and the frames every 2 steps sampling the extremes).
    mid = 0.5 * (tip[lowest] + tip[back].max())
    assert abs(-mid / static - 1.0) < 0.01, (mid, static)
    # the lowest point comes at half the period: within 2 % (frames every 0.2 ms = 0.3 %)
    assert abs(t[lowest] / (0.5 * period) - 1.0) < 0.02, (t[lowest], period)
    # and the ball is back up at the full period, where the tip is unloaded again (within 2 % of
    # the swing's amplitude)
    assert abs(tip[back].max()) < 0.02 * 2 * static, tip[back].max()


def test_heavy_ball_thrown_at_a_light_clamped_plate(tmp_out):
    out = tmp_out / "plate"
    assert gipsy(["run", str(PLATE), "--out", str(out)]) == 0
    with h5py.File(out / "results.h5", "r") as f:
        e = {k: f[f"energy/{k}"][()] for k in f["energy"]}
        vz = f["particles/velocity"][:, 0, 2]
        force = f["structures/plate/contact_force"][()]
        attrs = dict(f.attrs)
    e0 = 0.5 * 19300.0 * 4.0 / 3.0 * math.pi * 0.03**3  # 1.09 J
    assert attrs["unconverged_steps"] == 0
    assert attrs["iterations_total"] / 300 < 6.0  # observed 3.0 per step, 7 history drops
    assert vz[-1] > 0.9  # it bounced off (observed 0.999 m/s)
    after = np.arange(len(vz)) > np.flatnonzero(np.abs(force).sum(axis=1) > 0).max()
    assert after.sum() >= 5
    # The structure's and the DEM's books of the interface work agree (observed to 1e-6 of E0):
    # the plate takes the DEM's step-mean load as its step's mean, the DEM moves the plate at
    # its chord velocity.
    gap = np.abs(e["interface_work"] - e["interface_work_dem"])
    assert np.max(gap[after]) < 1e-3 * e0, np.max(gap) / e0
    # After the contact the audit closes to 3 % of the energy (observed 1.2 % at dt = 1e-4 s,
    # 2.1 % at 5e-5 s). What remains is on the DEM side: the ball lost less than the work the DEM
    # books on the plate, and it does not shrink with the step. A suspect, not yet shown: LIGGGHTS'
    # contact of a ball larger than the triangles with a plate that folds under it.
    assert np.max(np.abs(e["injected"][after])) < 0.03 * e0, e["injected"][after] / e0
