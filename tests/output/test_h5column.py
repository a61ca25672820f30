# SPDX-License-Identifier: GPL-3.0-or-later
"""Whole-chunk appends (gipsy_cosim.h5column): the rows written are the dataset's, exactly.

Checked against the rows given (tolerance 0: no conversion of float64): appends that cross chunk
boundaries, a copy of the file taken after a flush while it is still open (what a kill leaves),
a column made on a dataset that ends inside a chunk (a restart: the rows there are kept), and a cut.
Rows written as their bytes into a chunk already in the file (datasets opened without a chunk
cache) give the file HDF5's own chunk writes give, byte for byte in every dataset, and a reader in
the same process sees every row appended since it last read (no cached copy goes stale).
"""

from __future__ import annotations

import shutil

import h5py
import numpy as np

from gipsy_cosim.h5column import Column, open_uncached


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


def test_rows_into_a_chunk_in_the_file_are_what_chunk_writes_give(tmp_path):
    rng = np.random.default_rng(7)
    # name: (rows' shape, rows per chunk, rows per append)
    cases = {"frame": ((2, 3), 4, 1), "points": ((3,), 8, 3), "scalar": ((), 16, 1)}
    given = {name: rng.normal(size=(23 * step, *rest)) for name, (rest, _, step) in cases.items()}
    for path, direct in (("chunk.h5", False), ("rows.h5", True)):
        with h5py.File(tmp_path / path, "w") as f:
            cols = {}
            for name, (rest, rows, _) in cases.items():
                f.create_dataset(name, shape=(0, *rest), maxshape=(None, *rest), dtype="f8",
                                 chunks=(rows, *rest))
                cols[name] = Column(open_uncached(f, name) if direct else f[name])
                assert (cols[name]._fd is not None) == direct  # the path under test is taken
            with h5py.File(tmp_path / path, "r") as reader:  # the same process: shares the datasets
                for i in range(23):
                    for name, (rest, _, step) in cases.items():
                        block = given[name][i * step : (i + 1) * step]
                        if step == 1:
                            cols[name].append_row(block[0] if rest else float(block[0]))
                        else:
                            cols[name].extend(block)
                    f.flush()
                    for name, (_, _, step) in cases.items():  # read after every append: nothing stale
                        assert reader[name][()].tobytes() == given[name][: (i + 1) * step].tobytes()
    with h5py.File(tmp_path / "chunk.h5", "r") as a, h5py.File(tmp_path / "rows.h5", "r") as b:
        for name in cases:
            assert a[name][()].tobytes() == b[name][()].tobytes() == given[name].tobytes()
