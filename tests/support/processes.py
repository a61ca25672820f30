# SPDX-License-Identifier: GPL-3.0-or-later
"""Run the real ``gipsy`` command line in a child process that starts its own MPI job.

A test running under ``mpirun`` must not hand the job's variables to a child: the child would try
to join the parent's job instead of being a singleton (or starting its own ``mpirun``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
KEEP = (
    "OMPI_ALLOW_RUN_AS_ROOT",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM",
    "OMPI_MCA_btl",
    "OMPI_MCA_rmaps_base_oversubscribe",
)


def clean_env() -> dict[str, str]:
    """The environment without a parent MPI job's variables (a child starts its own job).

    Open MPI's settings that are not about the job (running as root, transports, oversubscribing)
    are kept.
    """
    return {
        k: v
        for k, v in os.environ.items()
        if k in KEEP or not k.startswith(("OMPI_", "PMIX", "PRTE", "OPAL_"))
    }


def command(*args: str, ranks: int = 1) -> list[str]:
    """The argument vector of ``gipsy ARGS`` (under ``mpirun -n RANKS`` if more than one)."""
    cmd = [sys.executable, "-m", "gipsy_cosim.cli", *args]
    return ["mpirun", "-n", str(ranks), "--oversubscribe", *cmd] if ranks > 1 else cmd


def gipsy(*args: str, ranks: int = 1, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``gipsy ARGS`` from the repository root to its end; returns the completed process
    (text stdout/stderr)."""
    return subprocess.run(
        command(*args, ranks=ranks),
        capture_output=True,
        text=True,
        errors="replace",
        timeout=timeout,
        cwd=ROOT,
        env=clean_env(),
    )


def gipsy_run(scene: Path, out: Path, settings: list[str], timeout: float) -> None:
    """``gipsy run SCENE --out OUT --quiet --set S...`` serially in a child process; asserts success."""
    sets = [a for s in settings for a in ("--set", s)]
    res = gipsy("run", str(scene), "--out", str(out), "--quiet", *sets, timeout=timeout)
    assert res.returncode == 0, res.stderr[-2000:]
