# SPDX-License-Identifier: GPL-3.0-or-later
"""Results of a run: ``DIR/results.h5`` and ParaView time series (``DIR/paraview/*.pvd``).

Layout of ``results.h5`` (n = frames, p = particles, k = nodes of a structure)::

    /time                                (n,)        [s]
    /particles/id                        (p,)        LIGGGHTS atom ids
    /particles/radius                    (p,)        [m]
    /particles/position                  (n, p, 3)   [m]
    /particles/velocity                  (n, p, 3)   [m/s]
    /structures/NAME/reference_position  (k, 3)      [m]
    /structures/NAME/displacement        (n, k, 3)   [m]
    /structures/NAME/velocity            (n, k, 3)   [m/s]
    /structures/NAME/rotation            (n, k, 3)   [rad] rotation vector from the reference
                                                     orientation (axis x angle, angle <= pi)
    /structures/NAME/load_factor         (n,)        [-] path following only (arc_length)
    /structures/NAME/contact_force       (n, 3)      total interface force on the structure [N]
    /energy/kinetic_particles, kinetic_structures, strain, contact, external_work, dissipated,
            interface_work, interface_work_dem, injected     (n,)        [J]
    /structures/NAME/node, cells, cell  node indices, connectivity (line | triangle)
    /history/time, step, NAME/contact_force  every coupling step (:mod:`gipsy_cosim.stephistory`)
    /probes/NAME/FIELD                 every coupling step (:mod:`gipsy_cosim.probes`)

Dimension scales name the axes (:mod:`gipsy_cosim.h5scales`).

``interface_work`` is the work of the interface loads on the structures as they received them
(the manager's books), ``interface_work_dem`` the same work as the DEM engine books it (contact
forces times surface velocities, step by step); their difference is the staggering's share.

``/energy/injected`` is the energy the coupling scheme put in (or took out, if negative): the
total (kinetic + strain + contact + dissipated - external work) minus its initial value; NaN when
an engine does not report a term. Root attributes: ``gipsy_version``, ``liggghts_version``,
``dolfinx_version``, ``scene_yaml`` (the scene as it was run), ``timing_<stage>`` [s] and
``timings`` (JSON), ``steps``, ``dt``.

Every dataset has a ``units`` attribute (SI; ``1`` for numbers without a unit). ``rotation`` is
written for the structures whose engine gives rotations (beams: the cross-section's; shells: the
director's): the rotation vector of the rotation from the reference to the current orientation
at each node, as its principal value (a rotation by more than pi reads as the equivalent one of
less than pi about the opposite axis).

Only rank 0 writes; the caller passes global (gathered) arrays in a fixed order. The file is
flushed at every frame, so a killed run keeps every frame written before.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import OutputError
from gipsy_cosim.h5column import Column, open_uncached
from gipsy_cosim.h5scales import label_axes
from gipsy_cosim.outdir import fresh, fresh_dir, open_fresh
from gipsy_cosim.stephistory import PER_STEP_GROUPS, StepHistory, existing_series

__all__ = ["ResultsWriter", "ENERGY_TERMS", "write_vtu"]

RESERVE = 256 << 10  # bytes kept free for closing results.h5 (its timings and metadata)
ROOM_RECHECK = 0.5  # seconds between two looks at the free space, at most (see ResultsWriter._room)
FRAME_CHUNK = 16 << 10  # bytes of a chunk of a per-frame array, at most (unless one frame is more)


def frame_rows(values: int) -> int:
    """Frames per chunk of a per-frame array of ``values`` float64 per frame (1 to 16).

    A chunk of one frame each costs a chunk allocation and an index entry per frame and array (on
    case 6.1, 7 arrays: ~100 us a frame); 16 frames per chunk of small arrays spread that, and a
    chunk stays at most FRAME_CHUNK bytes (a large array keeps one frame per chunk). The values
    in the file are the same either way.
    """
    return int(max(1, min(16, FRAME_CHUNK // (8 * max(values, 1)))))

ENERGY_TERMS = (
    "kinetic_particles",
    "kinetic_structures",
    "strain",
    "contact",
    "external_work",
    "dissipated",
    "interface_work",
    "interface_work_dem",
    "injected",
)


def _vtk_type(cell: str) -> int:
    return {"vertex": 1, "line": 3, "triangle": 5}[cell]


def _ascii(values: np.ndarray, fmt: str) -> str:
    """Space-separated values, one ``%`` formatting of the whole array (``fmt`` per value)."""
    flat = values.ravel().tolist()
    if not flat:
        return ""
    return " ".join([fmt] * len(flat)) % tuple(flat)


def write_vtu(
    path: Path, points: np.ndarray, cells: tuple[str, np.ndarray] | None, point_data: dict[str, np.ndarray]
) -> None:
    """Write an ASCII VTK unstructured grid (points, one cell type, point data)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    n = pts.shape[0]
    if cells is None:
        kind, conn = "vertex", np.arange(n).reshape(-1, 1)
    else:
        kind, conn = cells
        conn = np.asarray(conn, dtype=np.int64)
    nper = conn.shape[1]
    offsets = nper * np.arange(1, conn.shape[0] + 1)
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">',
        "<UnstructuredGrid>",
        f'<Piece NumberOfPoints="{n}" NumberOfCells="{conn.shape[0]}">',
        "<PointData>",
    ]
    for name, val in point_data.items():
        v = np.asarray(val, dtype=float).reshape(n, -1)
        lines.append(
            f'<DataArray type="Float64" Name="{name}" NumberOfComponents="{v.shape[1]}" format="ascii">'
        )
        lines.append(_ascii(v, "%.9g"))
        lines.append("</DataArray>")
    lines += [
        "</PointData>",
        "<Points>",
        '<DataArray type="Float64" NumberOfComponents="3" format="ascii">',
        _ascii(pts, "%.9g"),
        "</DataArray>",
        "</Points>",
        "<Cells>",
        '<DataArray type="Int64" Name="connectivity" format="ascii">',
        _ascii(conn, "%d"),
        "</DataArray>",
        '<DataArray type="Int64" Name="offsets" format="ascii">',
        _ascii(offsets, "%d"),
        "</DataArray>",
        '<DataArray type="UInt8" Name="types" format="ascii">',
        " ".join([str(_vtk_type(kind))] * conn.shape[0]),
        "</DataArray>",
        "</Cells>",
        "</Piece>",
        "</UnstructuredGrid>",
        "</VTKFile>",
    ]
    with open_fresh(path) as fh:
        fh.write("\n".join(lines) + "\n")


class _Pvd:
    """A ParaView collection, valid after every frame.

    The file is written whole at its first entry (and after a restart's cut); each later entry is
    written in place over the closing tags, followed by them again, through the handle kept open.
    The file only grows: it is never truncated and rewritten, which on ext4 forces the data to
    disk at each close (``auto_da_alloc``) and cost milliseconds per frame.
    """

    _HEAD = '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n'
    _TAIL = "</Collection>\n</VTKFile>\n"

    def __init__(self, path: Path) -> None:
        self.path = path
        self.entries: list[tuple[float, str]] = []
        self._fh: Any = None
        self._end = 0  # byte offset of the closing tags

    @staticmethod
    def _line(t: float, file: str) -> str:
        return f'<DataSet timestep="{t:.9g}" part="0" file="{file}"/>\n'

    def add(self, t: float, file: str) -> None:
        self.entries.append((t, file))
        if self._fh is None:
            body = self._HEAD + "".join(self._line(tt, f) for tt, f in self.entries)
            self._fh = open_fresh(self.path, "wb")  # kept open until close()
            data = body.encode()
            self._end = len(data)
            self._fh.write(data + self._TAIL.encode())
        else:
            data = self._line(t, file).encode()
            self._fh.seek(self._end)
            self._fh.write(data + self._TAIL.encode())
            self._end += len(data)
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


class ResultsWriter:
    """Writes frames to ``results.h5`` and ParaView files (rank 0 only; others do nothing)."""

    def __init__(self, out_dir: Path, rank: int = 0, paraview: bool = True) -> None:
        self.dir = Path(out_dir)
        self.rank = rank
        self.paraview = paraview
        self.h5: Any = None
        self.n = 0
        self._pvd: dict[str, _Pvd] = {}
        self._cells: dict[str, tuple[str, np.ndarray] | None] = {}
        self._handles: dict[str, Column] = {}  # the frame datasets appended to
        self._particles = False  # the file has /particles
        self._refs: dict[str, np.ndarray] = {}
        self.history: StepHistory | None = None  # the per-step series (gipsy_cosim.stephistory)
        self.extra_room = 0  # bytes per frame that other writers (ParaView) add after each frame
        # bytes the next frames may use without a look at the disk, and until when (see _room)
        self._spare, self._recheck = 0, 0.0
        self._frame_room: int | None = None  # a frame's bytes at the last look (see _room)

    @property
    def path(self) -> Path:
        """The HDF5 file."""
        return self.dir / "results.h5"

    def open(
        self,
        attrs: dict[str, Any],
        particles: dict[str, np.ndarray] | None,
        structures: dict[str, dict[str, Any]],
        history: dict[str, tuple[int, str]] | None = None,
    ) -> None:
        """Create the file and its fixed-size datasets.

        Args:
            attrs: root attributes (versions, scene_yaml, ...).
            particles: ``id`` and ``radius`` of all particles, or None without DEM.
            structures: per structure ``reference_position`` (k, 3), optional ``cells``
                (``("line" | "triangle", connectivity)``) for ParaView, and the flags
                ``rotation`` and ``load_factor`` (write those datasets; their frames must give them),
                and ``attrs`` for the structure's group (mesh file and its SHA-256, kind).
            history: the per-step series besides time and step (path -> (values per row, unit);
                :mod:`gipsy_cosim.stephistory`), rows given by :meth:`step`.
        """
        if self.rank != 0:
            return
        import h5py

        self.dir.mkdir(parents=True, exist_ok=True)
        f = h5py.File(fresh(self.path), "x")  # a new file: never through a planted link
        self.h5 = f
        self._handles = {}
        self._particles = particles is not None
        for k, v in attrs.items():
            f.attrs[k] = v
        f.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,)).attrs["units"] = "s"
        if particles is not None:
            g = f.create_group("particles")
            g.create_dataset("id", data=np.asarray(particles["id"], dtype=np.int64)).attrs["units"] = "1"
            g.create_dataset("radius", data=np.asarray(particles["radius"], dtype=float)).attrs["units"] = "m"
            p = len(particles["id"])
            for name, unit in (("position", "m"), ("velocity", "m/s")):
                g.create_dataset(
                    name, shape=(0, p, 3), maxshape=(None, p, 3), dtype="f8",
                    chunks=(frame_rows(3 * p), max(p, 1), 3),
                ).attrs["units"] = unit
        sg = f.create_group("structures")
        for name, info in structures.items():
            g = sg.create_group(name)
            ref = np.asarray(info["reference_position"], dtype=float)
            g.create_dataset("reference_position", data=ref).attrs["units"] = "m"
            k = ref.shape[0]
            fields = [("displacement", "m"), ("velocity", "m/s")]
            if info.get("rotation"):
                fields.append(("rotation", "rad"))
            for ds, unit in fields:
                g.create_dataset(
                    ds, shape=(0, k, 3), maxshape=(None, k, 3), dtype="f8", chunks=(frame_rows(3 * k), k, 3)
                ).attrs["units"] = unit
            g.create_dataset(
                "contact_force", shape=(0, 3), maxshape=(None, 3), dtype="f8", chunks=(256, 3)
            ).attrs["units"] = "N"
            if info.get("load_factor"):
                g.create_dataset(
                    "load_factor", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,)
                ).attrs["units"] = "1"
            self._cells[name] = info.get("cells")
            if info.get("cells") is not None:  # connectivity: node indices per line or triangle
                kind, conn = info["cells"]
                c = g.create_dataset("cells", data=np.asarray(conn, dtype=np.int64))
                c.attrs["units"] = "1"
                c.attrs["cell_type"] = kind
            for key, value in (info.get("attrs") or {}).items():
                g.attrs[key] = value
        eg = f.create_group("energy")
        for term in ENERGY_TERMS:
            ds = eg.create_dataset(term, shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
            ds.attrs["units"] = "J"
        label_axes(f)
        self.history = StepHistory(f, history or {})
        f.flush()
        if self.paraview:
            fresh_dir(self.dir / "paraview")  # a real folder, not a planted link
            if particles is not None:
                self._pvd["particles"] = _Pvd(self.dir / "paraview" / "particles.pvd")
            for name in structures:
                self._pvd[name] = _Pvd(self.dir / "paraview" / f"{name}.pvd")

    def reopen(
        self,
        frames: int,
        pvd: dict[str, list[tuple[float, str]]] | None = None,
        cells: dict[str, tuple[str, np.ndarray] | None] | None = None,
        t: float | None = None,
    ) -> None:
        """Continue an existing ``results.h5`` (a restart) after its first ``frames`` frames.

        Frames written after the checkpoint the run restarts from are cut off first, so the file
        never mixes two runs' frames; later frames are appended to it.
        """
        if self.rank != 0:
            return
        import h5py

        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no results file to continue")
        f = h5py.File(self.path, "a")
        self.h5 = f
        self._handles = {}  # made after the cut below, from the file's rows
        self._particles = "particles" in f
        have = f["time"].shape[0]
        if have < frames:
            f.close()
            self.h5 = None
            raise ValueError(f"{self.path} holds {have} frames, fewer than the checkpoint's {frames}")

        def cut(name: str, obj: Any) -> None:
            per_step = name.split("/")[0] in PER_STEP_GROUPS
            if isinstance(obj, h5py.Dataset) and obj.maxshape and obj.maxshape[0] is None and not per_step:
                obj.resize(frames, axis=0)

        f.visititems(cut)
        if "history" in f:  # the per-step rows after the restart's time go too
            self.history = StepHistory(f, existing_series(f))
            if t is not None:
                self.history.cut_after(t)
        f.flush()
        self.n = frames
        if self.paraview:
            fresh_dir(self.dir / "paraview")  # a real folder, not a planted link
            names = ["particles"] if "particles" in f else []
            names += list(f["structures"])
            for name in names:
                p = self._pvd[name] = _Pvd(self.dir / "paraview" / f"{name}.pvd")
                p.entries = list((pvd or {}).get(name, []))[:frames]
            for name in f["structures"]:
                self._cells[name] = (cells or {}).get(name)
        self.attrs_restarts = int(f.attrs.get("restarts", 0)) + 1
        f.attrs["restarts"] = self.attrs_restarts

    def _ds(self, name: str) -> Column:
        """The frame dataset ``name``, appended to through whole-chunk writes (:mod:`~gipsy_cosim.h5column`).

        The same file as ``ds.resize(n + 1, axis=0); ds[-1] = value``: a hyperslab write per
        dataset cost ~45 us (16 datasets per frame of case 6.1) and kept the rows in HDF5's chunk
        cache for the flush to write; a direct chunk write costs a few.
        """
        col = self._handles.get(name)
        if col is None:
            col = self._handles[name] = Column(open_uncached(self.h5, name))
        return col

    def _room(
        self, particles: dict[str, np.ndarray] | None, structures: dict[str, dict[str, np.ndarray]]
    ) -> None:
        """Refuse a frame the file system has no room for, before any byte of it is written.

        A write that fails half-way can leave HDF5's metadata inconsistent (the file no longer
        opens); so the next frame is started only with room for it (its HDF5 rows and, with
        ParaView, its ASCII files at 25 bytes per value, twice over) and ``RESERVE`` more for
        closing the file. Raises OutputError.

        The file system is asked (``statvfs``, tens of microseconds) at most every ROOM_RECHECK
        seconds while half its surplus at the last look covers the frames since: this writer's own
        frames cannot fill it in between; another process filling the disk meanwhile is the race a
        look before every frame has too (a failed write is reported, the frames before kept).
        """
        now = time.monotonic()
        frame = self._frame_room
        if frame is not None and frame <= self._spare and now < self._recheck:
            self._spare -= frame  # a frame's bytes as at the last look (the datasets fix the shapes)
            return
        values = sum(np.size(p) for k, p in (particles or {}).items() if k in ("position", "velocity"))
        values += sum(np.size(v) for s in structures.values() for v in s.values())
        vtu = 25 * (values + 2 * sum(np.size(p) for p in (particles or {}).values())) if self.paraview else 0
        # a frame that starts a chunk of several frames allocates it whole: FRAME_CHUNK per array
        chunks = FRAME_CHUNK * (2 * (particles is not None) + 3 * len(structures))
        frame = self._frame_room = 2 * (8 * (values + len(ENERGY_TERMS) + 1) + vtu + self.extra_room + chunks)
        need = frame + RESERVE
        st = os.statvfs(self.dir)
        free = st.f_bavail * st.f_frsize
        self._spare, self._recheck = (free - need) // 2, now + ROOM_RECHECK
        if free < need:
            raise OutputError(
                f"writing frame {self.n} to {self.dir}: given {free} bytes free on its file system, expected "
                f"at least {need}; the run stops here, and results.h5 keeps the {self.n} frames written"
            )

    def frame(
        self,
        t: float,
        particles: dict[str, np.ndarray] | None,
        structures: dict[str, dict[str, np.ndarray]],
        energy: dict[str, float],
    ) -> None:
        """Append one frame and flush (OutputError, with the file intact, if there is no room)."""
        if self.rank != 0:
            return
        self._room(particles, structures)
        try:
            self._write(t, particles, structures, energy)
        except OSError as exc:  # the disk filled meanwhile (another process), or went away
            raise OutputError(
                f"writing frame {self.n} to {self.dir}: given {type(exc).__name__}: {exc}, expected it "
                f"written; the run stops here, and results.h5 keeps the frames written before"
            ) from None
        self.n += 1

    def _write(
        self,
        t: float,
        particles: dict[str, np.ndarray] | None,
        structures: dict[str, dict[str, np.ndarray]],
        energy: dict[str, float],
    ) -> None:
        ds = self._ds
        ds("time").append_row(t)
        if particles is not None and self._particles:
            ds("particles/position").append_row(particles["position"])
            ds("particles/velocity").append_row(particles["velocity"])
        for name, s in structures.items():
            for key in ("displacement", "velocity", "contact_force", "rotation", "load_factor"):
                v = s.get(key)
                if v is not None:
                    ds(f"structures/{name}/{key}").append_row(v)
        for term in ENERGY_TERMS:
            ds(f"energy/{term}").append_row(float(energy.get(term, np.nan)))
        if self.history is not None:
            self.history.flush()
        self.h5.flush()
        if self.paraview:
            self._paraview(t, particles, structures)

    def step(self, t: float, step: int, values: dict[str, np.ndarray]) -> None:
        """One row of the per-step history (buffered; written with the next frame or flush)."""
        if self.rank == 0 and self.history is not None:
            self.history.add(t, step, values)

    def steps(self, t: np.ndarray, steps: np.ndarray, values: dict[str, np.ndarray]) -> None:
        """Rows of the per-step history at once: times (m,), step indices (m,), each series (m, width)."""
        if self.rank == 0 and self.history is not None:
            self.history.add_rows(t, steps, values)

    def set_attrs(self, path: str, attrs: dict[str, Any]) -> None:
        """Attributes of the group or dataset ``path`` (created as a group if absent)."""
        if self.rank == 0 and self.h5 is not None:
            obj = self.h5[path] if path in self.h5 else self.h5.create_group(path)
            for k, v in attrs.items():
                obj.attrs[k] = v

    def flush_history(self) -> None:
        """Write the buffered per-step rows now and flush the file (a checkpoint calls it)."""
        if self.rank == 0 and self.history is not None and self.h5 is not None:
            self.history.flush()
            self.h5.flush()

    def _paraview(
        self, t: float, particles: dict[str, np.ndarray] | None, structures: dict[str, dict[str, np.ndarray]]
    ) -> None:
        pv = self.dir / "paraview"
        if particles is not None and "particles" in self._pvd:
            file = f"particles_{self.n:06d}.vtu"
            write_vtu(
                pv / file,
                particles["position"],
                None,
                {"radius": particles["radius"], "velocity": particles["velocity"]},
            )
            self._pvd["particles"].add(t, file)
        for name, s in structures.items():
            ref = self._refs.get(name)
            if ref is None:
                ref = self._refs[name] = np.asarray(self.h5[f"structures/{name}/reference_position"])
            file = f"{name}_{self.n:06d}.vtu"
            data = {"displacement": s["displacement"], "velocity": s["velocity"]}
            if s.get("rotation") is not None:
                data["rotation"] = s["rotation"]
            write_vtu(pv / file, ref + s["displacement"], self._cells.get(name), data)
            self._pvd[name].add(t, file)

    def close(self, attrs: dict[str, Any] | None = None) -> None:
        """Write final attributes (timings) and close."""
        if self.rank != 0 or self.h5 is None:
            return
        h5, self.h5 = self.h5, None
        try:
            for pvd in self._pvd.values():
                pvd.close()
            if self.history is not None:
                self.history.flush()
            for k, v in (attrs or {}).items():
                h5.attrs[k] = v
            h5.flush()
        except OSError:
            pass  # no room for the timings (a full disk): the frames are flushed already
        finally:
            try:
                h5.close()
            except OSError:
                pass


def timing_attrs(seconds: dict[str, float]) -> dict[str, Any]:
    """Root attributes for the stage timings."""
    out: dict[str, Any] = {f"timing_{k}": float(v) for k, v in seconds.items()}
    out["timings"] = json.dumps({k: float(v) for k, v in seconds.items()})
    return out
