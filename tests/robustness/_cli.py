# SPDX-License-Identifier: GPL-3.0-or-later
"""Run the real ``gipsy`` command line in a subprocess (a fresh process: LIGGGHTS may end it).

The runners are those of :mod:`tests.support.processes`; here are the robustness tests' paths.
"""

from __future__ import annotations

from pathlib import Path

from tests.support.processes import ROOT, clean_env, command, gipsy

__all__ = ["CASE", "ROOT", "SCENES", "clean_env", "command", "gipsy"]

CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
SCENES = Path(__file__).parent / "scenes"
