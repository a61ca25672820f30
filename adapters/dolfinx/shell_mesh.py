# SPDX-License-Identifier: GPL-3.0-or-later
"""Six-node triangle surface meshes for the shell: reading (gmsh/meshio) and generating.

A :class:`SurfaceMesh` is the serial description of a shell surface: node coordinates, 6-node
triangles in gmsh node order (three vertices, then the mid-side nodes of edges 01, 12, 20) and
named groups. A group holds the node indices it covers (lines, points or surfaces of a gmsh
physical group, or a generated edge such as ``x0``) and, for surface groups, its cells. Supports
and loads select places by group (by these indices, never by coordinates: :mod:`.shell_places`)
or by box; :func:`to_dolfinx` builds the distributed dolfinx mesh
with a quadratic (curved) coordinate element, so the mid-side nodes lie on the true surface.

Generators (all structured, the mid-side nodes mapped onto the exact surface):

- :func:`plate`: a flat rectangle, groups ``x0 x1 y0 y1`` (its edges);
- :func:`cylinder_panel`: a circular cylindrical panel about the x axis (the Scordelis-Lo roof),
  groups ``x0 x1`` (straight ends), ``crown`` (angle 0) and ``edge`` (the curved free edge);
- :func:`hemisphere`: a quarter hemisphere with a polar hole, groups ``hole equator x0 y0`` and the
  points ``A`` (on the x axis) and ``B`` (on the y axis) of the equator;
- :func:`extrusion` / :func:`chute`: a polyline profile in the (y, z) plane extruded along x, so
  folded surfaces are possible; groups ``x0 x1 s0 s1`` (start and end of the profile).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.files import MAX_MESH_BYTES, read_input_file
from gipsy_dolfinx.mesh_file import check_msh_nodes, check_points_and_cells

__all__ = [
    "SurfaceMesh",
    "plate",
    "parallelogram",
    "cylinder_panel",
    "hemisphere",
    "extrusion",
    "chute",
    "read_mesh",
    "to_dolfinx",
    "GMSH_TO_DOLFINX",
]

# dolfinx/basix order of a P2 triangle: vertices, then edges (1,2), (0,2), (0,1).
GMSH_TO_DOLFINX = np.array([0, 1, 2, 4, 5, 3])


@dataclass(frozen=True)
class SurfaceMesh:
    """A serial 6-node triangle surface mesh.

    Attributes:
        points: (n, 3) node coordinates [m].
        cells: (m, 6) node indices per triangle, gmsh order.
        groups: group name -> sorted node indices.
        cell_groups: group name -> cell indices (surface groups only).
    """

    points: np.ndarray
    cells: np.ndarray
    groups: dict[str, np.ndarray] = field(default_factory=dict)
    cell_groups: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        """Number of 6-node triangles."""
        return int(self.cells.shape[0])

    def group_nodes(self, name: str) -> np.ndarray:
        """Sorted node indices of a group; raises ConfigError for an unknown name (with a did-you-mean)."""
        if name in self.groups:
            return np.asarray(self.groups[name], dtype=np.int64)
        if name in self.cell_groups:
            return np.unique(self.cells[self.cell_groups[name]])
        import difflib

        names = sorted(set(self.groups) | set(self.cell_groups))
        close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"given group {name!r}{hint} (expected one of: {', '.join(names) or '(none)'})")

    def group_points(self, name: str) -> np.ndarray:
        """Coordinates (k, 3) of the nodes of a group; raises ConfigError for an unknown name."""
        return self.points[self.group_nodes(name)]

    def group_cells(self, name: str) -> np.ndarray:
        """Cell indices of a group: its cells (a surface group), else the cells whose nodes it all holds."""
        if name in self.cell_groups:
            return np.asarray(self.cell_groups[name], dtype=np.int64)
        mask = np.zeros(self.n_nodes, bool)
        mask[self.group_nodes(name)] = True
        return np.flatnonzero(np.all(mask[self.cells], axis=1))


# ----------------------------------------------------------------------------------- generators
def _ratio_1_to_n(n: int) -> np.ndarray:
    """Grid-line positions in [0, 1] dividing an edge in the ratio 1 : 2 : ... : n."""
    c = np.concatenate([[0.0], np.cumsum(np.arange(1, n + 1, dtype=float))])
    return c / c[-1]


def _distorted_parameters(nx: int, ny: int, flip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fine-grid parameters (s, t) of the distorted mesh of Lee & Bathe (2004).

    Each edge of the square is divided in the ratio 1 : 2 : ... : n, opposite edges in reverse,
    and the grid lines join them (so every cell has a different size and skew). Mid-side nodes
    sit at the parameter midpoints of their edges (straight sides in the parameter plane).
    """
    a_s, a_t = _ratio_1_to_n(nx), _ratio_1_to_n(ny)
    u, v = np.linspace(0.0, 1.0, nx + 1), np.linspace(0.0, 1.0, ny + 1)
    S = np.zeros((2 * nx + 1, 2 * ny + 1))
    T = np.zeros_like(S)
    S[::2, ::2] = (1 - v[None, :]) * a_s[:, None] + v[None, :] * (1 - a_s[::-1])[:, None]
    T[::2, ::2] = (1 - u[:, None]) * a_t[None, :] + u[:, None] * (1 - a_t[::-1])[None, :]
    for P in (S, T):
        P[1::2, ::2] = 0.5 * (P[:-1:2, ::2] + P[2::2, ::2])
        P[::2, 1::2] = 0.5 * (P[::2, :-1:2] + P[::2, 2::2])
        main = 0.5 * (P[:-1:2, :-1:2] + P[2::2, 2::2])  # diagonal (0,0)-(2,2)
        anti = 0.5 * (P[2::2, :-1:2] + P[:-1:2, 2::2])  # diagonal (2,0)-(0,2)
        P[1::2, 1::2] = np.where(flip.reshape(nx, ny), anti, main)
    return S, T


def _grid(
    nx: int,
    ny: int,
    mapping: Callable[[np.ndarray, np.ndarray], np.ndarray],
    alternate: bool = False,
    distorted: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Structured P2 triangles on the unit square (s, t), mapped to 3D by ``mapping(s, t)``.

    ``distorted``: the grid of :func:`_distorted_parameters` instead of a uniform one.
    Returns points (n, 3), cells (m, 6) in gmsh order and the fine-grid index array (2nx+1, 2ny+1).
    """
    if nx < 1 or ny < 1:
        raise ConfigError(f"given a grid of {nx} x {ny} cells, expected at least 1 x 1")
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    i, j = 2 * i.ravel(), 2 * j.ravel()
    flip = ((i // 2 + j // 2) % 2 == 1) if alternate else np.zeros(i.shape, bool)
    if distorted:
        S, T = _distorted_parameters(nx, ny, flip)
    else:
        s, t = np.linspace(0.0, 1.0, 2 * nx + 1), np.linspace(0.0, 1.0, 2 * ny + 1)
        S, T = np.meshgrid(s, t, indexing="ij")
    pts = np.asarray(mapping(S.ravel(), T.ravel()), dtype=np.float64).reshape(-1, 3)
    idx = np.arange(S.size).reshape(S.shape)

    def n(di: int, dj: int) -> np.ndarray:
        return idx[i + di, j + dj]

    # diagonal (0,0)-(2,2)
    a1 = np.stack([n(0, 0), n(2, 0), n(2, 2), n(1, 0), n(2, 1), n(1, 1)], axis=1)
    a2 = np.stack([n(0, 0), n(2, 2), n(0, 2), n(1, 1), n(1, 2), n(0, 1)], axis=1)
    # diagonal (2,0)-(0,2)
    b1 = np.stack([n(0, 0), n(2, 0), n(0, 2), n(1, 0), n(1, 1), n(0, 1)], axis=1)
    b2 = np.stack([n(2, 0), n(2, 2), n(0, 2), n(2, 1), n(1, 2), n(1, 1)], axis=1)
    c1 = np.where(flip[:, None], b1, a1)
    c2 = np.where(flip[:, None], b2, a2)
    cells = np.stack([c1, c2], axis=1).reshape(-1, 6).astype(np.int64)
    return pts, cells, idx


def _edge_groups(idx: np.ndarray, names: tuple[str, str, str, str]) -> dict[str, np.ndarray]:
    """Groups for the four sides s=0, s=1, t=0, t=1 of a structured grid."""
    return {
        names[0]: np.sort(idx[0, :]),
        names[1]: np.sort(idx[-1, :]),
        names[2]: np.sort(idx[:, 0]),
        names[3]: np.sort(idx[:, -1]),
    }


def _positive(**values: float) -> None:
    for k, v in values.items():
        if not (np.isfinite(v) and v > 0):
            raise ConfigError(f"given {k}={v!r}, expected a positive number")


def parallelogram(origin, u, v, nx: int, ny: int, alternate: bool = False) -> SurfaceMesh:
    """A flat parallelogram ``origin + s u + t v`` (s, t in [0, 1]); groups ``s0 s1 t0 t1``."""
    o, a, b = (np.asarray(w, float).reshape(3) for w in (origin, u, v))
    if np.linalg.norm(np.cross(a, b)) <= 1e-12 * np.linalg.norm(a) * np.linalg.norm(b):
        raise ConfigError(f"given edge vectors u={a.tolist()}, v={b.tolist()}, expected non-parallel vectors")
    pts, cells, idx = _grid(nx, ny, lambda s, t: o + s[:, None] * a + t[:, None] * b, alternate)
    return SurfaceMesh(
        pts, cells, _edge_groups(idx, ("s0", "s1", "t0", "t1")), {"all": np.arange(len(cells))}
    )


def plate(
    length: float, width: float, nx: int, ny: int, origin=(0.0, 0.0, 0.0), alternate: bool = False
) -> SurfaceMesh:
    """A flat rectangle [0, length] x [0, width] in the xy plane, nx x ny squares split in two."""
    _positive(length=length, width=width)
    o = np.asarray(origin, float)
    pts, cells, idx = _grid(nx, ny, lambda s, t: np.stack([s * length, t * width, 0 * s], 1) + o, alternate)
    return SurfaceMesh(
        pts, cells, _edge_groups(idx, ("x0", "x1", "y0", "y1")), {"all": np.arange(len(cells))}
    )


def cylinder_panel(
    radius: float,
    length: float,
    angle_deg: float,
    nx: int,
    ny: int,
    alternate: bool = False,
    distorted: bool = False,
) -> SurfaceMesh:
    """A circular cylindrical panel about the x axis: x in [0, length], angle in [0, angle_deg].

    The point at angle phi is (x, R sin phi, R cos phi): the crown (phi = 0) is on top (+z).
    ``distorted``: Lee & Bathe's distorted grid (edges divided 1 : 2 : ... : n, see :func:`_grid`).
    """
    _positive(radius=radius, length=length, angle_deg=angle_deg)
    a = np.deg2rad(angle_deg)

    def m(s, t):
        return np.stack([s * length, radius * np.sin(t * a), radius * np.cos(t * a)], 1)

    pts, cells, idx = _grid(nx, ny, m, alternate, distorted)
    return SurfaceMesh(
        pts, cells, _edge_groups(idx, ("x0", "x1", "crown", "edge")), {"all": np.arange(len(cells))}
    )


def hemisphere(
    radius: float,
    hole_deg: float,
    n: int,
    alternate: bool = False,
    grading: float = 0.0,
    distorted: bool = False,
) -> SurfaceMesh:
    """A quarter hemisphere (x, y >= 0, z >= 0) with a polar hole of half-angle ``hole_deg``.

    n x n cells along the azimuth (0..90 deg, from the x axis) and the colatitude (hole..90 deg).
    ``grading`` in [0, 1) clusters the cells towards the equator points A, B (the load points of
    the pinched hemisphere): 0 is uniform. ``distorted``: Lee & Bathe's distorted grid (:func:`_grid`).
    """
    _positive(radius=radius, hole_deg=hole_deg)
    if not (0.0 <= grading < 1.0):
        raise ConfigError(f"given grading={grading!r}, expected 0 <= grading < 1")
    h = np.deg2rad(hole_deg)

    def m(s, t):
        s = s - grading * np.sin(2 * np.pi * s) / (2 * np.pi)  # denser at s = 0 and s = 1
        t = t + grading * np.sin(np.pi * t) / np.pi  # denser at t = 1 (the equator)
        psi = s * np.pi / 2
        th = h + t * (np.pi / 2 - h)
        return radius * np.stack([np.sin(th) * np.cos(psi), np.sin(th) * np.sin(psi), np.cos(th)], 1)

    pts, cells, idx = _grid(n, n, m, alternate, distorted)
    pts[np.abs(pts) < 1e-14 * radius] = 0.0
    groups = _edge_groups(idx, ("y0", "x0", "hole", "equator"))
    groups["A"] = np.array([idx[0, -1]])
    groups["B"] = np.array([idx[-1, -1]])
    return SurfaceMesh(pts, cells, groups, {"all": np.arange(len(cells))})


def extrusion(profile_yz, length: float, nx: int, n_per_segment: int, alternate: bool = False) -> SurfaceMesh:
    """A polyline profile in the (y, z) plane, extruded along x over [0, length].

    Each profile segment gets ``n_per_segment`` cells; corners of the polyline become folds.
    """
    prof = np.asarray(profile_yz, float)
    if prof.ndim != 2 or prof.shape[1] != 2 or prof.shape[0] < 2:
        raise ConfigError(f"given a profile of shape {prof.shape}, expected (k >= 2, 2) points (y, z)")
    _positive(length=length)
    seg = np.linalg.norm(np.diff(prof, axis=0), axis=1)
    if np.any(seg <= 0):
        raise ConfigError("given a profile with repeated points, expected distinct consecutive points")
    nseg = len(seg)
    ny = nseg * n_per_segment

    def m(s, t):
        u = t * nseg
        k = np.minimum(np.floor(u).astype(int), nseg - 1)
        r = (u - k)[:, None]
        yz = prof[k] * (1 - r) + prof[k + 1] * r
        return np.stack([s * length, yz[:, 0], yz[:, 1]], 1)

    pts, cells, idx = _grid(nx, ny, m, alternate)
    return SurfaceMesh(
        pts, cells, _edge_groups(idx, ("x0", "x1", "s0", "s1")), {"all": np.arange(len(cells))}
    )


def chute(
    length: float = 0.3, width: float = 0.1, wall: float = 0.03, nx: int = 30, n_per_segment: int = 10
) -> SurfaceMesh:
    """A folded open channel (a flat floor and two walls inclined at 45 degrees), extruded along x.

    With the defaults (nx 30, 5 x 10 cells over the profile) it has 3000 six-node triangles and
    6161 nodes, the size of the paper's shell (section 6.2).
    """
    _positive(length=length, width=width, wall=wall)
    w = width / 2
    profile = [(-w - wall, wall), (-w, 0.0), (-w / 3, 0.0), (w / 3, 0.0), (w, 0.0), (w + wall, wall)]
    return extrusion(profile, length, nx, n_per_segment)


# ----------------------------------------------------------------------------------- reading
def _upgrade_p1(points: np.ndarray, tri: np.ndarray):
    """Add straight mid-side nodes to 3-node triangles (shared edges get one node).

    Returns the new points, the 6-node cells and ``mid_of(pairs)``: the mid-side node of each
    given edge (k, 2), or -1 for a pair that is no triangle edge.
    """
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    key = np.sort(edges, axis=1)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    mid = 0.5 * (points[uniq[:, 0]] + points[uniq[:, 1]])
    mids = (len(points) + inv.reshape(-1).reshape(3, -1).T).astype(np.int64)
    n = len(points)
    codes = uniq[:, 0] * n + uniq[:, 1]  # sorted, since uniq is sorted lexicographically

    def mid_of(pairs: np.ndarray) -> np.ndarray:
        pr = np.sort(np.asarray(pairs, np.int64).reshape(-1, 2), axis=1)
        c = pr[:, 0] * n + pr[:, 1]
        at = np.clip(np.searchsorted(codes, c), 0, len(codes) - 1)
        return np.where(codes[at] == c, n + at, -1)

    return np.vstack([points, mid]), np.hstack([tri, mids]), mid_of


def read_mesh(path: str | Path) -> SurfaceMesh:
    """Read a 6-node (or 3-node, then upgraded) triangle mesh with meshio (gmsh .msh or any format).

    gmsh physical groups become groups by name (or ``group<tag>`` when unnamed): node indices for
    points, lines and surfaces, and cell indices for surface groups.
    """
    import meshio

    p = Path(path)
    check_msh_nodes(p, read_input_file(p, "mesh file", "", MAX_MESH_BYTES))
    try:
        m = meshio.read(p)
    except (Exception, SystemExit) as exc:  # meshio raises many kinds (its gmsh reader may sys.exit)
        raise ConfigError(f"given mesh file {str(p)!r}, expected a mesh meshio can read ({exc})") from exc
    pts = np.asarray(m.points, float)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise ConfigError(f"given mesh file {str(p)!r} with points of shape {pts.shape}, expected (n, 3)")
    if pts.shape[1] == 2:
        pts = np.hstack([pts, np.zeros((len(pts), 1))])
    check_points_and_cells(p, pts, m.cells)
    phys = m.cell_data.get("gmsh:physical")
    names = {int(v[0]): k for k, v in getattr(m, "field_data", {}).items()}
    tri6, tri3, tri6_tag, tri3_tag = [], [], [], []
    groups: dict[str, list] = {}
    group_edges: dict[str, list] = {}
    for b, block in enumerate(m.cells):
        tags = np.asarray(phys[b]) if phys is not None else None
        if block.type == "triangle6":
            tri6.append(block.data)
            tri6_tag.append(tags if tags is not None else np.full(len(block.data), -1))
        elif block.type == "triangle":
            tri3.append(block.data)
            tri3_tag.append(tags if tags is not None else np.full(len(block.data), -1))
        if tags is not None and block.type in ("vertex", "line", "line3", "triangle", "triangle6"):
            for tag in np.unique(tags):
                name = names.get(int(tag), f"group{int(tag)}")
                groups.setdefault(name, []).append(np.unique(block.data[tags == tag]))
                if block.type == "line":
                    group_edges.setdefault(name, []).append(block.data[tags == tag])
                elif block.type == "triangle":
                    d = block.data[tags == tag]
                    group_edges.setdefault(name, []).append(
                        np.concatenate([d[:, [0, 1]], d[:, [1, 2]], d[:, [2, 0]]])
                    )
    if tri6 and tri3:
        raise ConfigError(f"given mesh file {str(p)!r} with 3- and 6-node triangles, expected one kind")
    if tri6:
        cells, ctags = np.vstack(tri6).astype(np.int64), np.concatenate(tri6_tag)
    elif tri3:
        pts, cells, mid_of = _upgrade_p1(pts, np.vstack(tri3).astype(np.int64))
        ctags = np.concatenate(tri3_tag)
        for name, parts in group_edges.items():  # the new mid-side nodes join their groups
            mids = mid_of(np.concatenate(parts))
            groups[name].append(mids[mids >= 0])
    else:
        kinds = ", ".join(sorted({c.type for c in m.cells}))
        raise ConfigError(f"given mesh file {str(p)!r} with cells {kinds}, expected triangle6 (or triangle)")
    # keep only the nodes the triangles use
    used = np.unique(cells)
    remap = -np.ones(len(pts), np.int64)
    remap[used] = np.arange(len(used))
    cells = remap[cells]
    pts = pts[used]
    node_groups = {}
    for k, parts in groups.items():
        nodes = remap[np.unique(np.concatenate(parts))]
        node_groups[k] = np.sort(nodes[nodes >= 0])
    cell_groups = {"all": np.arange(len(cells))}
    for tag in np.unique(ctags):
        if tag >= 0:
            cell_groups[names.get(int(tag), f"group{int(tag)}")] = np.flatnonzero(ctags == tag)
    return SurfaceMesh(pts, cells, node_groups, cell_groups)


# ----------------------------------------------------------------------------------- dolfinx
def to_dolfinx(surface: SurfaceMesh, comm):
    """Build the distributed dolfinx mesh (quadratic geometry); rank 0's ``surface`` is used.

    Collective. The input node and cell order is kept reachable through
    ``mesh.geometry.input_global_indices`` and ``mesh.topology.original_cell_index``.
    """
    import basix.ufl
    import ufl

    import dolfinx.mesh

    element = basix.ufl.element("Lagrange", "triangle", 2, shape=(3,))
    domain = ufl.Mesh(element)
    if comm.rank == 0:
        cells = np.ascontiguousarray(surface.cells[:, GMSH_TO_DOLFINX], dtype=np.int64)
        x = np.ascontiguousarray(surface.points, dtype=np.float64)
    else:
        cells = np.empty((0, 6), dtype=np.int64)
        x = np.empty((0, 3), dtype=np.float64)
    return dolfinx.mesh.create_mesh(comm, cells, x, domain)
