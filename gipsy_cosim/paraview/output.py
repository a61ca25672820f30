# SPDX-License-Identifier: GPL-3.0-or-later
"""ParaView output of a run: one VTKHDF time series per kind of object, written as the run goes.

``DIR/paraview/`` holds (each file one :class:`~gipsy_cosim.paraview.vtkhdf.VtkhdfSeries`):

- ``particles.vtkhdf``: a vertex per particle at its centre; point data ``id``, ``radius`` [m],
  ``velocity`` [m/s], ``spin`` (angular velocity) [rad/s], ``force`` (the total force of the last
  DEM step: contacts, walls, gravity, drag) [N]. Particles that left the domain are not written,
  so the number of points may change from frame to frame.
- ``NAME.vtkhdf`` per structure (``structure_NAME.vtkhdf`` if NAME is particles or walls), in its
  deformed position: a beam's axis as one polyline through
  its nodes (point data ``section_radius`` [m] for the tube filter, ``displacement`` [m],
  ``velocity`` [m/s], ``rotation`` [rad] rotation vector, ``contact_force`` [N] the interface force
  at each node); a shell's mid-surface as the 4 linear sub-triangles of each 6-node triangle, on
  all 6 nodes (``displacement``, ``velocity``, ``rotation`` of the director, ``contact_force`` the
  consistent nodal forces, summed over the contact faces, ``thickness`` [m]). Linear sub-triangles,
  not VTK's quadratic triangle: they are the triangulation LIGGGHTS touches, every filter handles
  them, and the point data sit on every node either way.
- ``walls.vtkhdf``: every wall as triangles at its current place: a plane as the patch of the
  domain's cross-section, an STL wall as its triangles; point data ``velocity``, cell data ``wall``
  (the index in ``dem.walls``).

Everything read here comes from the engines at the frame: the particle snapshot of the step, one
extra gather for the particle forces, the nodes the results file gets, the coupling buffers for
the nodal forces. Collective: every rank calls :meth:`ParaviewOutput.open`/``frame``; rank 0 writes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from gipsy_cosim.errors import OutputError
from gipsy_cosim.outdir import fresh_dir
from gipsy_cosim.paraview.vtkhdf import VTK_LINE, VTK_POLY_LINE, VTK_TRIANGLE, VTK_VERTEX, VtkhdfSeries

__all__ = ["ParaviewOutput", "DemParaviewData"]

F8, I8 = np.float64, np.int64


@runtime_checkable
class DemParaviewData(Protocol):
    """What a DEM engine offers ParaView beyond :class:`gipsy_cosim.protocol.DemEngine`."""

    def particle_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(ids, force (p, 3) [N]) in id order (collective)."""

    def wall_surfaces(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(name, triangles (m, 3, 3) [m] at t = 0, velocity [m/s]) of every wall, in scene order."""


def _cells(kind: str, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(connectivity, offsets, types) of a structure's cells; a chain of segments becomes a polyline."""
    c = np.asarray(cells, dtype=I8)
    if kind == "line" and len(c) and np.array_equal(c[:, 0], c[:, 1] - 1) and np.array_equal(
        c[1:, 0], c[:-1, 1]
    ):
        conn = np.concatenate([c[:, 0], c[-1:, 1]])
        return conn, np.array([0, len(conn)], dtype=I8), np.array([VTK_POLY_LINE], dtype=np.uint8)
    vtk = {"vertex": VTK_VERTEX, "line": VTK_LINE, "triangle": VTK_TRIANGLE}.get(kind)
    if vtk is None or c.ndim != 2:  # cells of a kind VTK has no linear cell for: the nodes alone
        return np.arange(0), np.zeros(1, dtype=I8), np.zeros(0, dtype=np.uint8)
    k = c.shape[1]
    return c.ravel(), k * np.arange(len(c) + 1, dtype=I8), np.full(len(c), vtk, dtype=np.uint8)


def _frozen_copy(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a`` that owns its data."""
    out = np.array(a)
    out.setflags(write=False)
    return out


def _frame_bytes(layout: dict[str, tuple[dict, dict, int]]) -> int:
    """Bytes one frame adds at most: 8 per value, the cells, a chunk of each offset dataset per series."""
    total = 0
    for pf, cf, rows in layout.values():
        comps = 3 + sum(c for c, _ in pf.values()) + sum(c for c, _ in cf.values())
        total += rows * (8 * comps + 8 * 3 + 8 + 1) + 16 * 2048
    return total


class _Structure:
    """The fixed part of one structure's series: reference, cells, constant fields."""

    def __init__(self, sim: Any, s: Any) -> None:
        n = s.nodes()
        self.name = s.name
        # its file: NAME.vtkhdf (structure_NAME.vtkhdf for a structure called particles or walls)
        self.stem = s.name if s.name not in ("particles", "walls") else f"structure_{s.name}"
        self.reference = np.asarray(n.reference_position, dtype=F8)
        # read-only copies: the series takes them, given again, as the same cells (no comparison)
        self.conn, self.offsets, self.types = (_frozen_copy(a) for a in _cells(*n.cells))
        k = len(self.reference)
        self.constant: dict[str, np.ndarray] = {}
        try:
            spec = sim.scene.structure(s.name)
        except KeyError:
            spec = None
        if n.cells[0] == "line" and hasattr(spec, "contact_radius"):
            # a circle's radius; a rectangle's contact radius (the spheres particles touch)
            self.constant["section_radius"] = np.full(k, float(spec.contact_radius))
        if n.cells[0] == "triangle" and hasattr(spec, "thickness"):
            self.constant["thickness"] = np.full(k, float(spec.thickness))
        self.rotation = n.rotation_vector is not None
        # coupling points: the nodes, or (a shell's contact faces) face after face in node order
        buf = sim.coupling.buffers.get(s.name)
        rows = 0 if buf is None else buf.force.shape[0]
        self.faces = rows // k if k and rows and rows % k == 0 else 0
        self.nodal_force = self.faces > 0

    def node_force(self, force: np.ndarray) -> np.ndarray:
        """The interface force at each node [N]: a shell's face forces summed over its faces."""
        return force.reshape(self.faces, -1, 3).sum(axis=0)

    def fields(self) -> dict[str, tuple[int, Any]]:
        out: dict[str, tuple[int, Any]] = {name: (1, F8) for name in self.constant}
        out |= {"displacement": (3, F8), "velocity": (3, F8)}
        if self.rotation:
            out["rotation"] = (3, F8)
        if self.nodal_force:
            out["contact_force"] = (3, F8)
        return out


class ParaviewOutput:
    """The VTKHDF series of a run (see the module docstring); does nothing when not ``enabled``."""

    def __init__(self, out_dir: Path, rank: int = 0, enabled: bool = True) -> None:
        self.dir = Path(out_dir) / "paraview"
        self.rank = rank
        self.enabled = enabled
        self.series: dict[str, VtkhdfSeries] = {}
        self._structs: list[_Structure] = []
        self._walls: list[tuple[str, np.ndarray, np.ndarray]] = []
        self._dem: DemParaviewData | None = None
        self._vertex_cells: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.frame_bytes = 0  # at most, per frame (results.h5's room check reserves it)

    # ------------------------------------------------------------------ opening
    def _plan(self, sim: Any) -> None:
        dem = sim.dem
        self._dem = dem if isinstance(dem, DemParaviewData) else None
        self._walls = [] if self._dem is None else self._dem.wall_surfaces()
        self._structs = [_Structure(sim, s) for s in sim.structures]

    def _layout(self, sim: Any) -> dict[str, tuple[dict, dict, int]]:
        """File stem -> (point fields, cell fields, rows per step)."""
        out: dict[str, tuple[dict, dict, int]] = {}
        if sim.dem is not None:
            pf = {"id": (1, I8), "radius": (1, F8), "velocity": (3, F8), "spin": (3, F8)}
            if self._dem is not None:
                pf["force"] = (3, F8)
            n = sim.particle_frame().arrays["id"].shape[0]
            out["particles"] = (pf, {}, n)
        for st in self._structs:
            out[st.stem] = (st.fields(), {}, len(st.reference))
        if self._walls:
            rows = sum(3 * len(t) for _, t, _ in self._walls)
            out["walls"] = ({"velocity": (3, F8)}, {"wall": (1, I8)}, rows)
        return out

    def open(self, sim: Any) -> None:
        """Create the files (collective: reads every structure's nodes once)."""
        if not self.enabled:
            return
        self._plan(sim)
        layout = self._layout(sim)
        self.frame_bytes = _frame_bytes(layout)
        if self.rank != 0:
            return
        fresh_dir(self.dir)
        for stem, (pf, cf, rows) in layout.items():
            self.series[stem] = VtkhdfSeries(self.dir / f"{stem}.vtkhdf", pf, cf, rows)

    def reopen(self, sim: Any, frames: int) -> None:
        """Continue the files of a restarted run after their first ``frames`` frames (collective)."""
        if not self.enabled:
            return
        self._plan(sim)
        layout = self._layout(sim)
        self.frame_bytes = _frame_bytes(layout)
        if self.rank != 0:
            return
        fresh_dir(self.dir)
        for stem in layout:
            path = self.dir / f"{stem}.vtkhdf"
            if path.is_file():
                self.series[stem] = VtkhdfSeries.reopen(path, frames)

    # ------------------------------------------------------------------ frames
    def frame(self, sim: Any, structs: dict[str, dict[str, Any]]) -> None:
        """Append the frame at ``sim.time`` (collective); ``structs``: the nodes results.h5 got."""
        if not self.enabled:
            return
        forces = None if self._dem is None else self._dem.particle_forces()
        if self.rank != 0:
            return
        try:
            self._write(float(sim.time), sim, structs, forces)
        except OSError as exc:  # a full disk, or the folder went away
            raise OutputError(
                f"writing a ParaView frame to {self.dir}: given {type(exc).__name__}: {exc}, expected it "
                "written; the run stops here, and the .vtkhdf files keep the frames written before"
            ) from None

    def _write(self, t: float, sim: Any, structs: dict[str, dict[str, Any]], forces: Any) -> None:
        if "particles" in self.series:
            self._particles(t, sim.particle_frame().arrays, forces)
        for st in self._structs:
            if st.stem in self.series:
                self._structure(t, st, structs[st.name], sim)
        if "walls" in self.series:
            self._walls_at(t)

    def _particles(self, t: float, a: dict[str, np.ndarray], forces: Any) -> None:
        x = a["position"]
        ok = np.isfinite(x).all(axis=1)
        if ok.all():  # every particle in the domain: the arrays as they are (the series copies them)
            ids = np.asarray(a["id"])
            data = {"id": ids, "radius": a["radius"], "velocity": a["velocity"], "spin": a["spin"]}
        else:
            ids = np.asarray(a["id"])[ok]
            data = {"id": ids, "radius": np.asarray(a["radius"])[ok], "velocity": a["velocity"][ok],
                    "spin": a["spin"][ok]}
            x = x[ok]
        s = self.series["particles"]
        if "force" in s.point_fields:
            fid, fv = forces if forces is not None else (np.arange(0), np.zeros((0, 3)))
            if len(fid) == len(ids) and np.array_equal(fid, ids):  # the same particles, in id order
                f = np.asarray(fv, dtype=F8).reshape(-1, 3)
            else:
                f = np.full((len(ids), 3), np.nan)
                if len(fid):
                    j = np.clip(np.searchsorted(fid, ids), 0, len(fid) - 1)
                    hit = fid[j] == ids
                    f[hit] = fv[j[hit]]
            data["force"] = f
        s.append(t, x, *self._vertices(len(ids)), data)

    def _vertices(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(connectivity, offsets, types) of ``n`` vertex cells, read-only, kept while ``n`` stays."""
        cells = self._vertex_cells
        if cells is None or len(cells[2]) != n:
            cells = self._vertex_cells = (_frozen_copy(np.arange(n, dtype=I8)),
                                          _frozen_copy(np.arange(n + 1, dtype=I8)),
                                          _frozen_copy(np.full(n, VTK_VERTEX, dtype=np.uint8)))
        return cells

    def _structure(self, t: float, st: _Structure, nodes: dict[str, Any], sim: Any) -> None:
        s = self.series[st.stem]
        data = dict(st.constant)
        data["displacement"] = nodes["displacement"]
        data["velocity"] = nodes["velocity"]
        if "rotation" in s.point_fields:
            data["rotation"] = nodes["rotation"]
        if "contact_force" in s.point_fields:
            data["contact_force"] = st.node_force(sim.coupling.buffers[st.name].force)
        s.append(t, st.reference + nodes["displacement"], st.conn, st.offsets, st.types, data)

    def _walls_at(self, t: float) -> None:
        pts, vel, wall = [], [], []
        poses = getattr(self._dem, "wall_poses", None)  # rotating/wiggling walls (the engine's closed form)
        posed = poses(t) if poses is not None else None
        for j, (_, tris, v) in enumerate(self._walls):
            if posed is None:
                p, pv = tris.reshape(-1, 3) + v * t, np.broadcast_to(v, (3 * len(tris), 3))
            else:
                p, pv = posed[j]
            pts.append(p)
            vel.append(pv)
            wall.append(np.full(len(tris), j, dtype=I8))
        x = np.concatenate(pts)
        m = len(x) // 3
        self.series["walls"].append(
            t, x, np.arange(len(x)), 3 * np.arange(m + 1), np.full(m, VTK_TRIANGLE),
            {"velocity": np.concatenate(vel)}, {"wall": np.concatenate(wall)},
        )

    def close(self) -> None:
        """Close every file (idempotent)."""
        for s in self.series.values():
            try:
                s.close()
            except OSError:
                pass  # a full disk: every frame before is flushed
        self.series = {}
