# SPDX-License-Identifier: GPL-3.0-or-later
"""Engine failures (in a subprocess: LIGGGHTS ends the process) and a missing helper build environment."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from gipsy_cosim.errors import EngineError, EnvironmentProblem
from gipsy_liggghts import helper
from gipsy_liggghts.binding import engine_failure

ROOT = Path(__file__).resolve().parents[2]


def _run_fatal(module: str, out: Path) -> subprocess.CompletedProcess:
    """Run tests.liggghts.<module> OUT in a subprocess (LIGGGHTS ends the process it fails in)."""
    return subprocess.run(
        [sys.executable, "-m", f"tests.liggghts.{module}", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        errors="replace",
        timeout=120,
    )


@pytest.mark.engine
def test_fatal_liggghts_error_is_reported_with_the_screen_text(tmp_out):
    out = tmp_out / "run"
    res = _run_fatal("fatal_case", out)
    assert res.returncode != 0 and "not reached" not in res.stdout
    err = engine_failure(out, res.returncode)
    assert isinstance(err, EngineError)
    assert "ERROR" in str(err) and "no_such_style" in str(err), str(err)
    # the process itself said why it ended, on stderr (the atexit report of the helper)
    assert "LIGGGHTS ended the process" in res.stderr and "no_such_style" in res.stderr, res.stderr[-2000:]
    assert engine_failure(out, 0) is None


def test_missing_headers_give_an_environment_problem(monkeypatch, tmp_path):
    monkeypatch.setattr(helper, "HEADER_DIR", tmp_path / "no-such-include")
    with pytest.raises(EnvironmentProblem, match="no LIGGGHTS headers"):
        helper.helper_path()


@pytest.mark.engine
def test_helper_is_cached_outside_the_checkout():
    path = helper.helper_path()
    assert path.is_file() and ROOT not in path.parents
    assert "liggghts" in path.name


@pytest.mark.engine
def test_an_error_on_one_rank_reaches_the_screen_file_and_stderr(tmp_out):
    """Error::one aborts through MPI_Abort, with no exit handler: its message used to be lost in
    the screen file's buffer. It now reaches the file and stderr at once."""
    out = tmp_out / "run"
    res = _run_fatal("fatal_one_case", out)
    assert res.returncode != 0 and "not reached" not in res.stdout
    assert "gipsy-cosim: engine error: ERROR on proc 0" in res.stderr, res.stderr[-2000:]
    err = engine_failure(out, res.returncode)
    assert "ERROR on proc 0" in str(err) and "overflow" in str(err).lower(), str(err)


@pytest.mark.engine
def test_a_second_instance_does_not_flood_stderr(tmp_out, capfd):
    """LIGGGHTS reports ~60 harmless style-table "collisions" for every instance after the first."""
    from gipsy_liggghts.engine import LiggghtsEngine
    from tests.support.liggghts_specs import sphere_spec

    for k in range(2):
        eng = LiggghtsEngine(sphere_spec(tmp_out / f"e{k}"))
        eng.initialize()
        eng.advance(1e-4)
        eng.finalize()
    assert "collision detected" not in capfd.readouterr().err
