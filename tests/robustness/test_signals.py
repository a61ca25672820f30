# SPDX-License-Identifier: GPL-3.0-or-later
"""Killed runs: SIGINT or SIGTERM to a real ``gipsy run`` leaves a valid results.h5 and a checkpoint."""

from __future__ import annotations

import fcntl
import json
import os
import re
import signal
import time

import h5py
import numpy as np
import pytest

from tests.robustness._cli import CASE, SCENES, gipsy, signalled

PILE = SCENES / "pile.yaml"
DT, EVERY = 2.0e-6, 40  # the pile's step [s] and its output interval [steps]


@pytest.mark.engine
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_run_keeps_its_results_and_restarts(tmp_path, sig):
    out = tmp_path / "o"
    args = ["run", str(PILE), "--out", str(out), "--set", "time.end=0.02", "--checkpoint-every", "100"]
    args.append("--quiet")
    code, err = signalled(out, sig, *args)
    assert code == 128 + sig, (code, err[-3000:])
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err[-3000:]
    m = re.search(rf"stopped by {sig.name} after step (\d+) .*a checkpoint to restart from", lines[0])
    assert m, lines[0]
    step = int(m.group(1))
    assert 100 <= step < 10_000  # stopped mid-run, after the first checkpoint
    # results.h5 is a valid, closed file with every frame up to the stop and nothing after
    with h5py.File(out / "results.h5", "r") as f:
        t = f["time"][:]
        assert f["particles/position"].shape[0] == len(t) and f["energy/kinetic_particles"].shape == t.shape
        assert "timings" in f.attrs  # written at close
    assert len(t) == step // EVERY + 1
    assert np.allclose(t, np.arange(len(t)) * EVERY * DT, rtol=0, atol=1e-15)
    # the checkpoint is at the stop step; the run continues from it to a nearer end
    manifest = json.loads((out / "checkpoints" / f"step_{step:08d}" / "manifest.json").read_text())
    assert manifest["step"] == step
    last = (step // EVERY + 2) * EVERY  # an end on the output grid, two frames on
    end = last * DT
    r = gipsy("run", str(PILE), "--restart", str(out), "--set", f"time.end={end!r}", "--quiet")
    assert r.returncode == 0, r.stderr[-3000:]
    with h5py.File(out / "results.h5", "r") as f:
        t2 = f["time"][:]
    n = last // EVERY + 1
    assert len(t2) == n and np.allclose(t2, np.arange(n) * EVERY * DT, rtol=0, atol=1e-15), t2


def _wait_for_the_run_to_end(out, timeout: float = 120.0) -> None:
    """Until no process holds the output folder's lock (rank 0 of the run holds it while alive)."""
    fd = os.open(out / ".gipsy-lock", os.O_RDWR)
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                return
            except BlockingIOError:
                assert time.monotonic() < deadline, "the run still holds its folder"
                time.sleep(0.05)
    finally:
        os.close(fd)


@pytest.mark.engine
def test_sigterm_to_mpirun_stops_both_ranks_cleanly(tmp_path):
    # mpirun passes SIGTERM to its ranks; they agree on the stop after the same step (an
    # allreduce of the flag), write one checkpoint together and close results.h5. (mpirun exits
    # with its own code and may drop the ranks' last stderr line.)
    out = tmp_path / "o"
    args = ["run", str(PILE), "--out", str(out), "--set", "time.end=0.02", "--checkpoint-every", "100"]
    code, err = signalled(out, signal.SIGTERM, *args, "--quiet", ranks=2)
    assert code != 0
    _wait_for_the_run_to_end(out)  # mpirun may return before its ranks have gone
    newest = sorted((out / "checkpoints").glob("step_*"))[-1]
    manifest = json.loads((newest / "manifest.json").read_text())
    step = manifest["step"]
    assert manifest["ranks"] == 2 and step >= 100
    with h5py.File(out / "results.h5", "r") as f:
        t = f["time"][:]
        assert "timings" in f.attrs  # closed by the run, not cut off
    assert len(t) == step // EVERY + 1  # the checkpoint is at the stop: no frame after it
    last = (step // EVERY + 2) * EVERY
    r = gipsy("run", str(PILE), "--restart", str(out), "--set", f"time.end={last * DT!r}", "--quiet", ranks=2)
    assert r.returncode == 0, r.stderr[-3000:]
    with h5py.File(out / "results.h5", "r") as f:
        t2 = f["time"][:]
    assert np.allclose(t2, np.arange(last // EVERY + 1) * EVERY * DT, rtol=0, atol=1e-15), t2


@pytest.mark.engine
def test_sighup_to_a_run_with_petsc_is_a_clean_stop(tmp_path):
    # a beam (dolfinx, so PETSc is started): SIGHUP is handled like SIGTERM, not by PETSc's own
    # handler (which ended the process with exit code 59 and a PETSc error trace)
    out = tmp_path / "o"
    args = [
        "run",
        str(CASE),
        "--out",
        str(out),
        "--set",
        "time.end=0.01",
        "--checkpoint-every",
        "50",
        "--quiet",
    ]
    code, err = signalled(out, signal.SIGHUP, *args, timeout=300.0)
    assert code == 128 + signal.SIGHUP, (code, err[-3000:])
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "PETSC" not in err.upper(), err[-3000:]
    m = re.search(r"stopped by SIGHUP after step (\d+) .*a checkpoint to restart from", lines[0])
    assert m, lines[0]
    step = int(m.group(1))
    assert (out / "checkpoints" / f"step_{step:08d}" / "manifest.json").is_file()
    with h5py.File(out / "results.h5", "r") as f:
        assert "timings" in f.attrs  # closed by the run


@pytest.mark.engine
def test_sigusr1_to_mpirun_gives_the_exit_code_and_the_message(tmp_path):
    # SIGINT/SIGTERM to mpirun: Open MPI ends the ranks itself a second later and exits 1, dropping
    # their output (above). SIGUSR1 it forwards and waits: both ranks stop after the same step,
    # checkpoint, close results.h5, and mpirun exits with their code, 128 + SIGUSR1, and message.
    out = tmp_path / "o"
    args = ["run", str(PILE), "--out", str(out), "--set", "time.end=2.0", "--checkpoint-every", "100"]
    code, err = signalled(out, signal.SIGUSR1, *args, "--quiet", ranks=2)
    assert code == 128 + signal.SIGUSR1, (code, err[-3000:])
    mine = [line for line in err.splitlines() if line.startswith("gipsy run: ")]
    assert len(mine) == 1 and "Traceback" not in err, err[-3000:]
    m = re.search(r"stopped by SIGUSR1 after step (\d+) .*a checkpoint to restart from", mine[0])
    assert m, mine[0]
    manifest = json.loads((out / "checkpoints" / f"step_{int(m.group(1)):08d}" / "manifest.json").read_text())
    assert manifest["ranks"] == 2
    with h5py.File(out / "results.h5", "r") as f:
        assert "timings" in f.attrs
