# SPDX-License-Identifier: GPL-3.0-or-later
"""Every committed case scene passes ``gipsy validate`` with no warning (no engine starts)."""

from __future__ import annotations

from pathlib import Path

import pytest

from gipsy_cosim.cli import main as gipsy

ROOT = Path(__file__).resolve().parents[2]
SCENES = sorted(ROOT.glob("cases/*/case*.yaml"))


def test_the_cases_are_there():
    assert {p.parent.name for p in SCENES} >= {"rod_impact", "grains_on_shell", "rockfall_net"}


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_case_validates(scene, capsys):
    assert gipsy(["validate", str(scene)]) == 0
    out = capsys.readouterr()
    assert "valid scene" in out.out and "warning" not in out.err.lower(), out.err
