# SPDX-License-Identifier: GPL-3.0-or-later
"""Iterated-coupling pattern on a dense, shaken pile over a fine mesh (run in a subprocess by
test_pile_restore, since a corrupted contact history makes LIGGGHTS abort the process).

Usage: python -m tests.liggghts.pile_restore_case OUTPUT_DIR RESULT.npz

Grains (r 2 mm) pile four deep on a 16 x 16 sheet (512 triangles of 5 mm legs, so each grain
touches one to six triangles) that is shaken sideways faster than friction (0.4 on the sheet) can
carry them: mesh contacts slide across triangles, ending and beginning between re-neighbourings.
Grain-grain friction is off, so that the repeat is exact: with it, LIGGGHTS' habit of keeping a
separated pair's tangential spring until the next re-neighbour (which the restore forces) makes
the odd step differ by ~1e-4 when such a pair touches again. Each coupling step is done as an iterated
coupling does it: save, advance, restore, advance again (the second pass must repeat the first),
for 40 steps.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.spec import Domain, PlaneWall
from tests.support.liggghts_specs import grain_pack, grains_spec, penalty, plate


def run_case(out: Path) -> dict[str, np.ndarray]:
    sheet = plate("grain", 16, 0.04)
    nodes = sheet.nodes
    pack = grain_pack(
        400, (-0.02, -0.02, 0.003), (0.02, 0.02, 0.05), seed=5, velocity=(0.0, 0.0, -1.5), radius=0.002
    )
    spec = grains_spec(
        out,
        0.0,
        domain=Domain((-0.15, -0.15, -0.03), (0.15, 0.15, 0.15)),
        dt=5e-6,
        packs=[pack],
        walls=[PlaneWall("floor", "z", -0.02, "grain")],  # keeps grains that fall off the sheet
        shells=[sheet],
        contacts=[penalty(("grain", "sheet"), 2e3, restitution=0.5, friction=0.4)],
    )
    eng = LiggghtsEngine(spec)
    eng.initialize()
    h = 1e-4

    def shaken(k: int) -> tuple[np.ndarray, np.ndarray]:
        x = nodes.copy()
        w = 150.0
        x[:, 0] += 0.0015 * np.sin(w * k * h)
        x[:, 2] += 0.0005 * np.sin(w * k * h) * (1 - (nodes[:, 1] / 0.04) ** 2)
        v = np.zeros_like(x)
        v[:, 0] = 0.0015 * w * np.cos(w * (k - 0.5) * h)
        v[:, 2] = 0.0005 * w * np.cos(w * (k - 0.5) * h) * (1 - (nodes[:, 1] / 0.04) ** 2)
        return x, v

    k = 0
    while k < 500:  # let the pile land and pack
        k += 1
        x, v = shaken(k)
        eng.write("sheet", "surface_position", x)
        eng.write("sheet", "surface_velocity", v)
        eng.advance(h)
    gaps, touching = [], []
    for _ in range(40):
        k += 1
        x, v = shaken(k)
        state = eng.save_state()
        passes = []
        for _attempt in range(2):
            eng.write("sheet", "surface_position", x)
            eng.write("sheet", "surface_velocity", v)
            eng.advance(h)
            passes.append((eng.read("sheet", "contact_force"), eng.particles().velocity))
            if _attempt == 0:
                eng.restore_state(state)
        (f1, v1), (f2, v2) = passes
        gaps.append([np.abs(f2 - f1).max() / max(np.abs(f1).max(), 1e-300),
                     np.abs(v2 - v1).max() / max(np.abs(v1).max(), 1e-300)])
        touching.append(np.count_nonzero(np.linalg.norm(f1, axis=1)))
    res = {"gaps": np.array(gaps), "touching": np.array(touching), "load": f1.sum(axis=0)}
    eng.finalize()
    return res


if __name__ == "__main__":
    np.savez(sys.argv[2], **run_case(Path(sys.argv[1])))
