# SPDX-License-Identifier: GPL-3.0-or-later
"""What ``model: auto`` costs in accuracy, against the nonlinear model as the reference.

A cantilever (L = 1, r = 0.01, E = 1e7, P2 elements) under a tip force ramped over 4 s (first
period 3.6 s), Newmark, 250 steps. At P L^2/EI = 0.01 the rotations stay below the threshold:
auto never switches and is the linear model exactly. At P L^2/EI = 2 (tip rotation ~1 rad) auto
must switch and then follow the nonlinear model, while the linear model is far off.
benchmarks/bench_auto.py measures what auto saves.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene
from gipsy_dolfinx import beam_spec as bs
from gipsy_dolfinx import rotations as rot
from gipsy_dolfinx.beam_auto import AutoBeamStructure
from gipsy_dolfinx.beam_structure import BeamStructure

pytestmark = pytest.mark.engine
EI = 1.0e7 * math.pi * 0.01**4 / 4
DT, N = 0.02, 250
CASE = Path(__file__).resolve().parents[2] / "cases" / "rod_impact" / "case.yaml"


def _spec(model: str, load: float) -> bs.BeamSpec:
    return bs.BeamSpec(
        name="rod",
        geometry=bs.GeometrySpec(start=(0, 0, 0), end=(1, 0, 0)),
        section=bs.SectionSpec(radius=0.01),
        material=bs.MaterialSpec(1.0e7, 0.3, 1000.0),
        elements=bs.ElementsSpec(10, 3),
        model=model,
        integrator=bs.IntegratorSpec(kind="newmark", solver="linear" if model == "linear" else "newton"),
        supports=(bs.SupportSpec(at="start", fix="all"),),
        loads=(bs.LoadSpec(at="end", force=(0, 0, -load * EI), ramp=4.0),),
    )


def _history(model: str, load: float, n: int = N):
    s = (AutoBeamStructure if model == "auto" else BeamStructure)(_spec(model, load), dt=DT)
    s.initialize()
    tip = np.empty((n, 3))
    for i in range(n):
        s.advance(DT)
        tip[i] = s.read("rod", "surface_position")[-1]
    s.finalize()
    return tip, s


def _error(tip: np.ndarray, ref: np.ndarray) -> float:
    """Largest tip-position difference over the history, relative to the largest tip deflection."""
    return float(np.max(np.linalg.norm(tip - ref, axis=1)) / np.max(np.linalg.norm(ref - [1, 0, 0], axis=1)))


@pytest.mark.mpi
def test_small_deflection_auto_is_the_linear_model():
    ref, _ = _history("nonlinear", 0.01)
    lin, _ = _history("linear", 0.01)
    auto, s = _history("auto", 0.01)
    assert s.switch_time is None and s.nonlinear is None  # never switched, nonlinear never built
    # the same computation: bitwise serially; 1e-14 m allows the 2-rank run-to-run noise (~5e-17)
    assert np.allclose(auto, lin, rtol=0, atol=1e-14), np.max(np.abs(auto - lin))
    # at tip rotation ~0.005 rad the linear model's error is ~psi/2 of the deflection (the axial
    # shortening it ignores, ~psi^2 L/2, against psi L): observed 2.1e-3; 1e-2 is 5x that
    assert _error(lin, ref) < 1e-2, _error(lin, ref)


@pytest.mark.mpi
def test_large_deflection_auto_switches_and_follows_the_nonlinear_model():
    ref, _ = _history("nonlinear", 2.0)
    lin, _ = _history("linear", 2.0)
    auto, s = _history("auto", 2.0)
    # the switch: once, when max |psi| first exceeded 0.1 rad (observed t = 0.92 s, step 46)
    assert s.switch_time is not None and 0.5 < s.switch_time < 1.5, s.switch_time
    assert 0.1 < s.switch_indicator < 0.12, s.switch_indicator
    e_auto, e_lin = _error(auto, ref), _error(lin, ref)
    # auto carries the linear model's error at the switch (~psi/2 * psi L, psi = 0.1) into the
    # nonlinear run: observed 0.98 % of the largest deflection; 2 % allows for it doubling
    assert e_auto < 0.02, e_auto
    # and the linear model is not a usable answer here (observed 44 %): the test can tell them apart
    assert e_lin > 10 * e_auto, (e_lin, e_auto)


@pytest.mark.mpi
def test_switch_carries_the_state_over_and_builds_once():
    s = AutoBeamStructure(_spec("auto", 2.0), dt=DT)
    s.initialize()
    lin = s.linear
    while s.rotation_indicator() <= 0.1:
        s.advance(DT)
    x_lin = lin.node_positions()
    q_lin = rot.np_expm(lin.w.x.array.reshape(-1, 6)[:, 3:])
    v_lin = lin.integrator.v_n.x.array.copy()
    before = s.save_state()
    s._switch(s.rotation_indicator())
    nl = s.nonlinear
    # positions and rotations unchanged by the switch; Q_n = exp(psi) stored, psi reset
    assert np.allclose(nl.node_positions(), x_lin, rtol=0, atol=1e-14)
    assert np.allclose(nl.Q_nodes, q_lin, rtol=0, atol=1e-14)
    assert np.max(np.abs(nl.w.x.array.reshape(-1, 6)[:, 3:])) == 0.0
    assert np.array_equal(nl.integrator.v_n.x.array, v_lin)
    qn = nl.Qn.x.array.reshape(-1, 3, 3)
    assert np.max(np.abs(qn - np.eye(3))) > 0.05  # the quadrature rotations carry the ~0.1 rad
    assert np.allclose(np.einsum("nij,nkj->nik", qn, qn), np.eye(3), atol=1e-12)  # and are rotations
    s.advance(DT)
    after = s.read("rod", "surface_position").copy()
    # back to the linear snapshot: the next step switches again, to the same nonlinear model
    s.restore_state(before)
    assert s.model is lin
    s.advance(DT)
    assert s.nonlinear is nl
    assert np.allclose(s.read("rod", "surface_position"), after, rtol=0, atol=1e-14)
    s.finalize()


def test_gipsy_run_case_6_1_auto_vs_nonlinear_and_linear(tmp_path):
    """Case 6.1 through gipsy run, 150 steps: the impact barely rotates the rod (~1e-3 rad)."""

    def run(model: str) -> tuple[np.ndarray, str | None]:
        d = yaml.safe_load(CASE.read_text())
        d["time"]["end"] = 3.0e-4
        d["output"] = {"dir": "o", "every": 2.0e-6, "paraview": False}
        d["structures"][0]["model"] = model
        out = tmp_path / model
        sim = build(parse_scene(d), yaml.safe_dump(d), out, CASE.parent)
        try:
            sim.run()
        finally:
            sim.finalize()
        with h5py.File(out / "results.h5", "r") as f:
            return f["structures/rod/displacement"][()], f.attrs.get("model_switch_time")

    ref, none = run("nonlinear")
    auto, switch = run("auto")
    lin, _ = run("linear")
    assert none is None and json.loads(switch) == {"rod": None}
    assert np.array_equal(auto, lin)  # below the threshold auto is the linear model
    peak = np.max(np.abs(ref))
    err = np.max(np.abs(auto - ref)) / peak
    # tiny rotations in the first 0.3 ms (peak displacement 8e-5 m): the geometric terms are a
    # small fraction of the response; observed 1.6e-4 of the peak; 2e-3 is ~10x that
    assert 0 < err < 2e-3, err


@pytest.mark.mpi
@pytest.mark.parametrize("steps", [30, 60])  # before and after the switch (step 46)
def test_a_fresh_auto_beam_restores_a_snapshot(steps):
    """As a restart does: a new structure, restored, continues as the old one."""
    s = AutoBeamStructure(_spec("auto", 2.0), dt=DT)
    s.initialize()
    for _ in range(steps):
        s.advance(DT)
    snap = s.save_state()
    for _ in range(10):
        s.advance(DT)
    fresh = AutoBeamStructure(_spec("auto", 2.0), dt=DT)
    fresh.initialize()
    fresh.restore_state(snap)
    assert fresh.switched == (steps > 46) and fresh.switch_time == snap["switch"][0]
    for _ in range(10):
        fresh.advance(DT)
    assert np.allclose(fresh.read("rod", "surface_position"), s.read("rod", "surface_position"),
                       rtol=0, atol=1e-14)
    s.finalize()
    fresh.finalize()


def test_a_bound_auto_beam_switches_as_its_advance_does():
    """The bound step a coupled run takes (``bind`` + ``advance_bound``) switches as ``advance`` does.

    A coupled run binds every structure that can; before session 9 the bound step of an auto beam
    skipped the switch test, so it stayed linear however far it rotated. Same spec, same steps:
    the switch at the same step and the same tip, bit for bit (the same operations).
    """
    n = 60  # the switch is at step 46 (test_a_fresh_auto_beam_restores_a_snapshot)
    ref_tip, ref = _history("auto", 2.0, n)
    s = AutoBeamStructure(_spec("auto", 2.0), dt=DT)
    s.initialize()
    npts = s.read("rod", "surface_position").shape[0]
    force, moment = np.zeros((npts, 3)), np.zeros((npts, 3))
    x, v, w = np.zeros((npts, 3)), np.zeros((npts, 3)), np.zeros((npts, 3))
    s.bind("rod", force, moment, x, v, w)
    tip = np.empty((n, 3))
    for i in range(n):
        s.advance_bound(DT)
        tip[i] = x[-1]
    assert ref.switch_step is not None and s.switched
    assert s.switch_step == ref.switch_step
    assert np.array_equal(tip, ref_tip)
    s.finalize()
