# SPDX-License-Identifier: GPL-3.0-or-later
"""One `gipsy run` of the reduced case 6.2 builds each spec, mesh and pre-run check exactly once.

Counted by wrapping the functions that build them (the assembly calls them through their modules):
the LIGGGHTS spec, the shell spec, the shell's surface-mesh read, the pack placement, the DEM
time-step check, the particle-in-shell start check and the stability check. And the particles are
gathered at most once per step: the output frame, the energy audit, the run monitor and the
sleeping structures' reach test share one snapshot.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from gipsy_cosim import assembly, stability
from gipsy_cosim.cli import main as gipsy

pytestmark = pytest.mark.engine
CASE = Path(__file__).resolve().parents[2] / "cases" / "grains_on_shell" / "case_reduced.yaml"


def test_a_run_builds_every_plan_once_and_gathers_particles_once_per_step(tmp_path, monkeypatch):
    from gipsy_dolfinx import shell_mesh, shell_plugin
    from gipsy_liggghts import engine, plugin, script

    calls: Counter[str] = Counter()

    def count(module, name, key):
        real = getattr(module, name)

        def spy(*a, **k):
            calls[key] += 1
            return real(*a, **k)

        monkeypatch.setattr(module, name, spy)

    count(plugin, "liggghts_spec", "liggghts spec")
    count(shell_plugin, "shell_spec", "shell spec")
    count(shell_mesh, "read_mesh", "surface mesh read")
    count(plugin, "pack_positions", "pack placement")
    count(script, "pack_positions", "pack placement")
    count(plugin, "check_timestep", "time-step check")
    count(engine, "check_timestep", "time-step check")
    count(assembly, "check_starts", "start check")
    count(stability, "check_scene", "stability check")
    steps_seen: list[int] = []
    real_particles = engine.LiggghtsEngine.particles

    def particles(self):
        steps_seen.append(self.steps)  # the engine's DEM step counter: which state was gathered
        return real_particles(self)

    monkeypatch.setattr(engine.LiggghtsEngine, "particles", particles)
    sets = ["time.end=2.0e-3", "output.every=3.0e-4", "output.paraview=false"]  # 20 steps, 7 frames
    assert gipsy(["run", str(CASE), "--out", str(tmp_path), "--quiet", *[f"--set={s}" for s in sets]]) == 0
    assert calls == {
        "liggghts spec": 1,
        "shell spec": 1,
        "surface mesh read": 1,
        "pack placement": 1,  # one pack entry, placed once
        "time-step check": 1,
        "start check": 1,
        "stability check": 1,
    }, calls
    # the frames (every 3 steps), the monitor (every 5), the reach test (every step while the
    # chute sleeps) all read the same gather: no DEM state is gathered twice
    assert len(steps_seen) == len(set(steps_seen)), steps_seen
    assert len(steps_seen) <= 20 + 1


def test_the_rod_of_case_6_1_builds_its_forms_and_solvers_before_the_time_loop(tmp_path, monkeypatch):
    """Case 6.1 over 60 and 120 steps builds the same forms, expressions, vectors and solvers.

    Whatever the rod (adapters/dolfinx/beam_step.py) or its coupling builds is built at set-up:
    the counts of dolfinx forms, expressions, Functions, la vectors, PETSc vectors and matrices
    and LU solvers do not grow with the number of steps (the rod is solved from step 41 on).
    """
    from dolfinx import fem, la
    from dolfinx.fem import petsc as fem_petsc

    from gipsy_dolfinx import newton

    case = Path(__file__).resolve().parents[2] / "cases" / "rod_impact" / "case.yaml"
    calls: Counter[str] = Counter()
    spied = ((fem, "form"), (fem, "Expression"), (fem, "Function"), (la, "vector"),
             (fem_petsc, "create_vector"), (fem_petsc, "create_matrix"), (newton, "make_lu_solver"))
    for module, name in spied:
        real = getattr(module, name)

        def spy(*a, _real=real, _key=name, **k):
            calls[_key] += 1
            return _real(*a, **k)

        monkeypatch.setattr(module, name, spy)
    counts = []
    for steps in (60, 120):
        calls.clear()
        sets = [f"time.end={steps * 2.0e-6:.6e}", "output.every=2.0e-5", "output.paraview=false"]
        out = tmp_path / str(steps)
        assert gipsy(["run", str(case), "--out", str(out), "--quiet", *[f"--set={s}" for s in sets]]) == 0
        counts.append(dict(calls))
    assert counts[0] == counts[1], counts
    # the spies saw the set-up (else equal counts would say nothing)
    assert counts[0].get("form", 0) > 0 and counts[0].get("make_lu_solver", 0) > 0, counts
