# SPDX-License-Identifier: GPL-3.0-or-later
"""Save/restore on a dense shaken pile over a fine mesh: the pattern of iterated coupling.

Before the fix, the restore of the mesh contact histories left contacts made after the save in
their slots uncounted, and the save missed contacts behind a slot freed between re-neighbourings;
LIGGGHTS then aborted with "internal error (fix_contact_history_mesh.cpp:479)" a few steps later
(found on paper-size case 6.2 with coupling iterations). The scene runs in a subprocess because
that abort ends the process.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gipsy_liggghts.binding import engine_failure

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.engine
def test_iterated_restores_on_a_shaken_pile_repeat_each_step(tmp_out):
    out, npz = tmp_out / "run", tmp_out / "res.npz"
    res = subprocess.run(
        [sys.executable, "-m", "tests.liggghts.pile_restore_case", str(out), str(npz)],
        cwd=ROOT, capture_output=True, text=True, errors="replace", timeout=600,
    )
    err = engine_failure(out, res.returncode)
    assert err is None, f"{err}\n{res.stderr[-2000:]}"
    r = np.load(npz)
    # the scene is what it should be: a pile pressing on many nodes
    assert r["touching"].min() > 20 and r["load"][2] < 0
    # every second pass repeats the first; 1e-9 relative (round-off of the forced re-neighbour's
    # summation order, as in test_state)
    assert r["gaps"].max() < 1e-9, r["gaps"].max(axis=0)
