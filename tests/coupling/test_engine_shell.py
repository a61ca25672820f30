# SPDX-License-Identifier: GPL-3.0-or-later
"""A sphere dropped on a cantilever plate: LIGGGHTS + the dolfinx shell, coupled (real engines)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENE = Path(__file__).parent / "scenes" / "drop_on_plate.yaml"
M = 7800.0 * 4 / 3 * np.pi * 0.005**3
E0 = 0.5 * M * 1.0**2

pytestmark = pytest.mark.engine


def _run(out: Path, *sets: str) -> h5py.File:
    args = [sys.executable, "-m", "gipsy_cosim.cli", "run", str(SCENE), "--out", str(out), "--quiet"]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return h5py.File(out / "results.h5", "r")


def test_sphere_on_plate_energy_and_rebound(tmp_path):
    with _run(tmp_path / "explicit") as f:
        e = {k: f[f"energy/{k}"][:] for k in f["energy"]}
        vz = f["particles/velocity"][:, 0, 2]
        fz = f["structures/plate/contact_force"][:, 2]
        solves = f.attrs["structure_solves"]
    assert fz.min() < -10.0 and vz[-1] > 0.5  # it hit the plate and came back up
    # Structure side of the audit: the linear shell's kinetic + strain energy is the interface
    # work it received (average-acceleration Newmark conserves energy exactly for linear models).
    assert np.max(np.abs(e["kinetic_structures"] + e["strain"] - e["interface_work"])) < 1e-6 * E0
    # The whole audit: what the staggering injected, first order in H (observed 0.67 % of E0 at
    # H = 1e-5 s, omega_contact H = 0.05; 0.31 % at H = 5e-6 s).
    assert 0 < e["injected"][-1] < 0.02 * E0, e["injected"][-1] / E0
    assert e["kinetic_structures"][-1] > 0.2 * E0  # the plate took a good part of the energy
    # The plate sleeps until the sphere comes near (it starts 0.5 mm above its top face, at 1 m/s).
    assert 100 < json.loads(solves)["plate"] < 300


def test_sphere_on_plate_iterated_agrees(tmp_path):
    with _run(tmp_path / "explicit") as f:
        v1 = f["particles/velocity"][-1, 0, 2]
        e1 = f["energy/injected"][-1]
    with _run(tmp_path / "iterated", "coupling.iterations=10", "coupling.tolerance=1e-8") as f:
        v2 = f["particles/velocity"][-1, 0, 2]
        e2 = f["energy/injected"][-1]
        assert f.attrs["unconverged_steps"] == 0 and f.attrs["iterations_total"] > 300
    # The explicit staggering's one-step lag costs little in the rebound (observed 0.2 %) and
    # iterating takes most of the injected energy out (observed 0.67 % -> 0.19 % of E0).
    assert abs(v1 - v2) < 0.01 * abs(v2), (v1, v2)
    assert abs(e2) < abs(e1) / 2, (e1 / E0, e2 / E0)
