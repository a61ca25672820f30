# SPDX-License-Identifier: GPL-3.0-or-later
"""The study runner: planning, error measures, the report files, and a real study of case 6.1."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.study import RunData, errors, parse_vary, plan, read_run, run_study, write_report

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"


def test_parse_vary_splits_outside_brackets_and_parses_yaml():
    v = parse_vary(["time.dt=1e-6, 2e-6", "structures.rod.geometry.end=[0,0,0.5],[0,0,0.05]", "a.b=linear"])
    assert v == {
        "time.dt": [1e-6, 2e-6],
        "structures.rod.geometry.end": [[0, 0, 0.5], [0, 0, 0.05]],
        "a.b": ["linear"],
    }
    for bad in ("time.dt", "=1,2", "time.dt="):
        with pytest.raises(ConfigError, match="expected key.path=v1,v2"):
            parse_vary([bad])


def test_plan_is_the_case_the_reference_then_one_knob_at_a_time():
    runs = plan(
        {"time.dt": [1e-6, 2e-6, 4e-6], "structures.rod.model": ["nonlinear", "linear"]}, ["time.end=1e-4"]
    )
    assert [r.label for r in runs] == [
        "case",
        "reference",
        "time.dt=2.0e-06",
        "time.dt=4.0e-06",
        "structures.rod.model=linear",
    ]
    assert runs[0].overrides == ["time.end=1e-4"]
    assert runs[1].overrides == ["time.end=1e-4", "time.dt=1.0e-06", "structures.rod.model=nonlinear"]
    assert runs[3].overrides == ["time.end=1e-4", "structures.rod.model=nonlinear", "time.dt=4.0e-06"]
    assert (runs[3].knob, runs[3].value) == ("time.dt", 4e-6)


def _data(scale_u: float, peak: float, v: float, t_shift: float = 0.0) -> RunData:
    t = np.linspace(0.0, 1.0, 11)
    x0 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    u = np.zeros((11, 2, 3))
    u[:, 1, 0] = scale_u * np.sin(t + t_shift)  # node 1 moves most: the tip
    return RunData(
        t, x0, u, peak * np.sin(np.pi * t), np.array([[v, 0.0, 0.0]]), {"wall": 2.0, "output": 0.5}
    )


def test_errors_are_relative_to_the_reference():
    ref = _data(1.0, 100.0, 50.0)
    assert errors(ref, ref) == {"tip": 0.0, "peak_force": 0.0, "rebound": 0.0}
    e = errors(ref, _data(1.1, 90.0, 49.0))
    # tip: max |1.1 sin t - sin t| / max |sin t| = 0.1 exactly (both peak at t = 1)
    assert math.isclose(e["tip"], 0.1, rel_tol=1e-12), e
    assert math.isclose(e["peak_force"], 0.1, rel_tol=1e-12) and math.isclose(e["rebound"], 0.02), e


def test_report_files_hold_the_rows(tmp_path):
    rows = [
        {
            "label": "reference",
            "status": "ok",
            "errors": {"tip": 0.0},
            "timings": {"wall": 2.0},
            "compute": 1.5,
            "wall": 2.0,
        },
        {
            "label": "time.dt=2e-6",
            "status": "ok",
            "errors": {"tip": 0.0123},
            "timings": {"wall": 1.0},
            "compute": 0.7,
            "wall": 1.0,
        },
        {"label": "contact.0.stiffness=1e4", "status": "refused: too soft"},
    ]
    md, cs, js, png = write_report(rows, tmp_path, ("tip",))
    table = list(csv.reader(cs.open()))
    assert table[0] == ["setting", "err tip", "compute [s]", "wall [s]"]
    assert table[2] == ["time.dt=2e-6", "0.0123", "0.7", "1"]
    assert table[3][0] == "contact.0.stiffness=1e4" and table[3][-1] == "refused: too soft"
    assert "| time.dt=2e-6 | 0.0123 | 0.7 | 1 |" in md.read_text()
    assert json.loads(js.read_text())[1]["errors"]["tip"] == 0.0123
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[0] > 300 and img.shape[1] > 400 and img.std() > 0.01  # a drawn figure, not blank


@pytest.mark.engine
@pytest.mark.mpi
def test_study_of_case_61(tmp_out):
    """A short real study: dt halving and the linear model against the nonlinear 1e-6 s reference."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    rows = run_study(
        CASE,
        {"time.dt": [1e-6, 2e-6, 4e-6], "structures.rod.model": ["nonlinear", "linear"]},
        tmp_out,
        ["time.end=2.4e-4"],
        comm=comm,
    )
    assert [r["status"] for r in rows] == ["ok"] * 5
    if comm.rank != 0:
        return
    e = {r["label"]: r["errors"] for r in rows}
    assert e["reference"] == {"tip": 0.0, "peak_force": 0.0, "rebound": 0.0}
    assert e["case"] == e["time.dt=2.0e-06"]  # the case is the 2e-6 s nonlinear setting
    # dt: the tip error grows with dt (explicit staggering, first order: observed ratio ~2)
    e2, e4 = e["time.dt=2.0e-06"]["tip"], e["time.dt=4.0e-06"]["tip"]
    assert 0.0 < e2 < e4 and 1.4 < e4 / e2 < 3.0, (e2, e4)
    # the rod deflects 0.1 mm here: linear and nonlinear agree to 1e-3 of the peak (a geometric
    # effect of order the rotation, ~1e-3 rad); the dt error is larger
    assert e["structures.rod.model=linear"]["tip"] < 1e-3 < e2, e
    for r in rows:
        assert r["timings"]["structure"] > 0 and r["timings"]["dem"] > 0 and r["compute"] > 0
    data = read_run(tmp_out / "run01" / "results.h5")  # the reference: one frame per step
    assert len(data.time) == 241 and data.force.max() > 1.0e4  # the 16.6 kN impact is seen


@pytest.mark.engine
def test_gipsy_study_from_the_scene_study_section(tmp_path, capsys):
    import yaml

    from gipsy_cosim.cli import main as gipsy

    d = yaml.safe_load(CASE.read_text())
    d["study"] = {
        "vary": {"time.dt": [2.0e-6, 4.0e-6]},
        "set": ["time.end=1.6e-4"],
        "outputs": ["peak_force"],
    }
    case = tmp_path / "case.yaml"
    case.write_text(yaml.safe_dump(d))
    # --vary adds a knob to the section's; --set applies to every run
    args = [
        "study",
        str(case),
        "--out",
        str(tmp_path / "s"),
        "--vary",
        "structures.rod.model=nonlinear,linear",
    ]
    assert gipsy(args + ["--set", "coupling.tolerance=1e-9"]) == 0
    table = list(csv.reader((tmp_path / "s" / "study.csv").open()))
    assert table[0][:3] == ["setting", "err peak_force", "compute [s]"]
    assert [r[0] for r in table[1:]] == [
        "case",
        "reference",
        "time.dt=4.0e-06",
        "structures.rod.model=linear",
    ]
    assert float(table[2][1]) == 0.0 and float(table[3][1]) > 0.0  # the reference, and a coarser dt
    assert "| reference | 0 |" in capsys.readouterr().out
    runs = json.loads((tmp_path / "s" / "study.json").read_text())
    assert "coupling.tolerance=1e-9" in runs[1]["overrides"] and "time.end=1.6e-4" in runs[1]["overrides"]
