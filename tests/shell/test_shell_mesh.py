# SPDX-License-Identifier: GPL-3.0-or-later
"""Shell meshes: generators, reading gmsh files with physical groups, and the shell on them."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import ShellLoad, ShellMaterial, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

from ._cases import STATIC


def test_distorted_grids_of_lee_and_bathe():
    # Edges divided 1 : 2 : ... : N, the opposite edge in reverse; nodes stay on the surface.
    n = 4
    c = sm.cylinder_panel(1.0, 10.0, 90.0, n, n, distorted=True)
    x0_edge = np.sort(c.points[c.groups["crown"], 0])[::2]  # vertices along the crown (phi = 0)
    np.testing.assert_allclose(np.diff(x0_edge) / np.diff(x0_edge)[0], [1, 2, 3, 4], rtol=1e-12)
    far = np.sort(c.points[c.groups["edge"], 0])[::2]
    np.testing.assert_allclose(np.diff(far) / np.diff(far)[-1], [4, 3, 2, 1], rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(c.points[:, 1:], axis=1), 1.0, rtol=1e-14)
    h = sm.hemisphere(10.0, 18.0, n, distorted=True)
    np.testing.assert_allclose(np.linalg.norm(h.points, axis=1), 10.0, rtol=1e-14)
    np.testing.assert_allclose(h.points[h.groups["A"][0]], [10.0, 0.0, 0.0], atol=1e-13)
    # mid-side nodes halfway (in the parameters) between their vertices: on a plane, the midpoints
    pts, cells, _ = sm._grid(n, n, lambda s, t: np.stack([s, t, 0 * s], 1), distorted=True)
    for a, b, m in ((0, 1, 3), (1, 2, 4), (2, 0, 5)):
        np.testing.assert_allclose(pts[cells[:, m]], 0.5 * (pts[cells[:, a]] + pts[cells[:, b]]), atol=1e-15)
    area = 0.5 * np.cross(pts[cells[:, 1]] - pts[cells[:, 0]], pts[cells[:, 2]] - pts[cells[:, 0]])[:, 2]
    assert np.all(area > 0) and np.isclose(area.sum(), 1.0), (
        "cells keep their orientation and tile the square"
    )


def test_paper_size_chute_and_generators():
    c = sm.chute()
    assert (c.n_cells, c.n_nodes) == (3000, 6161)  # the paper's shell, section 6.2
    for s in (
        c,
        sm.plate(2.0, 1.0, 3, 2),
        sm.hemisphere(1.0, 18.0, 4),
        sm.cylinder_panel(1.0, 1.0, 30.0, 2, 3),
    ):
        assert s.cells.shape[1] == 6 and s.cells.min() == 0 and s.cells.max() == s.n_nodes - 1
        # mid-side nodes are distinct from the vertices and shared by at most two triangles
        edges = np.sort(np.concatenate([s.cells[:, [3]], s.cells[:, [4]], s.cells[:, [5]]]).ravel())
        assert np.bincount(edges).max() <= 2
    h = sm.hemisphere(10.0, 18.0, 6)
    np.testing.assert_allclose(np.linalg.norm(h.points, axis=1), 10.0, rtol=1e-14)
    np.testing.assert_allclose(h.points[h.groups["A"][0]], [10.0, 0.0, 0.0], atol=1e-13)
    np.testing.assert_allclose(h.points[h.groups["B"][0]], [0.0, 10.0, 0.0], atol=1e-13)
    with pytest.raises(ConfigError, match="expected at least 1 x 1"):
        sm.plate(1.0, 1.0, 0, 1)
    with pytest.raises(ConfigError, match="expected a positive number"):
        sm.cylinder_panel(-1.0, 1.0, 30.0, 2, 2)
    with pytest.raises(ConfigError, match="expected one of"):
        sm.plate(1.0, 1.0, 1, 1).group_points("nowhere")


def _gmsh_plate(path, order: int) -> None:
    """A 2 x 0.2 plate made with gmsh (unstructured), groups 'clamp' (edge x=0), 'tip' (x=2)."""
    import gmsh

    gmsh.initialize(["", "-v", "0"])
    try:
        gmsh.model.add("plate")
        gmsh.model.occ.addRectangle(0, 0, 0, 2.0, 0.2)
        gmsh.model.occ.synchronize()
        edges = gmsh.model.getEntities(1)
        com = {e[1]: gmsh.model.occ.getCenterOfMass(1, e[1]) for e in edges}
        left = [t for t, c in com.items() if abs(c[0]) < 1e-9]
        right = [t for t, c in com.items() if abs(c[0] - 2.0) < 1e-9]
        gmsh.model.addPhysicalGroup(1, left, name="clamp")
        gmsh.model.addPhysicalGroup(1, right, name="tip")
        gmsh.model.addPhysicalGroup(2, [1], name="sheet")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.1)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


@pytest.mark.engine
@pytest.mark.parametrize("order", [2, 1])
def test_gmsh_file_with_physical_groups(tmp_out, order):
    path = tmp_out / f"plate{order}.msh"
    _gmsh_plate(path, order)
    surf = sm.read_mesh(path)
    assert {"clamp", "tip", "sheet"} <= set(surf.groups)
    assert len(surf.cell_groups["sheet"]) == surf.n_cells
    np.testing.assert_allclose(surf.group_points("tip")[:, 0], 2.0)
    # linear cantilever under an end shear on the file's groups: Timoshenko beam theory
    E, t, b, L, P, nu = 7.0e10, 0.01, 0.2, 2.0, 1.0, 0.0
    spec = ShellSpec(
        name="plate",
        thickness=t,
        material=ShellMaterial(E, nu, 2700.0),
        mesh=str(path),
        model="linear",
        integrator=STATIC,
        supports=(ShellSupport(group="clamp"),),
        loads=(ShellLoad(group="tip", force=(0.0, 0.0, P)),),
    )
    s = ShellStructure(spec)
    s.initialize()
    s.advance(1.0)
    w = s.node_values()[:, 2][np.isclose(s.coupling.reference_points[:, 0], L)]
    I_ = b * t**3 / 12
    ref = P * L**3 / (3 * E * I_) + P * L / (5 / 6 * E / 2 * b * t)
    # 0.5 %: the P2 shell reproduces the cubic beam deflection up to discretisation error
    # (unstructured mesh, h = 0.1) and the plate's anticlastic edge effect (nu = 0 removes it).
    np.testing.assert_allclose(w, ref, rtol=5e-3)
    s.finalize()


def test_read_errors(tmp_path):
    with pytest.raises(ConfigError, match="expected an existing mesh file"):
        sm.read_mesh(tmp_path / "missing.msh")
    bad = tmp_path / "bad.msh"
    bad.write_text("not a mesh")
    with pytest.raises(ConfigError, match="expected a mesh meshio can read"):
        sm.read_mesh(bad)
