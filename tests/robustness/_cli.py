# SPDX-License-Identifier: GPL-3.0-or-later
"""Run the real ``gipsy`` command line in a subprocess (a fresh process: LIGGGHTS may end it).

The runners are those of :mod:`tests.support.processes`; here are the robustness tests' paths.
"""

from __future__ import annotations

import subprocess
import time
from collections.abc import Callable
from pathlib import Path

from tests.support.processes import ROOT, clean_env, command, gipsy

__all__ = ["CASE", "ROOT", "SCENES", "clean_env", "command", "gipsy", "start", "wait_until", "signalled"]

CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
SCENES = Path(__file__).parent / "scenes"


def start(*args: str, ranks: int = 1) -> subprocess.Popen:
    """``gipsy ARGS`` started in the background (text pipes), for tests that act while it runs."""
    return subprocess.Popen(
        command(*args, ranks=ranks), cwd=ROOT, env=clean_env(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
    )


def wait_until(proc: subprocess.Popen, ready: Callable[[], bool], what: str, timeout: float = 120.0) -> None:
    """Poll ``ready`` while ``proc`` runs; fail with its stderr if it ends first, or after ``timeout``."""
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        assert time.monotonic() < deadline, f"{what}: not within {timeout:g} s"
        time.sleep(0.05)


def signalled(out: Path, sig: int, *args: str, ranks: int = 1, timeout: float = 120.0) -> tuple[int, str]:
    """Run ``gipsy ARGS``; once it wrote its first checkpoint in ``out``, send ``sig``.

    Returns (exit code, stderr).
    """
    proc = start(*args, ranks=ranks)
    try:
        checkpointed = lambda: any((out / "checkpoints").glob("step_*"))  # noqa: E731
        wait_until(proc, checkpointed, "a first checkpoint", timeout)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err
