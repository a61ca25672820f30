# SPDX-License-Identifier: GPL-3.0-or-later
"""The shell's coupling interface: surface fields, consistent nodal loads, contact loads, state."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.protocol import Participant
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import (
    ShellIntegrator,
    ShellLoad,
    ShellMaterial,
    ShellSpec,
    ShellSupport,
)
from gipsy_dolfinx.shell_structure import ShellStructure
from gipsy_dolfinx.shell_surface import CouplingSurface, sub_triangles

from ._cases import STATIC, node_at

pytestmark = pytest.mark.engine


def _plate(model="linear", integrator=STATIC, loads=()):
    spec = ShellSpec(
        name="plate",
        thickness=0.01,
        material=ShellMaterial(7.0e10, 0.3, 2700.0),
        surface=sm.plate(1.0, 0.2, 8, 2),
        model=model,
        integrator=integrator,
        supports=(ShellSupport(group="x0"),),
        loads=loads,
    )
    s = ShellStructure(spec)
    s.initialize()
    return s


def test_surface_fields_and_triangles():
    s = _plate()
    assert isinstance(s, Participant)
    X = s.coupling.reference_points
    np.testing.assert_array_equal(s.read("plate", "surface_position"), X)
    tri = s.triangles
    assert tri.shape == (4 * 32, 3)
    assert set(np.unique(tri)) == set(range(len(X)))
    # the sub-triangles tile the plate: their areas add up to 1 x 0.2, all with normal +z
    a = np.cross(X[tri[:, 1]] - X[tri[:, 0]], X[tri[:, 2]] - X[tri[:, 0]])
    assert np.all(a[:, 2] > 0)
    assert 0.5 * a[:, 2].sum() == pytest.approx(0.2, rel=1e-12)
    s.write("plate", "contact_force", np.zeros((len(X), 3)))
    s.advance(1.0)
    np.testing.assert_array_equal(s.read("plate", "surface_velocity"), 0.0)
    with pytest.raises(ConfigError, match="expected this shell's name"):
        s.read("beam", "surface_position")
    with pytest.raises(ConfigError, match="expected surface_position"):
        s.read("plate", "pressure")
    with pytest.raises(ConfigError, match=r"expected finite \(85, 3\)"):
        s.write("plate", "contact_force", np.zeros((3, 3)))
    s.finalize()


def test_consistent_nodal_loads_on_a_curved_surface():
    surf = sm.cylinder_panel(2.0, 1.0, 60.0, 4, 4)
    cs = CouplingSurface(np.arange(surf.n_nodes), surf, _self_comm())
    rng = np.random.default_rng(1)
    # points on the exact cylinder, inside the panel, with random forces
    phi = np.deg2rad(60.0) * rng.uniform(0.05, 0.95, 50)
    x = rng.uniform(0.05, 0.95, 50)
    pts = np.stack([x, 2.0 * np.sin(phi), 2.0 * np.cos(phi)], 1)
    f = rng.normal(size=(50, 3))
    nodal = cs.nodal_loads(surf.points, pts, f)
    _, _, _, dist = cs.locate(surf.points, pts)
    # P2 triangles interpolate the circle to ~(h/R)^3: the points are found within 1e-3 of it
    assert dist.max() < 1e-3
    # the P2 shape functions sum to one and reproduce x: resultant exact, moment exact about the
    # surface point found (1e-12 relative: round-off of the sums)
    np.testing.assert_allclose(nodal.sum(0), f.sum(0), rtol=1e-12, atol=1e-12)
    cell, xi, eta, _ = cs.locate(surf.points, pts)
    from gipsy_dolfinx.shell_surface import p2_shape

    N, _, _ = p2_shape(xi, eta)
    on_surface = np.einsum("pi,pid->pd", N, surf.points[surf.cells[cell]])
    m_nodes = np.cross(surf.points, nodal).sum(0)
    m_points = np.cross(on_surface, f).sum(0)
    np.testing.assert_allclose(m_nodes, m_points, rtol=1e-10, atol=1e-10)
    assert sub_triangles(surf.cells).shape == (4 * surf.n_cells, 3)


def _self_comm():
    from mpi4py import MPI

    return MPI.COMM_SELF


def test_contact_force_equals_the_same_point_load():
    tip = (1.0, 0.1, 0.0)
    loaded = _plate(loads=(ShellLoad(box=(tip, tip), force=(0.0, 0.0, -2.0)),))
    loaded.advance(1.0)
    s = _plate()
    X = s.coupling.reference_points
    f = np.zeros((len(X), 3))
    f[node_at(X, tip), 2] = -2.0
    s.write("plate", "contact_force", f)
    s.advance(1.0)
    np.testing.assert_allclose(s.node_values(), loaded.node_values(), rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(s.read("plate", "contact_force"), f)
    # nodal_loads works on the current (deformed) surface: a force at the tip node's current
    # position is that nodal force
    here = s.read("plate", "surface_position")[node_at(X, tip)]
    np.testing.assert_allclose(s.nodal_loads(here[None], np.array([[0.0, 0.0, -2.0]])), f, atol=1e-12)


def test_save_and_restore_reproduce_a_dynamic_run():
    s = _plate(model="nonlinear", integrator=ShellIntegrator("newmark"))
    X = s.coupling.reference_points
    f = np.zeros((len(X), 3))
    f[node_at(X, (1.0, 0.1, 0.0)), 2] = -50.0
    s.write("plate", "contact_force", f)
    s.advance(1e-3)
    state = s.save_state()
    for _ in range(3):
        s.advance(1e-3)
    first = (s.read("plate", "surface_position"), s.read("plate", "surface_velocity"), s.time)
    s.restore_state(state)
    s.write("plate", "contact_force", np.zeros_like(f))  # changed after the snapshot ...
    s.restore_state(state)  # ... and restored again: the snapshot holds the contact loads
    for _ in range(3):
        s.advance(1e-3)
    assert s.time == pytest.approx(first[2])
    np.testing.assert_allclose(s.read("plate", "surface_position"), first[0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(s.read("plate", "surface_velocity"), first[1], rtol=1e-9, atol=1e-12)
    assert s.kinetic_energy() > 0 and s.strain_energy() > 0
    s.finalize()
