# SPDX-License-Identifier: GPL-3.0-or-later
"""The per-step history of results.h5 (gipsy_cosim.stephistory) through the results writer, without
engines: written with the frames (so a killed run keeps it up to its last frame), more rows than a
buffer block between frames, and a restart's cut; the scene as run and the commit (provenance)."""

from __future__ import annotations

import shutil
from pathlib import Path

import h5py
import numpy as np
import yaml

from gipsy_cosim.provenance import git_commit, scene_as_run
from gipsy_cosim.results import ResultsWriter
from gipsy_cosim.stephistory import _BLOCK

SERIES = {"history/s/contact_force": (3, "N"), "probes/p/displacement": (3, "m")}


def _writer(path: Path) -> ResultsWriter:
    w = ResultsWriter(path, paraview=False)
    w.open({}, None, {"s": {"reference_position": np.zeros((1, 3))}}, SERIES)
    return w


def _frame(w: ResultsWriter, t: float) -> None:
    z = np.zeros((1, 3))
    w.frame(t, None, {"s": {"displacement": z, "velocity": z, "contact_force": np.zeros(3)}}, {})


def _steps(w: ResultsWriter, first: int, last: int) -> None:
    for i in range(first, last + 1):
        w.step(1e-3 * i, i, {"history/s/contact_force": np.array([i, 0.0, -i]),
                             "probes/p/displacement": np.full(3, 0.5 * i)})


def test_history_is_written_with_the_frames_and_survives_a_kill(tmp_path):
    w = _writer(tmp_path)
    _steps(w, 0, 0)
    _frame(w, 0.0)
    n = _BLOCK + 500  # more rows between two frames than one buffer block holds
    _steps(w, 1, n)
    _frame(w, 1e-3 * n)
    _steps(w, n + 1, n + 7)  # buffered, not yet written: lost in a kill, as a frame not yet written
    shutil.copy(tmp_path / "results.h5", tmp_path / "copy.h5")  # the file as a kill leaves it
    with h5py.File(tmp_path / "copy.h5", "r", locking=False) as f:
        assert f["history/step"][:].tolist() == list(range(n + 1))
        np.testing.assert_array_equal(f["history/time"][:], 1e-3 * np.arange(n + 1))
        assert f["history/s/contact_force"][n].tolist() == [n, 0.0, -n]
        assert f["probes/p/displacement"][7].tolist() == [3.5, 3.5, 3.5]
        assert f["probes/p/displacement"].attrs["units"] == "m"
    w.close()  # the close writes the rest
    with h5py.File(tmp_path / "results.h5", "r") as f:
        assert f["history/step"].shape == (n + 8,)


def test_a_restart_cuts_the_rows_after_its_time(tmp_path):
    w = _writer(tmp_path)
    _steps(w, 0, 30)
    for t in (0.0, 0.01, 0.02, 0.03):
        _frame(w, t)
    w.close()
    r = ResultsWriter(tmp_path, paraview=False)
    r.reopen(3, t=0.02)  # the checkpoint: 3 frames, step 20
    _steps(r, 21, 25)
    _frame(r, 0.025)
    r.close()
    with h5py.File(tmp_path / "results.h5", "r") as f:
        assert f["time"][:].tolist() == [0.0, 0.01, 0.02, 0.025]
        assert f["history/step"][:].tolist() == list(range(26))
        assert f["history/s/contact_force"][25, 0] == 25.0


def test_scene_as_run_and_the_commit(tmp_path):
    from gipsy_cosim.scene import parse_scene

    root = Path(__file__).resolve().parents[2]
    scene = parse_scene(yaml.safe_load((root / "cases" / "grains_on_shell" / "case.yaml").read_text()))
    text = scene_as_run(scene)
    data = yaml.safe_load(text)  # PyYAML's YAML 1.1: "7.0e10" must be written with a dot and sign
    assert isinstance(data["structures"][0]["material"]["young"], float)
    assert parse_scene(data) == scene
    # a checkout made here: HEAD -> a branch -> a loose ref, then a packed one, then a worktree link
    sha = "0123456789abcdef0123456789abcdef01234567"
    git = tmp_path / "repo" / ".git"
    (git / "refs" / "heads").mkdir(parents=True)
    (git / "HEAD").write_text("ref: refs/heads/main\n")
    (git / "refs" / "heads" / "main").write_text(sha + "\n")
    pkg = tmp_path / "repo" / "pkg"
    pkg.mkdir()
    assert git_commit(pkg / "x.py") == sha
    (git / "refs" / "heads" / "main").unlink()
    (git / "packed-refs").write_text(f"# pack-refs\n{sha} refs/heads/main\n")
    assert git_commit(pkg / "x.py") == sha
    wt = tmp_path / "wt"
    (git / "worktrees" / "wt").mkdir(parents=True)
    (git / "worktrees" / "wt" / "HEAD").write_text("ref: refs/heads/main\n")
    (git / "worktrees" / "wt" / "commondir").write_text("../..\n")
    wt.mkdir()
    (wt / ".git").write_text(f"gitdir: {git / 'worktrees' / 'wt'}\n")
    assert git_commit(wt / "x.py") == sha
    assert git_commit(tmp_path / "elsewhere" / "x.py") is None  # no checkout: None, nothing called


def test_rows_at_once_are_the_rows_one_by_one(tmp_path):
    # ResultsWriter.steps (the chunked step's rows, gipsy_cosim.fused) against step() per row,
    # across a buffer block's end, a series left out (NaN) included: the files bit for bit
    n = _BLOCK + 37
    idx = np.arange(n)
    force = np.stack([idx, np.zeros(n), -idx], axis=1) * 1.5
    a, b = _writer(tmp_path / "a"), _writer(tmp_path / "b")
    for i in range(n):
        a.step(1e-3 * i, i, {"history/s/contact_force": force[i]})
    for j in range(0, n, 300):  # chunks of 300 rows, one of them across the block's end
        sl = slice(j, min(j + 300, n))
        b.steps(1e-3 * idx[sl], idx[sl], {"history/s/contact_force": force[sl]})
    for w in (a, b):
        w.close()
    with h5py.File(tmp_path / "a" / "results.h5", "r") as fa, \
            h5py.File(tmp_path / "b" / "results.h5", "r") as fb:
        for path in ("history/time", "history/step", *SERIES):
            x, y = fa[path][()], fb[path][()]
            assert x.shape == y.shape == ((n,) if x.ndim == 1 else (n, 3)), path
            assert x.tobytes() == y.tobytes(), path
        assert np.isnan(fb["probes/p/displacement"][()]).all()
