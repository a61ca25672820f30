# SPDX-License-Identifier: GPL-3.0-or-later
"""Run the real ``gipsy`` command line in a subprocess (a fresh process: LIGGGHTS may end it)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
SCENES = Path(__file__).parent / "scenes"
KEEP = (
    "OMPI_ALLOW_RUN_AS_ROOT",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM",
    "OMPI_MCA_btl",
    "OMPI_MCA_rmaps_base_oversubscribe",
)


def clean_env() -> dict[str, str]:
    """The environment without a parent MPI job's variables (a child starts its own job)."""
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
    """Run ``gipsy ARGS`` to its end; returns the completed process (text stdout/stderr)."""
    return subprocess.run(
        command(*args, ranks=ranks),
        capture_output=True,
        text=True,
        errors="replace",
        timeout=timeout,
        cwd=ROOT,
        env=clean_env(),
    )
