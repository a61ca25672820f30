# SPDX-License-Identifier: GPL-3.0-or-later
"""The chunked plain staggered step (gipsy_cosim.fused) against the step-by-step path, real engines.

A reduced paper case 6.1 (LIGGGHTS sphere on the nonlinear dolfinx rod, 150 steps: the rod asleep
until the sphere comes near, the impact, the rebound) run in chunks and with ``GIPSY_FUSED=0``:
every dataset of ``results.h5`` equal bit for bit (tolerance 0: the chunks do the same operations
in the same order), and the chunks taking the steps after the rod woke. A non-finite DEM force
injected at a given step raises the same DivergenceError on both paths, naming that step, with the
frames before it readable; a scene the chunks do not cover (two iterations) runs step by step.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest

import gipsy_cosim as gc
from gipsy_cosim.errors import DivergenceError
from gipsy_cosim.fused import FusedSteps

CASE = Path(__file__).resolve().parents[2] / "cases" / "rod_impact" / "case.yaml"
SHORT = {"time.end": 3e-4, "output.paraview": "none"}  # 150 steps, a frame every 10


def _datasets(path: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def _run(out: Path, monkeypatch: pytest.MonkeyPatch, fused: bool, overrides: dict | None = None) -> Any:
    monkeypatch.setenv("GIPSY_FUSED", "1" if fused else "0")
    sim = gc.simulate(CASE, SHORT | (overrides or {}), out_dir=out)
    with sim:
        sim.run()
    return sim


def test_chunks_repeat_the_step_by_step_run_bitwise(tmp_path, monkeypatch):
    chunked = _run(tmp_path / "chunked", monkeypatch, True)
    plain = _run(tmp_path / "plain", monkeypatch, False)
    f = chunked.coupling.chunk
    assert isinstance(f, FusedSteps)
    # the rod sleeps for the sphere's first ~40 steps (taken one by one); the rest go in chunks
    assert f.taken >= 100, f"only {f.taken} of 150 steps in chunks"
    assert plain.coupling.chunk is False  # GIPSY_FUSED=0: never
    a, b = _datasets(tmp_path / "chunked" / "results.h5"), _datasets(tmp_path / "plain" / "results.h5")
    assert sorted(a) == sorted(b)
    differ = [k for k in a if a[k].shape != b[k].shape or a[k].tobytes() != b[k].tobytes()]
    assert not differ, f"datasets that differ: {differ}"
    assert a["history/step"].shape[0] == 151  # a row per step, step 0 included
    assert np.max(np.abs(a["history/rod/contact_force"])) > 1.0  # the impact is in the window
    assert chunked.coupling.links[0].solves == plain.coupling.links[0].solves


_PROTO = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                          ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int)


def _poison_dem_force(sim: gc.Simulation, at: int) -> list:
    """Make the DEM's load of coupling step ``at`` non-finite, on either path."""
    dem, keep = sim.dem, []

    def poison(step: int) -> None:  # step: the coupling steps done before this one
        if step + 1 == at:
            sim.coupling._bound.force["rod"][3, 0] = np.inf

    advance = dem.advance_bound

    def python_advance(dt: float, write: np.ndarray) -> None:
        advance(dt, write)
        poison(sim.coupling.step_index)

    dem.advance_bound = python_advance
    plan = dem.fused_dem

    def fused_dem(dt: float):
        p = plan(dt)
        if p is not None:
            real = _PROTO(p.function)

            def call(*args):  # the helper's advance, then the poison
                rc = real(*args)
                poison(sim.coupling.chunk._ctx.step)  # the C loop's own count
                return rc

            keep.append(_PROTO(call))
            p.function = ctypes.cast(keep[-1], ctypes.c_void_p).value
        return p

    dem.fused_dem = fused_dem
    return keep


@pytest.mark.parametrize("fused", [True, False])
def test_a_non_finite_load_stops_at_its_step(tmp_path, monkeypatch, fused):
    monkeypatch.setenv("GIPSY_FUSED", "1" if fused else "0")
    sim = gc.simulate(CASE, SHORT, out_dir=tmp_path)
    keep = _poison_dem_force(sim, 73)
    with sim, pytest.raises(DivergenceError) as err:
        sim.run()
    assert keep or not fused
    msg = str(err.value)
    assert "coupling step 73 (t = 0.000146 s): structure 'rod' got a non-finite contact force" in msg, msg
    assert err.value.step == 73
    assert sim.coupling.step_index == 72
    if fused:
        assert sim.coupling.chunk.taken > 20  # the steps after the rod woke went in chunks
    with h5py.File(tmp_path / "results.h5", "r") as f:  # the frames up to step 70, readable
        assert f["time"].shape[0] == 8
        assert np.all(np.isfinite(f["structures/rod/displacement"][()]))
        assert f["history/step"][-1] == 72


def test_iterated_coupling_runs_step_by_step(tmp_path, monkeypatch):
    sim = _run(tmp_path, monkeypatch, True, {"time.end": 1e-4, "coupling.iterations": 2})
    assert sim.coupling.chunk is False
    assert sim.coupling.step_index == 50


def test_the_compiled_structs_are_laid_out_as_their_ctypes_mirrors():
    """fused_layout (sizeof, offsetof of the last fields) against ctypes: a drift refuses the chunks."""
    from gipsy_cosim.fused import _same_layout
    from gipsy_cosim.fused_lib import fused_library

    lib = fused_library()
    assert lib is not None
    assert _same_layout(lib)
