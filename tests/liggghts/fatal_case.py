# SPDX-License-Identifier: GPL-3.0-or-later
"""Provoke a LIGGGHTS fatal error (run in a subprocess by test_failures): python -m ... OUTPUT_DIR."""

from __future__ import annotations

import sys

from gipsy_liggghts.engine import LiggghtsEngine
from tests.support.liggghts_specs import sphere_spec

eng = LiggghtsEngine(sphere_spec(sys.argv[1]))
eng.initialize()
# The engine never sends unvalidated text; the raw layer is used here only to make LIGGGHTS fail.
eng.lmp.command("fix broken all no_such_style")
print("not reached")
