# SPDX-License-Identifier: GPL-3.0-or-later
"""Whole-chunk appends (gipsy_cosim.h5column): the rows written are the dataset's, exactly.

Checked against the rows given (tolerance 0: no conversion of float64): appends that cross chunk
boundaries, a copy of the file taken after a flush while it is still open (what a kill leaves),
a column made on a dataset that ends inside a chunk (a restart: the rows there are kept), and a cut.
"""

from __future__ import annotations

import shutil

import h5py
import numpy as np

from gipsy_cosim.h5column import Column


def _make(path, rest, rows):
    f = h5py.File(path, "w")
    f.create_dataset("d", shape=(0, *rest), maxshape=(None, *rest), dtype="f8", chunks=(rows, *rest))
    return f


def test_appends_across_chunks_are_the_rows_given_and_survive_a_kill(tmp_path):
    f = _make(tmp_path / "a.h5", (2, 3), 4)
    col = Column(f["d"])
    rng = np.random.default_rng(0)
    rows = rng.normal(size=(11, 2, 3))
    col.extend(rows[:3])  # inside the first chunk
    col.extend(rows[3:9])  # to its end and across the second
    col.extend(rows[9:10])
    f.flush()
    shutil.copy(tmp_path / "a.h5", tmp_path / "copy.h5")  # the file as a kill leaves it
    with h5py.File(tmp_path / "copy.h5", "r", locking=False) as g:
        assert g["d"][()].tobytes() == rows[:10].tobytes()
    col.extend(rows[10])  # one row without its axis
    f.close()
    with h5py.File(tmp_path / "a.h5", "r") as g:
        assert g["d"][()].tobytes() == rows.tobytes()


def test_a_column_on_a_dataset_ending_inside_a_chunk_keeps_its_rows(tmp_path):
    rows = np.arange(30.0).reshape(10, 3)
    with _make(tmp_path / "b.h5", (3,), 8) as f:
        Column(f["d"]).extend(rows[:6])
    with h5py.File(tmp_path / "b.h5", "a") as f:  # a restart: 6 rows, the chunk holds 8
        col = Column(f["d"])
        col.extend(rows[6:])
        col.cut(7)
        col.extend(rows[9:])
    with h5py.File(tmp_path / "b.h5", "r") as f:
        assert f["d"][()].tolist() == [*rows[:7].tolist(), rows[9].tolist()]


def test_append_row_writes_what_extend_writes(tmp_path):
    """One row at a time (the frame writers' path) across chunk ends: the same rows as extend, exactly;
    also scalars."""
    rng = np.random.default_rng(5)
    for rest, chunk in (((4, 3), (3, 4, 3)), ((), (4,))):
        rows = rng.random((11, *rest))
        with h5py.File(tmp_path / "a.h5", "w") as f:
            for name in ("row", "ext"):
                f.create_dataset(name, shape=(0, *rest), maxshape=(None, *rest), dtype="f8", chunks=chunk)
            one, many = Column(f["row"]), Column(f["ext"])
            for r in rows:
                one.append_row(r if rest else float(r))
                many.extend(r[None] if rest else [float(r)])
            f.flush()
            assert one.n == many.n == 11
            a, b = f["row"][()], f["ext"][()]
        assert a.shape == b.shape == rows.shape and a.tobytes() == b.tobytes() == rows.tobytes()
