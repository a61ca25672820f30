# SPDX-License-Identifier: GPL-3.0-or-later
"""A test hook that provokes an engine fault inside a real run: ``GIPSY_TEST_FAULT=KIND@STEP``.

Used by the fault tests (tests/robustness) to check how ``gipsy run`` reports an engine that
fails mid-run. Kinds:

- ``liggghts_fatal``: before coupling step STEP, LIGGGHTS receives a fixed command with an unknown
  fix style, and ends the process as it does on any fatal error (its message is in the screen
  file; the LIGGGHTS helper prints it and exits with EngineError's exit code).

Only the names above are recognised; the variable's text never reaches an engine.
"""

from __future__ import annotations

import os
from typing import Any

from gipsy_cosim.errors import ConfigError

__all__ = ["ENV", "KINDS", "from_env", "inject"]

ENV = "GIPSY_TEST_FAULT"
KINDS = ("liggghts_fatal",)


def from_env() -> tuple[str, int] | None:
    """The fault asked for in the environment, as (kind, step), or None."""
    value = os.environ.get(ENV)
    if not value:
        return None
    kind, _, step = value.partition("@")
    if kind not in KINDS or not step.isdigit() or int(step) < 1:
        raise ConfigError(f"given {value!r}, expected KIND@STEP with KIND one of {list(KINDS)}", ENV)
    return kind, int(step)


def inject(sim: Any, kind: str) -> None:
    """Provoke the fault ``kind`` in a running simulation (collective)."""
    if kind == "liggghts_fatal":
        if sim.dem is None or getattr(sim.dem, "lmp", None) is None:
            raise ConfigError("given liggghts_fatal, expected a scene with a LIGGGHTS DEM", ENV)
        sim.dem.lmp.command("fix gipsy_test_fault all no_such_style")
