# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the meshes of case 6.2 with gmsh: the curved chute (six-node triangles) and the container.

The chute is a circular trough: an arc of radius R = 40 mm over 120 degrees (from -60 to +60
degrees about the lowest line, which lies on the x axis at z = 0), extruded along x over
L = 150 mm. The edge x = 0 is the physical group ``clamped``; the free end x = L is ``tip``; the
whole surface is ``chute``. A transfinite 50 x 30 grid, split into two triangles per cell and
raised to order 2, gives the paper's size: 3000 six-node triangles and 6161 nodes.

The container is an open-bottomed rectangular tube (four walls, ASCII STL) above the trough; the
particles are packed inside it and fall out of its bottom under gravity.

    docker/env.sh python3 cases/grains_on_shell/make_mesh.py            # chute.msh, container.stl
    docker/env.sh python3 cases/grains_on_shell/make_mesh.py --nx 10 --ny 6 --out chute_reduced.msh
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RADIUS = 0.04  # [m] radius of the trough's arc
HALF_ANGLE = 60.0  # [deg] the arc spans -60..+60 degrees
LENGTH = 0.15  # [m] along x, clamped at x = 0
# The container: x, y extent of the tube and its bottom and top heights [m].
CONTAINER = {"x": (0.045, 0.105), "y": (-0.02, 0.02), "z": (0.025, 0.075)}


def chute_mesh(path: Path, nx: int, ny: int) -> tuple[int, int]:
    """Write the trough as a gmsh .msh (order 2); return (triangles, nodes)."""
    import gmsh

    gmsh.initialize(["", "-v", "0"])
    try:
        gmsh.model.add("chute")
        occ = gmsh.model.occ
        a = math.radians(HALF_ANGLE)
        centre = occ.addPoint(0.0, 0.0, RADIUS)
        p0 = occ.addPoint(0.0, -RADIUS * math.sin(a), RADIUS * (1 - math.cos(a)))
        p1 = occ.addPoint(0.0, RADIUS * math.sin(a), RADIUS * (1 - math.cos(a)))
        arc = occ.addCircleArc(p0, centre, p1)
        out = occ.extrude([(1, arc)], LENGTH, 0.0, 0.0)
        surf = [t for d, t in out if d == 2][0]
        occ.remove([(0, centre)])
        occ.synchronize()
        edges = gmsh.model.getBoundary([(2, surf)], oriented=False)
        com = {t: gmsh.model.occ.getCenterOfMass(1, t) for _, t in edges}
        clamped = [t for t, c in com.items() if abs(c[0]) < 1e-9]
        tip = [t for t, c in com.items() if abs(c[0] - LENGTH) < 1e-9]
        for t, c in com.items():
            along_x = abs(c[0] - LENGTH / 2) < 1e-9
            gmsh.model.mesh.setTransfiniteCurve(t, (nx if along_x else ny) + 1)
        gmsh.model.mesh.setTransfiniteSurface(surf)
        gmsh.model.addPhysicalGroup(1, clamped, name="clamped")
        gmsh.model.addPhysicalGroup(1, tip, name="tip")
        gmsh.model.addPhysicalGroup(2, [surf], name="chute")
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(2)
        _, tri = gmsh.model.mesh.getElementsByType(9)  # 6-node triangles
        nodes, _, _ = gmsh.model.mesh.getNodes()
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(str(path))
        return len(tri) // 6, len(nodes)
    finally:
        gmsh.finalize()


def container_stl(path: Path) -> None:
    """Write the four walls of the open tube as an ASCII STL (two facets per wall)."""
    (x0, x1), (y0, y1), (z0, z1) = CONTAINER["x"], CONTAINER["y"], CONTAINER["z"]
    walls = [
        [(x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1)],
        [(x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1)],
        [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)],
        [(x0, y1, z0), (x1, y1, z0), (x1, y1, z1), (x0, y1, z1)],
    ]
    lines = ["solid container"]
    for q in walls:
        q = np.asarray(q)
        for tri in (q[[0, 1, 2]], q[[0, 2, 3]]):
            n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            n /= np.linalg.norm(n)
            lines.append(f"  facet normal {n[0]:.6e} {n[1]:.6e} {n[2]:.6e}\n    outer loop")
            lines += [f"      vertex {p[0]:.9e} {p[1]:.9e} {p[2]:.9e}" for p in tri]
            lines.append("    endloop\n  endfacet")
    lines.append("endsolid container")
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    """Command line: mesh sizes and output names."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=50, help="cells along the length (default 50)")
    ap.add_argument("--ny", type=int, default=30, help="cells along the arc (default 30)")
    ap.add_argument("--out", default="chute.msh", help="mesh file name, in the case folder")
    args = ap.parse_args()
    n_tri, n_nodes = chute_mesh(HERE / args.out, args.nx, args.ny)
    container_stl(HERE / "container.stl")
    print(f"{args.out}: {n_tri} six-node triangles, {n_nodes} nodes; container.stl")


if __name__ == "__main__":
    main()
