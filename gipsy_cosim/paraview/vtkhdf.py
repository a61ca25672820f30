# SPDX-License-Identifier: GPL-3.0-or-later
"""A time series of one VTK unstructured grid in one VTKHDF file, appended frame by frame.

The layout is VTKHDF 2.0 (``docs.vtk.org``, "VTKHDF format specification", temporal data), which
ParaView (5.11 and later) opens as a time series. A *part* is a topology (cells and their
counts); consecutive steps with the same cells share one part, and only their points and point
data are written again::

    /VTKHDF                      attrs Version = [2, 0], Type = "UnstructuredGrid" (fixed-length ASCII)
        NumberOfPoints           (q,)      int64   points of part j (q parts)
        NumberOfCells            (q,)      int64   cells of part j
        NumberOfConnectivityIds  (q,)      int64
        Connectivity             (C,)      int64   point ids, local to their step's points
        Offsets                  (M + q,)  int64   per part: cell starts in its Connectivity, then its end
        Types                    (M,)      uint8   VTK cell types
        CellData/NAME            (M,) or (M, k)    per part (cell data belong to the topology)
        Points                   (P, 3)    float64 every step's points, one step after the other
        PointData/NAME           (P,) or (P, k)    every step's, in the same rows as Points
        Steps                    attr NSteps = s
            Values               (s,)      float64 the frame times [s] (the one appended to per frame;
                                                   the offsets below are written ahead, in blocks)
            PartOffsets          (s,)      int64   the part of step i
            NumberOfParts        (s,)      int64   = 1
            PointOffsets         (s,)      int64   first row of step i in Points (and PointData)
            CellOffsets          (s, 1)    int64   first cell of step i's part (in Types, CellData)
            ConnectivityIdOffsets (s, 1)   int64   first id of step i's part in Connectivity

(A reader finds step i's offsets at ``Offsets[CellOffsets[i] + PartOffsets[i]]``: each part stores
one offset more than it has cells. Point data have no ``PointDataOffsets``: by the specification,
the geometry's offsets apply.) So the number of points and cells may change from step to step
(particles that enter or leave: a new part), and a structure's cells are written once. All
datasets are chunked and resizable; a step is written data first, then its ``Steps`` rows, then
``NSteps``, then the file is flushed: a run killed between frames leaves a file that reads back
with every step flushed before.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.h5column import Column as _Column
from gipsy_cosim.h5column import open_uncached
from gipsy_cosim.outdir import fresh

__all__ = ["VtkhdfSeries", "VERSION", "VTK_VERTEX", "VTK_LINE", "VTK_POLY_LINE", "VTK_TRIANGLE"]

VERSION = (2, 0)
VTK_VERTEX, VTK_LINE, VTK_POLY_LINE, VTK_TRIANGLE = 1, 3, 4, 5

_COUNTS = ("NumberOfPoints", "NumberOfCells", "NumberOfConnectivityIds")
_TOPOLOGY = ("Connectivity", "Offsets", "Types")
_STEPS = ("Values", "PartOffsets", "NumberOfParts", "PointOffsets", "CellOffsets", "ConnectivityIdOffsets")
_AHEAD = 256  # steps whose offsets are written ahead, while the part stays (see VtkhdfSeries.append)


def _frozen(a: Any) -> bool:
    """Whether ``a`` is a read-only numpy array that owns its data (its values cannot change later)."""
    return isinstance(a, np.ndarray) and not a.flags.writeable and a.base is None


class VtkhdfSeries:
    """One ``.vtkhdf`` file: an unstructured grid per frame (rank 0 only; see the module docstring).

    Args:
        path: the file (created fresh: an existing entry of that name is replaced).
        point_fields: name -> (components, numpy dtype) of each point array.
        cell_fields: the same for cell arrays (given with the cells: constant while they are).
        rows: expected points per step, for the chunk size.
    """

    def __init__(
        self,
        path: Path,
        point_fields: dict[str, tuple[int, Any]],
        cell_fields: dict[str, tuple[int, Any]] | None = None,
        rows: int = 64,
    ) -> None:
        import h5py

        self.path = Path(path)
        self.point_fields = dict(point_fields)
        self.cell_fields = dict(cell_fields or {})
        # the default (earliest) file format: the 1.10 one appends faster, but its superblock marks
        # the file open for writing, and after a kill HDF5 refuses to open it until h5clear is run
        f = self.f = h5py.File(fresh(self.path), "x")
        root = f.create_group("VTKHDF")
        root.attrs["Version"] = np.array(VERSION, dtype=np.int64)
        root.attrs["Type"] = np.bytes_("UnstructuredGrid")  # fixed-length ASCII, as VTK expects
        chunk = int(min(max(rows, 64), 1 << 16))

        def make(g: Any, name: str, comps: int, dtype: Any, ch: int = chunk, two_d: bool = False) -> None:
            shape = (0, comps) if comps > 1 or two_d else (0,)
            g.create_dataset(name, shape=shape, maxshape=(None, *shape[1:]), dtype=dtype,
                             chunks=(ch, *shape[1:]))

        for name in _COUNTS:
            make(root, name, 1, np.int64, 64)
        make(root, "Points", 3, np.float64)
        make(root, "Connectivity", 1, np.int64)
        make(root, "Offsets", 1, np.int64)
        make(root, "Types", 1, np.uint8)
        pd, cd = root.create_group("PointData"), root.create_group("CellData")
        for name, (comps, dtype) in self.point_fields.items():
            make(pd, name, comps, dtype)
        for name, (comps, dtype) in self.cell_fields.items():
            make(cd, name, comps, dtype)
        steps = root.create_group("Steps")
        steps.attrs["NSteps"] = np.int64(0)
        make(steps, "Values", 1, np.float64, 256)
        for name in _STEPS[1:4]:
            make(steps, name, 1, np.int64, 256)
        for name in _STEPS[4:]:  # (NSteps, NTopologies): one topology in an unstructured grid
            make(steps, name, 1, np.int64, 256, two_d=True)
        f.flush()
        self._open(part=None)

    def _open(self, part: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> None:
        """Take the datasets' handles and lengths; ``part``: the topology of the last step, if any."""
        import h5py

        root = self.f["VTKHDF"]
        names = [*_COUNTS, *_TOPOLOGY, "Points"]
        names += [f"PointData/{k}" for k in self.point_fields] + [f"CellData/{k}" for k in self.cell_fields]
        names += ["Steps/Values"]
        self._c = {name: _Column(open_uncached(root, name)) for name in names}
        self._ahead = {name: root["Steps/" + name] for name in _STEPS[1:]}
        self._nsteps = h5py.h5a.open(root["Steps"].id, b"NSteps")
        self._nsteps_buf = np.zeros((), dtype=np.int64)
        self._point_cols = [(k, self._c[f"PointData/{k}"], comps)
                            for k, (comps, _) in self.point_fields.items()]
        self._given: tuple[Any, ...] = (None, None, None)  # the cell arrays of the last step, if read-only
        self.steps = int(root["Steps"].attrs["NSteps"])
        self._filled = self.steps  # the step offsets are written up to here
        self._part = part

    def append(
        self,
        t: float,
        points: np.ndarray,
        connectivity: np.ndarray,
        offsets: np.ndarray,
        types: np.ndarray,
        point_data: dict[str, np.ndarray],
        cell_data: dict[str, np.ndarray] | None = None,
    ) -> None:
        """Append the grid at time ``t`` and flush.

        ``connectivity`` holds point ids local to this step; ``offsets`` (cells + 1) the start of each
        cell in it and its end; ``point_data``/``cell_data`` every field named at construction. Cells
        equal to the last step's (and their cell data) are not written again; read-only arrays that
        own their data, given again as the same objects, are taken as those cells without comparing
        them (a structure's, every frame: do not make them writeable again and change them).
        """
        c = self._c
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        n_p = pts.shape[0]
        last = self._part
        # the cells given as the last step's objects (a structure's, every frame): not compared again
        given = self._given
        same = kept = (last is not None and self._n_points == n_p and given[0] is connectivity
                       and given[1] is offsets and given[2] is types)
        if not same:
            conn = np.asarray(connectivity, dtype=np.int64).ravel()
            offs = np.asarray(offsets, dtype=np.int64).ravel()
            typ = np.asarray(types, dtype=np.uint8).ravel()
            n_c, n_i = typ.shape[0], conn.shape[0]
            if offs.shape[0] != n_c + 1 or offs[0] != 0 or offs[-1] != n_i:
                raise ValueError(f"offsets: given {offs.shape[0]} values ending at {offs[-1]}, expected "
                                 f"{n_c + 1} from 0 to {n_i}")
            same = (last is not None and self._n_points == n_p and np.array_equal(last[0], conn)
                    and np.array_equal(last[2], typ) and np.array_equal(last[1], offs))
        p0 = c["Points"].n
        c["Points"].extend(pts)
        for name, col, comps in self._point_cols:
            col.extend(np.asarray(point_data[name]).reshape(n_p, comps))
        if not same:  # a new part: these cells, their counts and cell data
            self._part = (conn.copy(), offs.copy(), typ.copy())
            self._cells_at = (c["Types"].n, c["Connectivity"].n, c["NumberOfPoints"].n)
            c["Connectivity"].extend(conn)
            c["Offsets"].extend(offs)
            c["Types"].extend(typ)
            for name, (comps, _) in self.cell_fields.items():
                c["CellData/" + name].extend(np.asarray((cell_data or {})[name]).reshape(n_c, comps))
            for name, k in zip(_COUNTS, (n_p, n_c, n_i), strict=True):
                c[name].extend([k])
            self._n_points = n_p
        if not kept:  # identity only for arrays that cannot change in place unseen: read-only ones
            self._given = tuple(a if _frozen(a) else None for a in (connectivity, offsets, types))
        s = self.steps
        if not same or s >= self._filled:
            self._write_ahead(s, p0, n_p)
        c["Steps/Values"].append_row(t)
        self.steps += 1
        self._nsteps_buf[()] = self.steps
        self._nsteps.write(self._nsteps_buf)
        self.f.flush()

    def _write_ahead(self, s: int, p0: int, n_p: int) -> None:
        """Write the offsets of steps s .. s + _AHEAD - 1 as they will be while the part stays.

        A step of the same part as the last adds ``n_p`` points and nothing else, so its offsets are
        known in advance: writing them in blocks leaves two datasets per frame to append to
        (``Values`` and the points), not six. Rows past ``NSteps`` are not read (``Values`` alone is
        read whole, and it is kept exact); a new part rewrites them from its first step.
        """
        cell0, conn0, part = self._cells_at
        rows = np.arange(_AHEAD, dtype=np.int64)
        for ds in self._ahead.values():
            if ds.shape[0] < s + _AHEAD:
                ds.resize(s + _AHEAD, axis=0)
        self._ahead["PartOffsets"][s : s + _AHEAD] = np.full(_AHEAD, part)
        self._ahead["NumberOfParts"][s : s + _AHEAD] = np.ones(_AHEAD, dtype=np.int64)
        self._ahead["PointOffsets"][s : s + _AHEAD] = p0 + n_p * rows
        self._ahead["CellOffsets"][s : s + _AHEAD] = np.full((_AHEAD, 1), cell0)
        self._ahead["ConnectivityIdOffsets"][s : s + _AHEAD] = np.full((_AHEAD, 1), conn0)
        self._filled = s + _AHEAD

    def close(self) -> None:
        """Close the file, the offsets written ahead cut to the steps (idempotent)."""
        if self.f is not None:
            try:
                for ds in self._ahead.values():
                    ds.resize(self.steps, axis=0)
                self._nsteps.close()
                self.f.close()
            finally:
                self.f = None  # type: ignore[assignment]
                self._c = {}

    @classmethod
    def reopen(cls, path: Path, steps: int) -> VtkhdfSeries:
        """Continue ``path`` after its first ``steps`` steps (a restart): later steps are cut off."""
        import h5py

        self = cls.__new__(cls)
        self.path = Path(path)
        self.f = h5py.File(self.path, "r+")
        root = self.f["VTKHDF"]
        st = root["Steps"]
        have = int(st.attrs["NSteps"])
        if have < steps:
            self.f.close()
            raise ValueError(f"{path} holds {have} steps, fewer than the checkpoint's {steps}")
        comps = lambda g: {k: (1 if v.ndim == 1 else v.shape[1], v.dtype) for k, v in g.items()}  # noqa: E731
        self.point_fields, self.cell_fields = comps(root["PointData"]), comps(root["CellData"])
        self._open(part=None)
        c = self._c
        cut = {"Steps/Values": steps}
        for ds in self._ahead.values():
            ds.resize(steps, axis=0)
        if steps:
            s = steps - 1
            part = int(st["PartOffsets"][s])
            n_p, n_c, n_i = (int(root[k][part]) for k in _COUNTS)
            cell0, conn0 = int(st["CellOffsets"][s, 0]), int(st["ConnectivityIdOffsets"][s, 0])
            end_p = int(st["PointOffsets"][s]) + n_p
            cut |= {name: part + 1 for name in _COUNTS}
            cut |= {"Connectivity": conn0 + n_i, "Offsets": cell0 + part + n_c + 1, "Types": cell0 + n_c}
            cut |= {"Points": end_p} | {f"PointData/{k}": end_p for k in self.point_fields}
            cut |= {f"CellData/{k}": cell0 + n_c for k in self.cell_fields}
            o0 = cell0 + part  # each part has one offset more than cells
            self._part = (root["Connectivity"][conn0 : conn0 + n_i], root["Offsets"][o0 : o0 + n_c + 1],
                          root["Types"][cell0 : cell0 + n_c])
            self._cells_at, self._n_points = (cell0, conn0, part), n_p
        else:
            cut |= {name: 0 for name in c}
        for name, n in cut.items():
            c[name].cut(n)
        self.steps = self._filled = steps
        self._nsteps.write(np.array(steps, dtype=np.int64))
        self.f.flush()
        return self
