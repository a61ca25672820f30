# SPDX-License-Identifier: GPL-3.0-or-later
"""The membrane's statics against closed forms: the pretensioned drum and Hencky's membrane."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_dolfinx.shell_spec import ShellLoad

from ._cases import NU, THICK, YOUNG, R, disk_membrane, pressure
from ._hencky import hencky_coefficient, hencky_profile

pytestmark = pytest.mark.engine

T = 100.0  # prestress [N/m]
# w0/R = p R / (4 T) = 2.5e-5: the stretching adds E t (w0/R)^2 ~ 6e-4 N/m to T (6e-6 relative),
# so the small-deflection formula holds to far better than the 1 % asked
P = 0.01


def _radial(s):
    X = s.coupling.reference_points
    return np.linalg.norm(X[:, :2], axis=1), s.node_values()


@pytest.mark.parametrize("model", ["nonlinear", "linear"])
def test_pretensioned_drum_under_pressure(model):
    s = disk_membrane(8, T, (pressure(P),), model=model)
    s.advance(1.0)
    r, q = _radial(s)
    w = q[:, 2]
    exact = P * (R**2 - r**2) / (4 * T)
    # centre deflection p R^2 / (4 T) within 1 % (found: 6e-6 at n = 8)
    assert w[0] == pytest.approx(P * R**2 / (4 * T), rel=1e-2)
    # the shape w(r) = p (R^2 - r^2) / (4 T) at every node within 1 % of the centre value
    assert np.abs(w - exact).max() < 1e-2 * exact.max()
    # the rim is clamped; the in-plane motion is of second order (w0^2 / R)
    assert np.abs(q[np.isclose(r, R)]).max() == 0.0
    assert np.abs(q[:, :2]).max() < 1e-3 * w[0]
    s.finalize()


def test_drum_deflection_converges_at_order_three():
    """P2 on curved 6-node triangles: the nodal error falls as h^3 (measured 2.9)."""
    h, err = [], []
    for n in (2, 4, 8):
        s = disk_membrane(n, T, (pressure(P),), model="linear")
        s.advance(1.0)
        r, q = _radial(s)
        exact = P * (R**2 - r**2) / (4 * T)
        err.append(np.abs(q[:, 2] - exact).max() / exact.max())
        h.append(R / n)
        s.finalize()
    slope = np.polyfit(np.log(h), np.log(err), 1)[0]
    # P2 interpolates the parabola exactly; what is left is the polygonal rim's O(h^3) geometry
    # error: the slope is 2.9 here; 2.5 leaves room without accepting second order
    assert slope > 2.5, f"observed order {slope:.2f}, errors {err}"


def test_hencky_large_deflection():
    """No prestress, a uniform transverse load q: w0 = C(nu) R (q R / (E t))^(1/3) (Föppl-Hencky)."""
    Q = 1e-3  # q R / (E t): w0 / R = 0.065, edge slope 0.15 rad, strains 2e-3 (Föppl's theory holds)
    q = Q * YOUNG * THICK / R
    C = hencky_coefficient(NU)
    assert C == pytest.approx(0.653, abs=1e-3)  # the independent solve against the literature value
    w0 = C * R * Q ** (1 / 3)
    s = disk_membrane(8, 0.0, (ShellLoad(traction=(0.0, 0.0, q)),))
    # a flat membrane without tension has no out-of-plane stiffness at rest: Newton starts from a
    # paraboloid of half the expected height (the solution is the same from any start nearby)
    X = s.coupling.reference_points
    r = np.linalg.norm(X[:, :2], axis=1)
    start = np.zeros_like(X)
    start[:, 2] = 0.5 * w0 * (1 - (r / R) ** 2)
    s.set_initial(start)
    s.advance(1.0)
    u = s.node_values()
    # within 2 % (the bound): the finite-element error at n = 8 and Föppl's moderate-rotation
    # approximation are each well below it (found: 7e-5 at n = 8, 3e-4 at n = 4)
    assert u[0, 2] == pytest.approx(w0, rel=2e-2)
    profile = hencky_profile(NU, r / R) * R * Q ** (1 / 3)
    assert np.abs(u[:, 2] - profile).max() < 2e-2 * w0
    s.finalize()


def test_arc_length_scene_books_the_load_factor_from_the_first_frame(tmp_path):
    """A drum under arc length through a scene: results.h5 holds lambda at every frame, 0 at the first
    (the frame before any step; a membrane reported None there and the output made no dataset)."""
    import h5py

    import gipsy_cosim as gc

    drum = {
        "name": "drum", "kind": "membrane", "geometry": {"kind": "disk", "radius": R, "divisions": 2},
        "thickness": THICK, "prestress": T, "material": {"young": YOUNG, "poisson": NU, "density": 1000.0},
        "gravity": False, "supports": [{"group": "edge"}], "loads": [{"group": "all", "pressure": P}],
        "integrator": {"scheme": "static", "control": {"method": "arc_length", "initial": 0.25}},
        "newton": {"tolerance": 1e-10, "max_iterations": 20},
    }
    scene = {"name": "drum_arc", "time": {"dt": 1.0, "end": 3.0}, "output": {"paraview": False},
             "structures": [drum]}
    lam, w0 = [0.0], []
    with gc.simulate(scene, out_dir=tmp_path) as sim:
        for _ in range(3):
            sim.step()
            nodes = sim.nodes("drum")
            lam.append(float(nodes.load_factor))
            w0.append(float(nodes.displacement[0, 2]))  # node 0: the centre
    # lambda grows along the path, and the centre deflection follows lambda p R^2 / (4 T) within 1 %
    # (the drum is linear in p to 6e-6, above; the n = 2 mesh is 3.9e-4 off; 1 % is the bound of the
    # other drum tests)
    assert 0.0 < lam[1] < lam[2] < lam[3]
    np.testing.assert_allclose(w0, np.array(lam[1:]) * P * R**2 / (4 * T), rtol=1e-2)
    with h5py.File(tmp_path / "results.h5", "r") as f:
        np.testing.assert_array_equal(f["structures/drum/load_factor"][:], lam)
