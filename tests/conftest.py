# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared test fixtures, safe under ``mpirun -n 2``.

- ``comm``: the world communicator (mpi4py).
- ``tmp_out``: one temporary directory per test, the SAME path on every rank: rank 0 creates it and
  broadcasts the name; it is removed by rank 0 after a barrier, so no rank deletes files another
  rank still writes. Set GIPSY_KEEP_TMP=1 to keep it.

Markers (registered in pyproject.toml): ``engine`` needs the real engines, ``mpi`` is also run on
2 ranks by tools/test, ``slow`` takes more than a few seconds.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest


def _world():
    from mpi4py import MPI

    return MPI.COMM_WORLD


@pytest.fixture(scope="session")
def comm():
    """The MPI world communicator."""
    return _world()


@pytest.fixture
def tmp_out(request: pytest.FixtureRequest) -> Iterator[Path]:
    """A per-test temporary directory with the same path on every rank."""
    world = _world()
    name = None
    if world.rank == 0:
        safe = "".join(c if c.isalnum() else "_" for c in request.node.name)[:60]
        name = tempfile.mkdtemp(prefix=f"gipsy-{safe}-")
    name = world.bcast(name, root=0)
    world.Barrier()
    yield Path(name)
    world.Barrier()
    if world.rank == 0 and not os.environ.get("GIPSY_KEEP_TMP"):
        shutil.rmtree(name, ignore_errors=True)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under more than one rank, run only the tests marked ``mpi`` (the others are serial by design)."""
    try:
        size = _world().size
    except ImportError:  # pragma: no cover - the engines' environment always has mpi4py
        return
    if size == 1:
        return
    skip = pytest.mark.skip(reason="serial-only test (not marked mpi) under mpirun")
    for item in items:
        if "mpi" not in item.keywords:
            item.add_marker(skip)
