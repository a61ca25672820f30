# SPDX-License-Identifier: GPL-3.0-or-later
"""The engine with an inlet beside beam spheres: ids and counts are the particles' only (marked mpi).

Beam spheres are LIGGGHTS atoms too (tags after the scene's particles); the inlet's tags come
after them. The particles the engine reports, the inlet's books and LIGGGHTS' own atom count must
agree: scene particles + inserted = particles(), and natoms = that + the beam spheres, on 1 and 2
ranks (the inlet's spheres are created on whichever rank owns their place: both, here).
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_liggghts.engine import LiggghtsEngine
from gipsy_liggghts.inlets import InletSpec
from gipsy_liggghts.spec import BoxRegion
from tests.support.liggghts_specs import grain_pack, grains_spec, rod, rod_line


@pytest.mark.engine
@pytest.mark.mpi
def test_inlet_ids_skip_the_beam_spheres(tmp_out, comm):
    r = 0.001
    s = 2 * r * 1.05 + r / 2
    inlet = InletSpec(
        "grain", BoxRegion((-0.04, -0.04, 0.05), (0.04, 0.04, 0.05 + s * (1 + 1e-9))), (r,), (1.0,), 2500.0,
        (0.0, 0.0, -1.0), 0.0, 1.0, s * (1 + 1e-9) / 1.0, 11, rate=3000.0,
    )
    beam = rod_line(13, 0.03, z=-0.01)
    spec = grains_spec(
        tmp_out / "engine",
        packs=[grain_pack(5, (-0.04, -0.04, 0.0), (0.04, 0.04, 0.03), seed=3, velocity=(0.0, 0.0, 0.0))],
        beams=[rod(beam, "grain")],
        inlets=(inlet,),
    )
    eng = LiggghtsEngine(spec, comm)
    eng.initialize()
    try:
        for _ in range(60):  # 6 ms in advances of 0.1 ms: three batches (period 2.6 ms)
            eng.advance(1e-4)
        p = eng.particles()
        inserted = int(eng.flows.figures()["in_count"][0])
        natoms, maxtag = eng.lmp.atom_counts()
    finally:
        eng.finalize()
    # the count: a batch every ceil(P / 0.1 ms) = 27 advances (at 0, 2.7 and 5.4 ms), each bringing
    # it to rate x the next batch's time: 3000/s x 8.1 ms
    steps = int(np.ceil(inlet.period / 1e-4 - 1e-9))
    assert steps == 27 and inserted == int(np.floor(3000.0 * 3 * steps * 1e-4 + 1e-9)) == 24
    ids = np.asarray(p.ids)
    first_inlet = 5 + 13 + 1  # after the pack's 5 and the beam's 13 spheres
    assert np.array_equal(ids, np.r_[1:6, first_inlet : first_inlet + inserted])
    assert natoms == len(ids) + 13 and maxtag == first_inlet + inserted - 1
    assert np.allclose(p.radius[5:], r, rtol=0, atol=0) and np.all(p.mass > 0)
