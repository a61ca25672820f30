# SPDX-License-Identifier: GPL-3.0-or-later
"""``gipsy bench`` on a scene with nothing to couple: gipsy run against plain ``liggghts -in``.

The timings are figures, not assertions; what is checked is that the comparison is of the same
work: the plain script is gipsy's generated input with the particle values gipsy sets through the
library, and it runs the same number of DEM steps; gipsy run took long runs.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PILE = ROOT / "tests" / "robustness" / "scenes" / "pile.yaml"  # 40 spheres, 440 steps, DEM only


@pytest.mark.engine
def test_bench_compares_gipsy_run_with_the_plain_script(tmp_path):
    out = tmp_path / "bench.json"
    args = [sys.executable, "-m", "gipsy_cosim.cli", "bench", str(PILE), "--steps", "20", "--no-files"]
    args += ["--json", str(out), "--out", str(tmp_path / "work")]
    r = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "gipsy run / plain LIGGGHTS" in r.stdout, r.stdout[-2000:]
    d = json.loads(out.read_text())["dem_only"]
    assert d["steps"] == 440
    assert d["plain"]["steps"] == 440  # LIGGGHTS' loop line: the same DEM steps
    assert d["gipsy_run"]["long_runs"] == 11 and d["gipsy_run"]["steps_in_long_runs"] == 440
    # CPU: the whole script less its set-up run (for 440 steps of 40 spheres that difference is
    # within the process start's noise, so only its presence is checked here)
    assert "loop_cpu" in d["plain"] and d["gipsy_run"]["cpu"] > 0.0
    for key in ("run_over_plain", "run_with_output_over_plain"):
        assert math.isfinite(d[key]) and d[key] > 0, (key, d[key])
    script = Path(d["plain"]["script"]).read_text().splitlines()
    assert script[-1] == "run 440"
    # the radii and masses gipsy scatters (radius 2 mm, glass 2500 kg/m^3), set before the groups
    at = script.index("group particles type 1")
    words = script[at - 1].split()
    assert words[:5] == ["set", "atom", "1*40", "diameter", "0.004"], script[at - 1]
    assert math.isclose(float(words[6]), 2500.0, rel_tol=1e-14)  # m / (4/3 pi r^3): round-off only
    # the two packs' velocities (2, 0.1, -1) and (-2, 0, -1), one line per particle
    assert script[at + 1] == "set atom 1 vx 2.0 vy 0.1 vz -1.0 omegax 0.0 omegay 0.0 omegaz 0.0"
    assert script[at + 40].startswith("set atom 40 vx -2.0 vy 0.0 vz -1.0")
