# SPDX-License-Identifier: GPL-3.0-or-later
"""results.h5's room check without engines: a disk with room is asked once for many frames (its
own frames cannot fill half the surplus), a disk that gets close is asked before every frame, and a
full one stops the run before any byte of the frame is written (the frames before kept)."""

from __future__ import annotations

import os

import h5py
import numpy as np
import pytest

import gipsy_cosim.results as results
from gipsy_cosim.errors import OutputError
from gipsy_cosim.results import ResultsWriter


class _Disk:
    """os.statvfs of a disk with ``free`` bytes, counting the looks."""

    def __init__(self, free: int) -> None:
        self.free, self.looks = free, 0

    def __call__(self, path):
        self.looks += 1
        return os.statvfs_result((4096, 1, 0, 0, self.free, 0, 0, 0, 0, 255))


def _frames(w: ResultsWriter, n: int, t0: float = 0.0) -> None:
    z = np.zeros((2, 3))
    for i in range(n):
        w.frame(t0 + i, None, {"s": {"displacement": z, "velocity": z, "contact_force": np.zeros(3)}}, {})


def test_room_is_looked_at_once_while_half_the_surplus_lasts(tmp_path, monkeypatch):
    disk = _Disk(1 << 40)
    monkeypatch.setattr(results.os, "statvfs", disk)
    monkeypatch.setattr(results, "ROOM_RECHECK", 3600.0)  # time is not what makes it look here
    w = ResultsWriter(tmp_path, paraview=False)
    w.open({}, None, {"s": {"reference_position": np.zeros((2, 3))}})
    _frames(w, 20)
    assert disk.looks == 1
    # little room left: every frame looks, and a full disk stops the frame before it is written
    disk.free = results.RESERVE + 1
    w._spare = 0
    with pytest.raises(OutputError, match="bytes free"):
        _frames(w, 1, t0=20.0)
    assert disk.looks == 2
    w.close()
    with h5py.File(tmp_path / "results.h5", "r") as f:
        assert f["time"].shape == (20,)
        assert np.array_equal(f["time"][:], np.arange(20.0))


def test_a_disk_that_fills_is_looked_at_before_the_frames_it_cannot_hold(tmp_path, monkeypatch):
    monkeypatch.setattr(results, "ROOM_RECHECK", 3600.0)
    w = ResultsWriter(tmp_path, paraview=False)
    w.open({}, None, {"s": {"reference_position": np.zeros((2, 3))}})
    disk = _Disk(0)
    monkeypatch.setattr(results.os, "statvfs", disk)
    need = None
    # exactly enough for the first frame and a little more: the surplus does not cover the next
    for free in range(results.RESERVE, results.RESERVE + (1 << 20), 4096):
        disk.free = free
        try:
            _frames(w, 1)
            need = free
            break
        except OutputError:
            w._spare = 0
    assert need is not None
    looks = disk.looks
    _frames(w, 1, t0=1.0)  # half of a surplus smaller than a frame: it looks again
    assert disk.looks == looks + 1
    w.close()
