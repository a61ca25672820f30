# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``gipsy`` subcommands run, validate and plot, and their exit codes (in subprocesses)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
SCENES = Path(__file__).parent / "scenes"


def gipsy(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gipsy_cosim.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )


def test_validate_ok():
    r = gipsy("validate", str(CASE))
    assert r.returncode == 0, r.stderr
    assert "valid scene 'rod_impact'" in r.stdout and "5000 steps" in r.stdout


def test_validate_bad_override_is_one_line_exit_2():
    r = gipsy("validate", str(CASE), "--set", "coupling.substeps=zero")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert lines == ["gipsy validate: error: coupling.substeps: given 'zero', expected an integer"], r.stderr


def test_validate_unknown_key_did_you_mean(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(CASE.read_text().replace("substeps: 1", "substep: 1"))
    r = gipsy("validate", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "coupling.substep: given unknown key 'substep'; did you mean 'substeps'?" in r.stderr


def test_run_refuses_bad_scene_before_any_engine(tmp_path):
    r = gipsy("run", str(CASE), "--out", str(tmp_path / "o"), "--set", "time.dt=-1")
    assert r.returncode == 2 and "time.dt: given -1" in r.stderr
    assert not (tmp_path / "o").exists()  # nothing was built


def test_missing_file_and_no_command():
    assert gipsy("validate", "nope.yaml").returncode == 2
    assert gipsy().returncode == 2


@pytest.mark.engine
def test_run_and_plot_a_tiny_beam_scene(tmp_path):
    out = tmp_path / "run"
    r = gipsy("run", str(SCENES / "cantilever_static.yaml"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    for stage in ("structure", "dem", "exchange", "output", "coupling", "wall"):
        assert stage in r.stdout
    with h5py.File(out / "results.h5", "r") as f:
        tip = f["structures/rod/displacement"][-1, -1, 0]
        strain, work = f["energy/strain"][-1], f["energy/external_work"][-1]
        injected = f["energy/injected"][-1]
        assert f["time"].shape == (5,)
        assert f.attrs["scene_yaml"].startswith("name: cantilever_static")
    E, nu, r_, P, L = 2.1e11, 0.3, 0.01, 10.0, 1.0
    inertia, A = math.pi * r_**4 / 4, math.pi * r_**2
    k = 6 * (1 + nu) / (7 + 6 * nu)
    exact = P * L**3 / (3 * E * inertia) + P * L / (k * E / (2 * (1 + nu)) * A)
    # 3-node Timoshenko elements reproduce the cubic EB deflection at the nodes almost exactly
    # (observed 2e-6 relative with 8 elements); 1e-4 leaves room for 4 elements.
    assert abs(tip - exact) < 1e-4 * exact, (tip, exact)
    # energy audit with loads: the work of the end force (trapezoidal, load proportional to
    # deflection in quasi-static steps) is the strain energy 1/2 P tip; nothing injected.
    assert abs(strain - 0.5 * P * tip) < 1e-6 * strain
    assert abs(work - strain) < 1e-9 * strain and abs(injected) < 1e-9 * strain
    r = gipsy("plot", str(out))
    assert r.returncode == 0, r.stderr
    png = out / "structures.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert (out / "energy.png").is_file()


@pytest.mark.engine
def test_run_a_particles_only_scene(tmp_path):
    out = tmp_path / "ff"
    r = gipsy("run", str(SCENES / "free_fall.yaml"), "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    with h5py.File(out / "results.h5", "r") as f:
        t = f["time"][:]
        x = f["particles/position"][:, 0, :]
        assert len(f["structures"]) == 0 and f.attrs["timing_structure"] == 0.0
        e = f["energy/kinetic_particles"][:]
    assert t.shape == (11,)
    exact = np.column_stack([0.5 * t, 0 * t, 2.0 * t - 0.5 * 9.81 * t**2])
    assert np.max(np.abs(x - exact)) < 1e-12  # exact for constant gravity, up to round-off
    # kinetic energy follows the fall: 1/2 m (v^2), v_z = 2 - g t
    m = 2500.0 * 4 / 3 * np.pi * 0.005**3
    assert np.allclose(e, 0.5 * m * (0.25 + (2.0 - 9.81 * t) ** 2), rtol=1e-10)


def test_validate_runs_the_adapters_checks_without_engines():
    # The DEM time-step check of the LIGGGHTS adapter is pure Python: validate runs it too.
    pile = SCENES.parents[1] / "robustness" / "scenes" / "pile.yaml"  # 40 grains: Hertz pairs
    sets = ["--set", "time.dt=1e-4", "--set", "time.end=1e-3", "--set", "output.every=1e-4"]
    r = gipsy("validate", str(pile), *sets)
    assert r.returncode == 2, r.stderr
    assert "exceeds the Rayleigh time" in r.stderr and "Traceback" not in r.stderr
    # one sphere in free fall can touch nothing: no contact limit applies to it
    r = gipsy("validate", str(SCENES / "free_fall.yaml"), *sets)
    assert r.returncode == 0 and "dt = " not in r.stderr, r.stderr
