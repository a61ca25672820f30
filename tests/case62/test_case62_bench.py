# SPDX-License-Identifier: GPL-3.0-or-later
"""``gipsy bench`` on grains dropped onto the reduced chute: every stage does the same work.

The timings themselves are figures, not assertions (see benchmarks/ and cases/grains_on_shell);
what is checked is that the baselines are fair: the structure alone under the recorded loads ends
where the coupled structure ended, and the text-file exchange gives the in-memory run's answer.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENE = Path(__file__).parent / "scenes" / "bench_drop.yaml"

pytestmark = pytest.mark.engine


def test_bench_stages_do_the_same_work(tmp_path):
    out = tmp_path / "bench.json"
    args = [sys.executable, "-m", "gipsy_cosim.cli", "bench", str(SCENE), "--steps", "250"]
    args += ["--json", str(out), "--out", str(tmp_path / "work")]
    r = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "file / memory exchange" in r.stdout and "coupling overhead" in r.stdout, r.stdout[-2000:]
    fig = json.loads(out.read_text())
    mem = fig["coupled"]["final"]["chute"]
    # The grains landed (in 0.025 s, 20 grains of 8.4e-6 kg weigh 1.6e-3 N): the shell took load.
    assert mem["load_impulse"][2] < -5e-6, mem
    assert fig["coupled"]["solves"]["chute"] == 250
    # The structure alone, fresh, under the recorded loads: the same solves with the same loads,
    # so the same end state up to the Newton tolerance (1e-8 relative increment).
    alone = fig["structures_alone_displacement_norm"]["chute"]
    assert math.isclose(alone, mem["displacement_norm"], rel_tol=1e-8), (alone, mem)
    # Through text files: '%.18e' round-trips a double exactly, so the run is the same to the bit
    # (both runs are fresh engines in one process; LIGGGHTS and dolfinx are deterministic).
    files = fig["file_exchange"]["final"]["chute"]
    assert files == mem, (files, mem)
    for key in ("overhead_ratio", "coupled_over_alone", "file_over_memory", "dem_alone", "engines_alone"):
        assert fig[key] is not None and math.isfinite(fig[key]) and fig[key] > 0, (key, fig[key])
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
    head = next(k for k, ln in enumerate(lines) if ln.startswith("headline: coupled wall / engines alone"))
    assert head < next(k for k, ln in enumerate(lines) if ln.startswith("stage")), lines[:5]  # first
    # the coupled DEM stage, split by the helper's clocks: its parts are times, and they add up
    split = fig["dem_split"]
    for part in ("liggghts_steps", "fix_hooks", "surface_update", "load_read"):
        assert split[part] >= 0.0, split
    assert split["surface_update"] > 0.0 and split["load_read"] > 0.0, split
    assert math.isclose(sum(split.values()), fig["coupled"]["stages"]["dem"], rel_tol=1e-9), split
    # where the time beyond the engines goes adds up to the coupled wall less the engines alone
    # (sums of a few floats: 1e-9 relative)
    beyond = fig["beyond_engines"]
    assert math.isclose(beyond["total"], fig["coupled"]["wall"] - fig["engines_alone"], rel_tol=1e-9)
