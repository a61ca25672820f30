# SPDX-License-Identifier: GPL-3.0-or-later
"""A restart on the same rank count whose ranks hold other parts of a mesh (also under mpirun -n 2).

The graph partitioner may split the same mesh otherwise on the same number of ranks (seen on case
6.2's chute on 2 ranks); each rank's saved part of a structure then does not fit its new part. The
manifest keeps each rank's fingerprint of its parts (``partition_keys``); a restart whose
fingerprints differ maps the partition-free form instead, or, when the checkpoint has none, is
refused with a clear error before any state is touched. Here the written fingerprints are
replaced in the manifest read back (as if the partition had changed), on the shell of the
sphere-on-plate scene: checkpointed at step 100 while the sphere is on the plate, restarted, run
to step 200, against the run that went through.
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim import statefile
from gipsy_cosim.checkpoint import newest_checkpoint, restore_checkpoint
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.run import build
from gipsy_cosim.scene import load_scene, scene_to_yaml
from tests.robustness._cli import ROOT

SCENE = ROOT / "tests" / "coupling" / "scenes" / "drop_on_plate.yaml"


def _sim(out, end: float, comm):
    scene, raw = load_scene(SCENE, [f"time.end={end!r}", "structures.plate.integrator.scheme=newmark"])
    return build(scene, scene_to_yaml(raw), out, SCENE.parent, comm=comm)


def _run(sim, every: int) -> None:
    try:
        sim.run(checkpoint_every=every)
    finally:
        sim.finalize()


@pytest.mark.engine
@pytest.mark.mpi
def test_a_restart_on_other_parts_maps_the_partition_free_form(tmp_out, comm):
    whole, split = tmp_out / "whole", tmp_out / "split"
    _run(_sim(whole, 2e-3, comm), 100)
    _run(_sim(split, 1e-3, comm), 100)
    folder, manifest = newest_checkpoint(split, comm)
    keys = manifest["partition_keys"]
    assert len(keys) == comm.size and all(set(k) == {"plate"} for k in keys)

    # without a partition-free form to map, other parts are refused before anything is restored
    sim = _sim(split, 2e-3, comm)
    changed = {**manifest, "partition_keys": [{"plate": "0" * 32} for _ in keys], "structures_global": False}
    with pytest.raises(ConfigError, match="other parts of the structures' meshes"):
        restore_checkpoint(sim, folder, changed)
    sim.finalize()

    sim = _sim(split, 2e-3, comm)
    changed["structures_global"] = True
    restore_checkpoint(sim, folder, changed)
    _run(sim, 100)
    comm.Barrier()
    ref = statefile.load(whole / "checkpoints" / "step_00000200" / "structures_global.npz")["plate"]
    got = statefile.load(split / "checkpoints" / "step_00000200" / "structures_global.npz")["plate"]
    # The mapped state is the saved one in another order. The particle's restore is within 1e-12
    # relative, not bitwise (tests/robustness/test_restart_mpi.py), so the contact loads differ at
    # that level and 100 steps of contact carry it on: observed (printout) on 2 ranks 6.8e-14 in w,
    # 3.7e-12 in v, 1.1e-9 in Newmark's a (the unknown's round-off over beta dt^2).
    # Bounds 1e-9, and 1e-7 for a, as for a restart on another rank count (test_restart.py);
    # a wrong mapping of dofs or nodes gives O(1).
    for key in ("w", "w_n", "v", "a"):
        x, y = ref["integrator"][key]["values"], got["integrator"][key]["values"]
        err = float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300))
        print(f"{key}: {err:.3g} relative on {comm.size} rank(s)")
        assert err <= (1e-7 if key == "a" else 1e-9), f"{key}: {err:.3g} relative on {comm.size} rank(s)"
    assert np.abs(ref["integrator"]["v"]["values"]).max() > 0  # the plate did move
