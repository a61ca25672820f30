# SPDX-License-Identifier: GPL-3.0-or-later
"""The per-step history of ``results.h5``: a few values at every coupling step, not only at frames.

Rows are kept in preallocated numpy blocks and appended to the file (one write per dataset) when a
frame is flushed, at a checkpoint and at the end; so a killed run keeps the history up to its last
frame, as it keeps the frames. Layout (m = steps recorded, step 0 included)::

    /history/time                     (m,)     [s]   dimension scale "step_time"
    /history/step                     (m,)     [1]   coupling step index
    /history/NAME/contact_force       (m, 3)   [N]   total interface force on structure NAME
    /probes/NAME/FIELD                (m, 3)   see :mod:`gipsy_cosim.probes`

A multirate macro-step of k steps is one row (its end). Per step the cost is one copy of a few
numbers per series; the file sees them once per frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gipsy_cosim.h5column import Column, open_uncached

__all__ = ["StepHistory", "PER_STEP_GROUPS", "existing_series"]

#: Top-level groups whose datasets run along the step axis (not the frame axis).
PER_STEP_GROUPS = ("history", "probes")
_BLOCK = 1024  # rows buffered before a write even without a frame (and the file's chunk length)


class StepHistory:
    """Buffered per-step series of one results file (rank 0 only; see the module docstring)."""

    def __init__(self, h5: Any, series: dict[str, tuple[int, str]]) -> None:
        """``series``: dataset path -> (values per row, unit); the datasets are created if absent."""
        self.h5 = h5
        self.series = {"history/time": (1, "s"), "history/step": (1, "1"), **series}
        self._buf = {k: np.empty((_BLOCK, w)) for k, (w, _) in self.series.items()}
        self._time, self._step = self._buf["history/time"], self._buf["history/step"]
        self._values = [(k, b) for k, b in self._buf.items() if k not in ("history/time", "history/step")]
        self._rows = 0
        self._ds: dict[str, Column] = {}  # the open datasets
        if "history/time" not in h5:
            self._create()

    def _create(self) -> None:
        h5 = self.h5
        for path, (w, unit) in self.series.items():
            row = () if w == 1 else (w,)
            dtype = "i8" if path == "history/step" else "f8"
            ds = h5.create_dataset(
                path, shape=(0, *row), maxshape=(None, *row), dtype=dtype, chunks=(_BLOCK, *row)
            )
            ds.attrs["units"] = unit
        t = h5["history/time"]
        t.make_scale("step_time")
        for path in self.series:
            if path != "history/time":
                h5[path].dims[0].attach_scale(t)
                h5[path].dims[0].label = "step_time"

    def add(self, t: float, step: int, values: dict[str, np.ndarray]) -> None:
        """One row: time [s], step index and each series' values (missing: NaN)."""
        if self._rows == _BLOCK:
            self.flush()
        r = self._rows
        self._time[r, 0] = t
        self._step[r, 0] = step
        for path, buf in self._values:
            v = values.get(path)
            buf[r] = np.nan if v is None else v
        self._rows += 1

    def add_rows(self, t: np.ndarray, steps: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Rows at once, as :meth:`add` each: times (m,), steps (m,), each series (m, width) (none: NaN)."""
        m, j = len(t), 0
        while j < m:
            if self._rows == _BLOCK:
                self.flush()
            r = self._rows
            take = min(m - j, _BLOCK - r)
            self._time[r : r + take, 0] = t[j : j + take]
            self._step[r : r + take, 0] = steps[j : j + take]
            for path, buf in self._values:
                v = values.get(path)
                buf[r : r + take] = np.nan if v is None else np.reshape(v[j : j + take], (take, -1))
            self._rows += take
            j += take

    def flush(self) -> None:
        """Append the buffered rows to the file (the caller flushes the file)."""
        m = self._rows
        if m == 0:
            return
        for path, buf in self._buf.items():
            # whole-chunk writes (gipsy_cosim.h5column): this runs at every frame for every series
            col = self._ds.get(path)
            if col is None:
                col = self._ds[path] = Column(open_uncached(self.h5, path))
            col.extend(buf[:m])
        self._rows = 0

    def cut_after(self, t: float) -> None:
        """Drop the rows after time ``t`` [s] (a restart continues from there)."""
        self.flush()
        times = self.h5["history/time"][:]
        keep = int(np.searchsorted(times, t * (1 + 1e-12) + 1e-300, side="right"))
        for path in self.series:
            self.h5[path].resize(keep, axis=0)
        self._ds = {}  # their last chunks as they are now


def existing_series(h5: Any) -> dict[str, tuple[int, str]]:
    """The per-step series of an existing file (for a restart), without time and step."""
    out: dict[str, tuple[int, str]] = {}

    def visit(name: str, obj: Any) -> None:
        if hasattr(obj, "shape") and name not in ("history/time", "history/step"):
            out[name] = (1 if obj.ndim == 1 else int(obj.shape[1]), str(obj.attrs.get("units", "1")))

    for g in PER_STEP_GROUPS:
        if g in h5:
            h5[g].visititems(lambda n, o, g=g: visit(f"{g}/{n}", o))
    return out
