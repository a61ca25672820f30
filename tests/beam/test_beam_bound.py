# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam bound to caller arrays (gipsy_dolfinx.beam_bound) is the beam of write/advance/read.

Two nonlinear Newmark rods (the real dolfinx model), one driven through ``write`` / ``advance`` /
``read`` and one through ``bind`` / ``advance_bound``, get the same force and moment histories,
as step means (the coupling manager's ``interface_loads="mean"``) and as end loads. Their surface
states must agree bit for bit (tolerance 0: the bound path does the same products and sums), at
coupling points on FE nodes (the default) and between them, and on 2 ranks (the bound path then
goes through the gathering reads).
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.engine]

FIELDS = ("surface_position", "surface_velocity", "surface_angular_velocity")


def _pair(spec, loads):
    from gipsy_dolfinx.beam_structure import BeamStructure

    a = BeamStructure(spec, dt=1e-4, interface_loads=loads)
    b = BeamStructure(spec, dt=1e-4, interface_loads=loads)
    a.initialize()
    b.initialize()
    return a, b


BETWEEN = (0.1, 0.37, 0.5, 0.81, 1.0)  # coupling points between FE nodes


@pytest.mark.parametrize("loads", ["mean", "end"])
@pytest.mark.parametrize("points", [None, BETWEEN])
def test_bound_steps_equal_write_advance_read_bitwise(cantilever, loads, points):
    _compare(cantilever, loads, points)


@pytest.mark.mpi
def test_bound_steps_equal_write_advance_read_bitwise_on_every_rank(cantilever):
    _compare(cantilever, "mean", BETWEEN)


def _compare(cantilever, loads, points):
    kw = {} if points is None else {"coupling_points": points}
    a, b = _pair(cantilever(count=4, nodes=3, kind="newmark", **kw), loads)
    n = a.model.contact.n
    force, moment = np.zeros((n, 3)), np.zeros((n, 3))
    x, v, w = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    b.bind("rod", force, moment, x, v, w)
    rng = np.random.default_rng(3)  # the same loads on every rank
    for k in range(6):
        f = rng.normal(scale=50.0, size=(n, 3)) * (k < 4)  # loaded, then free
        m = rng.normal(scale=0.5, size=(n, 3)) * (k < 4)
        a.write("rod", "contact_force", f)
        a.write("rod", "contact_moment", m)
        a.advance(1e-4)
        force[...], moment[...] = f, m
        spent = b.advance_bound(1e-4)
        assert spent >= 0.0
        for field, got in zip(FIELDS, (x, v, w), strict=True):
            want = a.read("rod", field)
            assert want.tobytes() == got.tobytes(), (k, field, np.max(np.abs(want - got)))
            # and the plain reads of the bound structure are those arrays
            assert b.read("rod", field).tobytes() == got.tobytes(), (k, field)
    assert np.max(np.abs(x - a.model.contact.reference)) > 1e-9  # it moved: the test can fail
    a.finalize()
    b.finalize()


def test_a_bound_advance_refuses_non_finite_loads_and_wrong_arrays(cantilever):
    from gipsy_cosim.errors import ConfigError

    a, b = _pair(cantilever(count=2, nodes=3, kind="newmark"), "mean")
    n = b.model.contact.n
    with pytest.raises(ConfigError, match="expected a contiguous float64 array of shape"):
        b.bind("rod", np.zeros((n + 1, 3)), None, np.zeros((n, 3)), np.zeros((n, 3)), None)
    with pytest.raises(ConfigError, match="before bind"):
        b.advance_bound(1e-4)
    force = np.zeros((n, 3))
    b.bind("rod", force, None, np.zeros((n, 3)), np.zeros((n, 3)), None)
    force[1, 2] = np.nan
    with pytest.raises(ConfigError, match="non-finite"):
        b.advance_bound(1e-4)
    a.finalize()
    b.finalize()


@pytest.mark.parametrize("points", [None, BETWEEN])
def test_point_map_compiled_and_numpy_paths_equal_the_einsum_bitwise(cantilever, points):
    """The CSR product and the NumPy fallback of PointMap give AxisPoints.interpolate's values exactly.

    Tolerance 0: both sum ``0 + N_0 f_0 + N_1 f_1 + N_2 f_2`` in node order, as the einsum does; the
    values have signed zeros and magnitudes over 24 decades, where another order would differ.
    """
    from gipsy_dolfinx.beam_bound import PointMap

    kw = {} if points is None else {"coupling_points": points}
    a, _ = _pair(cantilever(count=4, nodes=3, kind="newmark", **kw), "end")
    pts = a.model.contact
    pm = PointMap(pts, 0)
    assert pm.compiled  # this environment's SciPy sums in order (else the fallback alone is used)
    rng = np.random.default_rng(7)
    size = a.model.w.x.array.size
    for _ in range(20):
        flat = rng.standard_normal(size) * 10.0 ** rng.integers(-12, 12, size)
        flat[rng.random(size) < 0.3] = -0.0
        want = np.einsum("pk,pkc->pc", pts.N, flat.reshape(-1, 6)[pts.dofs][:, :, 0:3])
        got = np.empty_like(want)
        pm(flat, got)
        assert got.tobytes() == want.tobytes()
        pm.compiled = False
        pm(flat, got)
        pm.compiled = True
        assert got.tobytes() == want.tobytes()
    a.finalize()
