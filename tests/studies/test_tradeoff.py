# SPDX-License-Identifier: GPL-3.0-or-later
"""The speed/accuracy trade: the Pareto front, resumable sweeps, the tuner, the stability map."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.measures import Measure
from gipsy_cosim.pareto import front, front_order
from gipsy_cosim.stability_map import classify, limit_of, main_map
from gipsy_cosim.sweep import Outcome, point_folder, run_points
from gipsy_cosim.tune import parse_target, tune

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ROOT / "tests" / "coupling" / "scenes" / "heavy_on_cantilever.yaml"


def test_front_of_hand_made_points():
    #        0    1    2    3    4     5          6    7
    cost = [1.0, 2.0, 3.0, 2.0, 5.0, math.nan, 1.0, 3.0]
    err = [0.5, 0.2, 0.1, 0.3, 0.1, 0.0, 0.5, 0.05]
    # 0 and 6 tie (cheapest), 1 beats 3, 7 beats 2 (same cost, smaller error) and 4; 5 has no cost
    assert front(cost, err).tolist() == [True, True, False, False, False, False, True, True]
    assert front_order(cost, err).tolist() == [0, 6, 1, 7]
    assert not front([], []).any()


def test_targets_parse_as_fractions():
    assert parse_target("tip<=1%", ["tip"]).bound == pytest.approx(0.01)
    assert parse_target(" peak_force <= 0.02 ", ["peak_force"]).bound == 0.02
    for bad, why in (("tip<1%", "expected MEASURE<=BOUND"), ("force<=1%", "expected one of"),
                     ("tip<=0%", "between 0 and")):
        with pytest.raises(ConfigError, match=why):
            parse_target(bad, ["tip"])


def test_a_sweep_resumes_and_reruns_only_what_did_not_finish(tmp_path):
    calls: list[list[str]] = []

    def runner(case, overrides, folder):
        calls.append(overrides)
        (folder / "run").mkdir(parents=True, exist_ok=True)
        (folder / "run" / "results.h5").write_bytes(b"")
        if "x=3" in overrides:  # an interrupted run (a signal): not finished, so run again
            return Outcome("failed", 130, "stopped by SIGINT", folder)
        if "x=2" in overrides:
            return Outcome("refused", 2, "time.dt: too large", folder)
        return Outcome("ok", 0, "", folder)

    points = [("a", ["x=1"]), ("b", ["x=2"]), ("c", ["x=3"]), ("d", ["x=1"])]  # d is a's setting
    first = run_points(Path("case.yaml"), points, tmp_path, jobs=2, runner=runner)
    assert sorted(map(tuple, calls)) == [("x=1",), ("x=2",), ("x=3",)]  # d shares a's run
    assert first["d"] is first["a"] and first["b"].status == "refused"
    rec = json.loads((point_folder(tmp_path, ["x=2"]) / "point.json").read_text())
    assert rec["status"] == "refused" and rec["message"] == "time.dt: too large"
    calls.clear()
    again = run_points(Path("case.yaml"), points + [("e", ["x=4"])], tmp_path, jobs=1, runner=runner)
    assert sorted(map(tuple, calls)) == [("x=3",), ("x=4",)]  # finished points are kept
    assert again["b"].status == "refused" and again["a"].status == "ok"


# ------------------------------------------------------------------ the tuner on an analytic stand-in
DTS = [1e-6, 2e-6, 4e-6, 8e-6, 1.6e-5]
COUNTS = [40, 20, 10, 5]
A, B = 500.0, 1.0  # error = A dt + B / n^2 (first order in dt, second in the element size)


def _stand_in_scene(tmp_path: Path) -> Path:
    scene = {
        "name": "stand_in",
        "time": {"dt": 1e-6, "end": 3.2e-3},
        "structures": [{
            "name": "rod", "kind": "beam", "material": {"young": 2.1e11, "poisson": 0.3, "density": 8000.0},
            "geometry": {"start": [0, 0, 0], "end": [0, 0, 0.5]},
            "section": {"shape": "circle", "radius": 0.01},
            "elements": {"count": 10, "nodes": 3}, "supports": [{"at": "start", "fix": "all"}],
        }],
    }
    path = tmp_path / "stand_in.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def _value(overrides: list[str], key: str, default: float) -> float:
    found = [o.split("=", 1)[1] for o in overrides if o.startswith(key + "=")]
    return float(found[-1]) if found else default


def _analytic_runner(case: Path, overrides: list[str], folder: Path) -> Outcome:
    """A 'run' whose tip history is exact + A dt + B / n^2, at cost (steps x elements) 1e-6 s."""
    dt = _value(overrides, "time.dt", 1e-6)
    n = _value(overrides, "structures.rod.elements.count", 10)
    end = _value(overrides, "time.end", 3.2e-3)
    t = np.linspace(0.0, end, 65)
    u = np.zeros((len(t), 2, 3))
    u[:, 1, 0] = np.sin(2 * np.pi * t / 1.6e-3) + A * dt + B / n**2
    (folder / "run").mkdir(parents=True, exist_ok=True)
    with h5py.File(folder / "run" / "results.h5", "w") as f:
        f["time"] = t
        g = f.create_group("structures/rod")
        g["reference_position"] = np.array([[0, 0, 0], [0, 0, 0.5]], float)
        g["displacement"] = u
        g["contact_force"] = np.zeros((len(t), 3))
        f.attrs["timings"] = json.dumps({"structure": end / dt * n * 1e-6, "dem": 0.0})
    return Outcome("ok", 0, "", folder)


def test_the_tuner_finds_the_analytically_cheapest_setting(tmp_path):
    case = _stand_in_scene(tmp_path)
    vary = {"time.dt": DTS, "structures.rod.elements.count": COUNTS}
    target = parse_target("tip<=1%", ["tip"])
    report = tune(case, vary, [target], [Measure("tip", "tip", "max")], tmp_path / "tune",
                  search_set=["time.end=1.6e-3"], jobs=1, runner=_analytic_runner)
    ch = report["chosen"]
    assert ch is not None
    # the analytic answer: the cheapest grid point whose true error A dt + B/n^2 is within 1 %
    grid = [(i, dt, j, n) for i, dt in enumerate(DTS) for j, n in enumerate(COUNTS)]
    feasible = [(n / dt, i, j) for i, dt, j, n in grid if A * dt + B / n**2 <= 0.01]
    best = min(c for c, _, _ in feasible)
    optima = [(i, j) for c, i, j in feasible if math.isclose(c, best)]
    got = (DTS.index(ch["values"]["time.dt"]), COUNTS.index(ch["values"]["structures.rod.elements.count"]))
    # within one grid step of an analytic optimum (the tuner judges against the finest setting,
    # not the exact solution, so it may take one step more)
    assert any(abs(got[0] - i) <= 1 and abs(got[1] - j) <= 1 for i, j in optima), (got, optima)
    # verified in full: the measured error meets the target; the predicted cost (search cost x 2,
    # the full run has twice the steps) is the stand-in's cost exactly
    assert ch["errors"]["tip"] <= 0.01
    assert ch["predicted_cost"] == pytest.approx(ch["cost"], rel=1e-9)
    tuned = yaml.safe_load((tmp_path / "tune" / "tuned.yaml").read_text())
    assert tuned["time"]["dt"] == ch["values"]["time.dt"] and tuned["time"]["end"] == 3.2e-3
    assert tuned["structures"][0]["elements"]["count"] == ch["values"]["structures.rod.elements.count"]
    md = (tmp_path / "tune" / "tune.md").read_text()
    assert "Chosen:" in md and "Verified candidates" in md and md.count("\n|") > len(DTS) * len(COUNTS)


def test_the_tuner_says_when_no_setting_meets_the_target(tmp_path):
    case = _stand_in_scene(tmp_path)
    vary = {"time.dt": DTS[2:], "structures.rod.elements.count": COUNTS[2:]}
    # every point but the search reference is off by more than 1e-4; the reference always meets it
    report = tune(case, vary, [parse_target("tip<=0.0001", ["tip"])], [Measure("tip", "tip")], tmp_path / "t",
                  search_set=["time.end=1.6e-3"], jobs=1, runner=_analytic_runner)
    assert report["chosen"]["label"] == "reference"


# ------------------------------------------------------------------ the stability map
def test_classes_of_points():
    assert classify("ok", {"tip": 0.01}, 0.05) == "stable"
    assert classify("ok", {"tip": 0.2}, 0.05) == "wrong"
    assert classify("ok", {"tip": math.nan}, 0.05) == "wrong"
    assert classify("refused", None, 0.05) == "refused"
    assert classify("stopped", None, 0.05) == "stopped"
    assert classify("engine error", None, 0.05) == "failed"
    assert limit_of("time.dt: ... by a factor 3.26 (...): use dt <= 3.07e-05 s (better ...)") == 3.07e-5
    # the message gives the DEM step (time.dt / coupling.substeps); on a time.dt axis the limit is
    # scaled by the same ratio (10 substeps here: 4e-4 s on the axis, 4e-5 s in the message)
    msg = "time.dt: dt = 4e-05 s exceeds the contact limit 2.65e-05 s ...: use dt <= 2.65e-05 s (better"
    assert limit_of(msg, 4e-4) == pytest.approx(2.65e-4, rel=1e-12)


@pytest.mark.engine
@pytest.mark.slow
def test_a_stability_map_from_real_runs_has_each_class(tmp_path):
    # A 3.77 kg ball on a 0.123 kg cantilever (tests/coupling/scenes/heavy_on_cantilever.yaml),
    # 12 ms: IQN-ILS is stable; plain iteration (relaxation none) is stopped by the run monitor
    # at about step 50; a 2e5 N/m penalty is accepted but changes the tip history by > 5 %
    # (the tip's peak is 11 % lower); a 1e9 N/m penalty is refused by the time-step check.
    vary = {"coupling.relaxation": ["iqn-ils", "none"], "contact.0.stiffness": [1.0e7, 2.0e5, 1.0e9]}
    scene = yaml.safe_load(HEAVY.read_text())
    scene["study"] = {"wrong_above": 0.05}
    case = tmp_path / "heavy.yaml"
    case.write_text(yaml.safe_dump(scene))
    out = tmp_path / "map"
    assert main_map(case, vary, ["coupling.relaxation", "contact.0.stiffness"], ["time.end=0.012"],
                    [Measure("tip", "tip")], out, 0.05, 2, 1, None, None) == 0
    rows = {(r["values"]["coupling.relaxation"], r["values"]["contact.0.stiffness"]): r
            for r in json.loads((out / "map.json").read_text())}
    assert rows[("iqn-ils", 1e7)]["class"] == "stable"
    assert rows[("none", 1e7)]["class"] == "stopped" and "unstable" in rows[("none", 1e7)]["message"]
    assert rows[("iqn-ils", 2e5)]["class"] == "wrong" and 0.05 < rows[("iqn-ils", 2e5)]["errors"]["tip"] < 1
    assert rows[("iqn-ils", 1e9)]["class"] == rows[("none", 1e9)]["class"] == "refused"
    assert rows[("iqn-ils", 1e9)]["limit"] == pytest.approx(3.07e-5, rel=0.01)
    md = (out / "map.md").read_text()
    finding = r"Findings .*: 1\n- coupling.relaxation=none, contact.0.stiffness=10000000.0: run stopped"
    assert re.search(finding, md), md
    assert (out / "map.png").stat().st_size > 10_000
