# SPDX-License-Identifier: GPL-3.0-or-later
"""A scene run on every rank of ``comm``, its results.h5 read back as plain arrays."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np

from gipsy_cosim import api


def run_and_read(source: Any, overrides: Any, out: Path, comm) -> dict[str, np.ndarray]:
    """Run ``source`` to its end into ``out``; every dataset of results.h5 (read by rank 0, sent to all)."""
    with api.simulate(source, overrides, out, comm=comm) as sim:
        sim.run()
    data = None
    if comm.rank == 0:
        data = {}
        with h5py.File(out / "results.h5", "r") as f:
            f.visititems(lambda n, o: data.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return comm.bcast(data, root=0)
