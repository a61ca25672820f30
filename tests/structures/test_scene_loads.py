# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene options of the structures, through real dolfinx and structures-only scenes (no DEM).

``line_load`` on a beam, ``gravity: [gx, gy, gz]`` without a DEM section, ``traction`` on a shell,
``drilling``/``bubble`` reaching the shell, supports by mesh group entities (a slit's coincident
nodes stay distinct) and the places checked at validate time. Each load is checked against the
closed form of a cantilever and its convergence order on refinement.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import gipsy_cosim as gc
from gipsy_cosim.errors import ConfigError

pytestmark = pytest.mark.engine

E, NU, RHO, R, L = 2.1e11, 0.3, 7800.0, 0.01, 1.0


def _run(scene: dict, out: Path, name: str) -> np.ndarray:
    """Displacements (k, 3) of structure ``name`` at the end of the run."""
    with gc.simulate(scene, out_dir=out) as sim:
        sim.run()
        return sim.nodes(name).displacement.copy()


def _beam(count: int, **extra) -> dict:
    beam = {
        "name": "rod",
        "kind": "beam",
        "model": "linear",
        "material": {"young": E, "poisson": NU, "density": RHO},
        "geometry": {"start": [0, 0, 0], "end": [L, 0, 0]},
        "section": {"shape": "circle", "radius": R},
        "elements": {"count": count, "nodes": 3},
        "integrator": {"scheme": "static"},
        "supports": [{"at": "start", "fix": "all"}],
    }
    beam.update(extra)
    return {"name": "beam_loads", "time": {"dt": 1.0, "end": 1.0}, "output": {"paraview": False},
            "structures": [beam]}


def _beam_tip(q: float) -> float:
    """Timoshenko cantilever under a uniform load q [N/m]: q L^4 / (8 E I) + q L^2 / (2 k G A)."""
    area, inertia = math.pi * R * R, math.pi * R**4 / 4
    k = 6 * (1 + NU) / (7 + 6 * NU)  # Cowper's circle, as the engine's section
    G = E / (2 * (1 + NU))
    return q * L**4 / (8 * E * inertia) + q * L**2 / (2 * k * G * area)


def test_beam_line_load_and_self_weight_without_dem(tmp_path):
    q = 2.0  # N/m, along -z
    w = {}
    for n in (1, 2, 4):
        u = _run(_beam(n, loads=[{"line_load": [0.0, 0.0, -q]}]), tmp_path / f"q{n}", "rod")
        w[n] = -u[-1, 2]
    exact = _beam_tip(q)
    err = {n: abs(w[n] / exact - 1) for n in w}
    # The quadratic Timoshenko element under a uniform load is nodally exact: observed 6e-13 at one
    # element to 1.6e-11 at four (round-off growing with the condition number); asserted 1e-9
    assert max(err.values()) < 1e-9, err
    # self-weight, gravity on the structure alone (no dem section): q = rho A g
    g = 9.81
    u = _run(_beam(2, gravity=[0.0, 0.0, -g]), tmp_path / "g", "rod")
    exact_g = _beam_tip(RHO * math.pi * R * R * g)
    assert abs(-u[-1, 2] / exact_g - 1) < 1e-9, (-u[-1, 2], exact_g)  # observed 1.8e-12
    # gravity: true without a dem section means none: the beam is unloaded
    u0 = _run(_beam(2, gravity=True, loads=[{"at": "end", "force": [0.0, 0.0, 0.0]}]), tmp_path / "t", "rod")
    assert np.all(u0 == 0.0)


# ---------------------------------------------------------------------------------------------- shells
T, ES, LP, B = 0.01, 1.0e9, 1.0, 0.1


def _strip(nx: int, **extra) -> dict:
    """A cantilever plate strip L x b (nu = 0, so no anticlastic coupling), clamped at x = 0."""
    shell = {
        "name": "strip",
        "kind": "shell",
        "model": "linear",
        "material": {"young": ES, "poisson": 0.0, "density": 1000.0},
        "geometry": {"kind": "plate", "length": LP, "width": B, "divisions": [nx, 1]},
        "thickness": T,
        "integrator": {"scheme": "static"},
        "supports": [{"group": "x0", "fix": "all"}],
    }
    shell.update(extra)
    return {"name": "strip", "time": {"dt": 1.0, "end": 1.0}, "output": {"paraview": False},
            "structures": [shell]}


def _strip_tip(q: float) -> float:
    """q L^4 / (8 D) + q L^2 / (2 k G t) per unit width, D = E t^3 / 12 (nu = 0), k = 5/6."""
    return q * LP**4 / (8 * ES * T**3 / 12) + q * LP**2 / (2 * (5 / 6) * (ES / 2) * T)


def test_plate_strip_under_uniform_traction(tmp_path):
    q = 10.0  # Pa, along -z, on the whole shell (a traction without a place)
    exact = _strip_tip(q)
    err = {}
    for nx in (2, 4, 8):
        u = _run(_strip(nx, loads=[{"traction": [0.0, 0.0, -q]}]), tmp_path / f"n{nx}", "strip")
        err[nx] = abs(-u[:, 2].min() / exact - 1)
    order = math.log(err[2] / err[8]) / math.log(4.0)
    # P2 shell: observed errors 7.7 %, 1.4 %, 0.15 % (order 2.85 over the three meshes, 2.5 then
    # 3.2); asserted: better than second order, and the finest within 0.5 % of the closed form
    assert order > 2.5, (order, err)
    assert err[8] < 5e-3, err
    # the same load as self-weight, gravity on the shell alone (no dem section): q = rho t g
    g = q / (1000.0 * T)
    ug = _run(_strip(8, gravity=[0.0, 0.0, -g]), tmp_path / "g", "strip")
    assert abs(ug[:, 2].min() / u[:, 2].min() - 1) < 1e-12  # the same consistent load vector


def test_traction_on_a_box_and_the_shell_options_reach_the_engine(tmp_path):
    q = 10.0
    # the traction on the half x <= L/2 only: the resultant q b L/2 at L/4, by statics the clamp
    # takes it all; the drilling factor and the bubble reach the engine's model
    box = [[-1.0, -1.0, -1.0], [LP / 2, 1.0, 1.0]]
    scene = _strip(8, loads=[{"box": box, "traction": [0.0, 0.0, -q]}], drilling=10.0, bubble=True)
    with gc.simulate(scene, out_dir=tmp_path) as sim:
        sim.run()
        shell = sim.structure("strip")
        assert float(shell.model.constants["drill"].value) == 10.0
        assert shell.model.V.sub(0).element.basix_element.dim == 6 + 1  # P2 + the cubic bubble
        u = sim.nodes("strip").displacement
    # a cantilever loaded on [0, a] by q: tip w = q a^3 (4 L - a) / (24 D) + q a^2 / (2 k G t)
    a = LP / 2
    D = ES * T**3 / 12
    exact = q * a**3 * (4 * LP - a) / (24 * D) + q * a * a / (2 * (5 / 6) * (ES / 2) * T)
    # the same mesh as the uniform strip's finest (0.5 % there); observed: see the message
    assert abs(-u[:, 2].min() / exact - 1) < 5e-3, (-u[:, 2].min(), exact)


def slit_surface():
    """A 1 x 2 plate with a slit along y = 1 for 0 <= x < 0.5: (points, cells, lip_low, lip_high).

    4 x 4 cells (vertices 0.25 apart along x). The slit's nodes are doubled: the cells above
    y = 1 use the copies, so the lips are two edges of the mesh with coincident nodes (the slit's
    tip, x = 0.5, is shared). The lips are (2, 3) gmsh line3 edges (two ends, then the middle).
    """
    from gipsy_dolfinx import shell_mesh as sm

    s = sm.plate(1.0, 2.0, 4, 4)
    pts, cells = s.points.copy(), s.cells.copy()
    line = np.abs(pts[:, 1] - 1.0) < 1e-12
    at = {round(float(pts[i, 0]), 9): int(i) for i in np.flatnonzero(line)}  # x -> node on y = 1
    on_slit = [at[x] for x in (0.0, 0.125, 0.25, 0.375)]
    copy = {i: len(pts) + k for k, i in enumerate(on_slit)}
    pts = np.vstack([pts, pts[on_slit]])
    above = pts[cells[:, :3]].mean(axis=1)[:, 1] > 1.0
    sub = cells[above]
    for i, j in copy.items():
        sub[sub == i] = j
    cells[above] = sub

    def lip(ids: dict[int, int]) -> np.ndarray:
        n = {x: ids.get(i, i) for x, i in at.items()}
        return np.array([[n[0.0], n[0.25], n[0.125]], [n[0.25], n[0.5], n[0.375]]])

    return pts, cells, lip({}), lip(copy)


def _slit_mesh(path: Path) -> None:
    """:func:`slit_surface` as a gmsh 2.2 file with the lips as physical lines."""
    import meshio

    pts, cells, low, high = slit_surface()
    mesh = meshio.Mesh(
        pts,
        [("triangle6", cells), ("line3", low), ("line3", high)],
        cell_data={"gmsh:physical": [np.full(len(cells), 3), [1, 1], [2, 2]],
                   "gmsh:geometrical": [np.full(len(cells), 1), [1, 1], [2, 2]]},
        field_data={"lip_low": np.array([1, 1]), "lip_high": np.array([2, 1]), "plate": np.array([3, 2])},
    )
    meshio.write(path, mesh, file_format="gmsh22", binary=False)


def _slit_scene(support: dict) -> dict:
    shell = {
        "name": "slit",
        "kind": "shell",
        "model": "linear",
        "material": {"young": 1e9, "poisson": 0.3, "density": 1000.0},
        "mesh": "slit.msh",
        "thickness": 0.01,
        "integrator": {"scheme": "static"},
        "supports": [support],
        "loads": [{"traction": [0.0, 0.0, -1.0]}],
    }
    return {"name": "slit", "time": {"dt": 1.0, "end": 1.0}, "output": {"paraview": False},
            "structures": [shell]}


def test_slit_clamped_on_one_lip_deflects_on_the_other(tmp_path, monkeypatch):
    _slit_mesh(tmp_path / "slit.msh")
    monkeypatch.chdir(tmp_path)  # the scene's mesh path is relative to the working directory
    from gipsy_dolfinx import shell_mesh as sm

    surf = sm.read_mesh(tmp_path / "slit.msh")
    low, high = surf.groups["lip_low"], surf.groups["lip_high"]
    shared = np.intersect1d(low, high)  # the slit's tip
    low_only, high_only = np.setdiff1d(low, shared), np.setdiff1d(high, shared)
    assert len(low_only) == len(high_only) == 4  # (x = 0, 0.25) vertices and mid-side nodes
    np.testing.assert_array_equal(surf.points[low_only], surf.points[high_only])  # coincident
    u = _run(_slit_scene({"group": "lip_low", "fix": "all"}), tmp_path / "group", "slit")
    w = np.abs(u[:, 2])
    assert np.all(u[low] == 0.0)
    # the other lip is free: every node of it deflects (observed 0.9 % of the plate's largest
    # deflection next to the slit's tip, growing to 6.7 % at the free end x = 0), while the box
    # below holds them at exactly zero
    assert np.all(w[high_only] > 1e-3 * w.max()), (w[high_only], w.max())
    assert w[high_only].max() > 0.05 * w.max(), (w[high_only], w.max())
    # a box around the slit clamps both lips (by coordinates): the contrast the group avoids
    box = {"box": [[-0.01, 0.99, -0.01], [0.51, 1.01, 0.01]], "fix": "all"}
    ub = _run(_slit_scene(box), tmp_path / "box", "slit")
    assert np.all(ub[high_only] == 0.0) and np.abs(ub[:, 2]).max() > 0


def test_places_are_checked_at_validate_time(tmp_path, monkeypatch):
    _slit_mesh(tmp_path / "slit.msh")
    monkeypatch.chdir(tmp_path)
    bad = _slit_scene({"group": "lip_hihg", "fix": "all"})
    with pytest.raises(ConfigError, match=r"structures\[0\]\.supports\[0\]\.group: .*'lip_hihg'.*"
                       r"did you mean 'lip_high'"):
        gc.validate(gc.load(bad))
    edge_traction = _slit_scene({"group": "lip_low", "fix": "all"})
    edge_traction["structures"][0]["loads"] = [{"group": "lip_high", "traction": [0.0, 0.0, -1.0]}]
    with pytest.raises(ConfigError, match=r"structures\[0\]\.loads\[0\]\.group: .*expected a surface group"):
        gc.validate(gc.load(edge_traction))
    beside = _slit_scene({"box": [[5.0, 5.0, -1.0], [6.0, 6.0, 1.0]], "fix": "all"})
    with pytest.raises(ConfigError, match=r"structures\[0\]\.supports\[0\]\.box: .*holds no node"):
        gc.validate(gc.load(beside))
    for load, key in (({"line_load": [0, 0, 1]}, "line_load"), ({"at": "end", "traction": [0, 0, 1]}, None)):
        scene = _slit_scene({"group": "lip_low", "fix": "all"})
        scene["structures"][0]["loads"] = [load]
        with pytest.raises(ConfigError, match=rf"structures\[0\]\.loads\[0\]{'.' + key if key else ''}"):
            gc.load(scene)
    beam = _beam(1, loads=[{"traction": [0, 0, 1]}])
    with pytest.raises(ConfigError, match=r"structures\[0\]\.loads\[0\]\.traction: .*expected line_load"):
        gc.load(beam)
    both = _beam(1, loads=[{"at": "end", "line_load": [0, 0, 1]}])
    with pytest.raises(ConfigError, match=r"structures\[0\]\.loads\[0\]: .*expected line_load alone"):
        gc.load(both)


def test_the_locking_setting_reaches_the_element(tmp_path):
    # The coarsest strip (2 cells), thin (L/t = 1000): more integration points of the membrane and
    # shear energies make the element stiffer, never softer. Against q L^4 / (8 D): psri 0.9215,
    # full 0.9167 (0.5 % stiffer: on a flat strip the P2 triangle locks little), reduced 0.9215
    # (+5e-5); asserted: full stiffer than psri by more than 0.1 %, reduced not stiffer than psri.
    load = [{"traction": [0.0, 0.0, -0.01]}]
    exact = 0.01 * LP**4 / (8 * ES * 1e-3**3 / 12)
    u = {}
    for k in ("psri", "full", "reduced"):
        w = _run(_strip(2, loads=load, locking=k, thickness=1e-3), tmp_path / k, "strip")[:, 2]
        u[k] = -w.min() / exact
    assert u["full"] < (1 - 1e-3) * u["psri"], u
    assert u["reduced"] >= u["psri"] * (1 - 1e-9), u
