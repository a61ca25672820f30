# SPDX-License-Identifier: GPL-3.0-or-later
"""An HDF5 dataset appended to row by row through whole-chunk writes (results.h5, VTKHDF series).

Appending through a hyperslab selection (``set_extent``, a file space, a selection, a memory space
and ``H5Dwrite`` per dataset) costs tens of microseconds per dataset and row, and leaves the rows
in HDF5's chunk cache until the file is flushed. :class:`Column` keeps the dataset's last chunk in
memory and writes each chunk an append touched whole, with HDF5's direct chunk write
(``H5Dwrite_chunk``): no selection, no conversion, no cache; the file is the same. Rows past the
extent inside the last chunk are not part of the dataset (a reader never sees them).

Rows into a chunk already in the file whole: once a chunk has been written whole (by
``H5Dwrite_chunk``, which allocates it at its full size: a chunk without filters keeps its place
and size), the rows appended to it later are written as their bytes alone at their place in it
(``pwrite`` on the HDF5 file's own descriptor, at the chunk's address from ``H5Dget_chunk_info``):
the same file, without HDF5's chunk lookup per row (~2.6 us a dataset and frame: ~30 of them per
frame on case 6.1). Only where nothing in the library can hold a copy of the chunk that would go
stale: a dataset opened without a chunk cache (:func:`open_uncached`; the dataset's shared cache,
as ``H5Dget_access_plist`` reports it, is 0 bytes) in a file of HDF5's default ``sec2`` driver.
Any other dataset takes every append through ``H5Dwrite_chunk``, as before. The extent is set
before the bytes are written, and the file's flush after (the writers') makes both visible
together: a run killed in between leaves the rows of the last flush.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

__all__ = ["Column", "open_uncached"]


def open_uncached(group: Any, name: str) -> Any:
    """The dataset ``group[name]`` opened without a chunk cache (h5py.Dataset), for :class:`Column`.

    The cache belongs to the dataset while any handle of it is open: opened first this way, a
    later ``group[name]`` in the same process (a reader during the run) shares the empty cache.
    """
    import h5py

    dapl = h5py.h5p.create(h5py.h5p.DATASET_ACCESS)
    dapl.set_chunk_cache(0, 0, 1.0)
    return h5py.Dataset(h5py.h5d.open(group.id, name.encode(), dapl))


def _direct_fd(ds: Any) -> int | None:
    """The file descriptor rows may be written to directly (see the module docstring), or None."""
    try:
        if ds.file.driver != "sec2" or ds.id.get_access_plist().get_chunk_cache()[1] != 0:
            return None
        fd = ds.file.id.get_vfd_handle()
    except (AttributeError, ValueError, RuntimeError, OSError):
        return None
    return fd if isinstance(fd, int) and fd >= 0 else None


class Column:
    """A resizable chunked dataset appended to along axis 0, through whole-chunk writes.

    The last (partly filled) chunk is kept in memory; an append copies its rows into it (and into
    the next chunks it reaches) and writes each chunk it touched whole, with HDF5's direct chunk
    write: half the cost of a hyperslab write (no selection, no conversion), and the same file.
    The datasets have no filters, and the chunk buffer holds the file's dtype.
    """

    def __init__(self, ds: Any) -> None:
        self.id = ds.id
        self.name = ds.name
        self.dtype = ds.dtype
        shape = self.id.shape
        self.n, self.rest = shape[0], tuple(shape[1:])
        self.chunk = tuple(int(c) for c in ds.chunks)
        if self.id.get_create_plist().get_nfilters():  # a filtered chunk is stored encoded and can move
            raise ValueError(f"internal: {ds.name} has filters; Column writes raw chunks")
        if any(c < r for c, r in zip(self.chunk[1:], self.rest, strict=True)):
            raise ValueError(f"internal: chunks {self.chunk} split the rows {self.rest} of {ds.name}")
        self.rows = self.chunk[0]
        self.width = int(np.prod(self.rest)) if self.rest else 1  # values per row
        self._rows_shape = (-1, *self.rest)
        self._zeros = (0,) * len(self.rest)
        self._full_rows = self.chunk[1:] == self.rest  # a chunk row is a dataset row
        # the part of a chunk's row that holds data (all of it, unless a row is empty: 0 particles)
        self._cols = tuple(slice(0, r) for r in self.rest)
        # rows written as their bytes into a chunk already in the file whole (module docstring)
        self._fd = _direct_fd(ds) if self._full_rows and self.width else None
        self._row_bytes = self.width * self.dtype.itemsize
        self._addr = -1  # the file offset of the chunk holding row n, once it is in the file whole
        self._load()

    def _load(self) -> None:
        """The chunk holding row n (the next one to write), as the file has it."""
        c0 = (self.n // self.rows) * self.rows
        self.buf = np.zeros(self.chunk, dtype=self.dtype)
        self._addr = -1  # the next append writes the chunk whole
        if self.n > c0 and all(self.rest):
            from h5py import h5s

            k = self.n - c0
            space = self.id.get_space()
            space.select_hyperslab((c0,) + (0,) * len(self.rest), (k, *self.rest))
            out = np.empty((k, *self.rest), dtype=self.dtype)
            self.id.read(h5s.create_simple(out.shape), space, out)
            self.buf[(slice(0, k), *self._cols)] = out

    def extend(self, rows: Any) -> None:
        """Append ``rows`` (k, *rest) along axis 0 (k = 0: nothing)."""
        a = np.asarray(rows, dtype=self.dtype)
        if self.width:
            a = a.reshape(self._rows_shape)
        else:  # empty rows: their count from the leading axis, if it is there
            a = a.reshape(a.shape[0] if a.ndim > len(self.rest) else 1, *self.rest)
        k = a.shape[0]
        if k == 0:
            return
        n, rows, buf = self.n, self.rows, self.buf
        self.id.set_extent((n + k, *self.rest))
        lo = n % rows
        if lo and self._addr >= 0 and lo + k < rows:  # a frame's rows inside a chunk in the file whole
            buf[lo : lo + k] = a
            self._pwrite(buf[lo : lo + k], self._addr + lo * self._row_bytes)
            self.n = n + k
            return
        done = 0
        while done < k:
            r = n + done
            lo = r % rows
            m = min(rows - lo, k - done)
            if self._full_rows:
                buf[lo : lo + m] = a[done : done + m]
            else:
                buf[(slice(lo, lo + m), *self._cols)] = a[done : done + m]
            if lo and self._addr >= 0:  # the chunk is in the file whole: these rows' bytes
                self._pwrite(buf[lo : lo + m], self._addr + lo * self._row_bytes)
            else:
                self.id.write_direct_chunk((r - lo, *self._zeros), buf)  # the chunk's bytes, as they are
                if self._fd is not None and lo + m < rows:
                    self._addr = self.id.get_chunk_info_by_coord((r - lo, *self._zeros)).byte_offset
            done += m
            if lo + m == rows:  # the chunk is full: the next one starts empty
                buf[...] = 0
                self._addr = -1
        self.n = n + k

    def append_row(self, row: Any) -> None:
        """Append one row (``rest``-shaped, or anything with that many values): :meth:`extend` of one row.

        The frame writers' path: one row per dataset and frame, into the chunk held in memory, and
        that chunk written whole; the same bytes as :meth:`extend`, with a few Python operations
        fewer (no loop over chunks, no reshape of the leading axis).
        """
        n, buf = self.n, self.buf
        lo = n % self.rows
        if self._full_rows:
            buf[lo] = np.reshape(row, self.rest) if self.rest else row
        else:
            buf[(lo, *self._cols)] = np.reshape(row, self.rest)
        self.id.set_extent((n + 1, *self.rest))
        if lo and self._addr >= 0:  # the chunk is in the file whole: this row's bytes
            self._pwrite(buf[lo : lo + 1], self._addr + lo * self._row_bytes)
        else:
            self.id.write_direct_chunk((n - lo, *self._zeros), buf)
            if self._fd is not None and lo + 1 < self.rows:
                self._addr = self.id.get_chunk_info_by_coord((n - lo, *self._zeros)).byte_offset
        self.n = n + 1
        if lo + 1 == self.rows:  # the chunk is full: the next one starts empty
            buf[...] = 0
            self._addr = -1

    def _pwrite(self, rows: np.ndarray, offset: int) -> None:
        """Write ``rows`` (contiguous) at ``offset`` of the file; OSError unless every byte went."""
        done = os.pwrite(self._fd, rows, offset)  # type: ignore[arg-type]
        if done != rows.nbytes:
            raise OSError(f"wrote {done} of {rows.nbytes} bytes of rows of {self.name}")

    def cut(self, n: int) -> None:
        """Keep the first ``n`` rows (a restart's cut)."""
        self.id.set_extent((n, *self.rest))
        self.n = n
        self._load()
