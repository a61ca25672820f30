# SPDX-License-Identifier: GPL-3.0-or-later
"""Load control of ``scheme: static`` through scenes and real dolfinx: step cutting and growth,
arc-length path following through a snap-through, and the one-line Newton failure.

The snap-through is the shallow two-bar (von Mises) truss, modelled by symmetry as one
geometrically exact beam pinned at its support and guided vertically at the apex. A hinged bar
under end loads stays straight, so its axial force is exactly ``N = EA (L - L0) / L0`` and the
apex load for an apex deflection w is, in closed form,
``P/2 = EA (L0 - L) (h - w) / (L0 L)``, ``L = sqrt(a^2 + (h - w)^2)``: it rises to a limit point,
falls through zero at w = h (the bar flat), turns negative, and rises again after w = 2 h. Load
stepping cannot pass the first limit point; the arc-length method must follow the whole curve.
"""

from __future__ import annotations

import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

import gipsy_cosim as gc
from gipsy_cosim.errors import DivergenceError
from tests.support.processes import gipsy

pytestmark = pytest.mark.engine

EY, RB, A_, H = 1.0e7, 0.1, 1.0, 0.1  # the bars: radius 0.1 (no Euler buckling before the snap)
EA = EY * math.pi * RB * RB
L0 = math.hypot(A_, H)


def _half_load(w: np.ndarray) -> np.ndarray:
    """The closed form: P/2 at apex deflection w (downwards)."""
    L = np.hypot(A_, H - w)
    return EA * (L0 - L) * (H - w) / (L0 * L)


W_PEAK = H * (1 - 1 / math.sqrt(3))  # the limit point of the shallow truss, near enough to start
F_REF = float(max(_half_load(np.linspace(0, 2 * H, 20001))))  # the reference load: lambda_max = 1


def _truss(steps: int, control: dict) -> dict:
    bar = {
        "name": "bar",
        "kind": "beam",
        "material": {"young": EY, "poisson": 0.3, "density": 1000.0},
        "geometry": {"start": [0.0, 0.0, 0.0], "end": [A_, 0.0, H]},
        "section": {"shape": "circle", "radius": RB},
        "elements": {"count": 2, "nodes": 3},
        "integrator": {"scheme": "static", "control": control},
        "newton": {"tolerance": 1e-10, "max_iterations": 12},
        "supports": [
            {"at": "start", "fix": ["ux", "uy", "uz", "rx", "rz"]},  # the pin (free to turn about y)
            {"at": "end", "fix": ["ux", "uy", "rx", "rz"]},  # symmetry: the apex moves vertically
        ],
        "loads": [{"at": "end", "force": [0.0, 0.0, -F_REF]}],
    }
    return {"name": "truss", "time": {"dt": 1.0, "end": float(steps)}, "output": {"paraview": False},
            "structures": [bar]}


def test_arc_length_follows_the_snap_through_of_a_two_bar_truss(tmp_path):
    control = {"method": "arc_length", "initial": 0.2, "max_ratio": 2.0}
    lam, w = [0.0], [0.0]
    with gc.simulate(_truss(60, control), out_dir=tmp_path) as sim:
        beam = sim.structure("bar")
        while len(lam) <= 60 and w[-1] < 2.3 * H:
            sim.step()
            lam.append(beam.model.integrator.load_factor)
            w.append(-float(sim.nodes("bar").displacement[-1, 2]))
        integ = beam.model.integrator
        assert integ.dl0 < integ.dl <= 2.0 * integ.dl0 * (1 + 1e-12)  # grown, within max_ratio
    lam_a, w_a = np.array(lam), np.array(w)
    with h5py.File(tmp_path / "results.h5", "r") as f:  # every step is a frame, lambda with it
        ds = f["structures/bar/load_factor"]
        assert ds.attrs["units"] == "1"
        np.testing.assert_array_equal(ds[:], lam_a)
    exact = _half_load(w_a) / F_REF
    # on the closed-form curve at every step: Newton to 1e-10, a straight bar is exact in the
    # beam's kinematics, so the only error is round-off and the tolerance (observed 1.7e-13)
    assert np.max(np.abs(lam_a - exact)) < 1e-6, np.max(np.abs(lam_a - exact))
    # the whole path: over the limit point (lambda_max = 1), through lambda < 0 (the minimum is
    # -1 by symmetry) and past w = 2 h, where the load rises again
    assert lam_a.max() > 0.98 and lam_a.min() < -0.98, (lam_a.max(), lam_a.min())
    assert w_a[-1] > 2 * H and lam_a[-1] > 0
    assert np.all(np.diff(w_a) > 0)  # the path goes on, it does not turn back
    # the arc length grew from its start (initial 0.2 of lambda) and fewer than 60 steps did it
    assert len(lam) < 60, len(lam)


def _rollup(control: dict | None) -> dict:
    """A cantilever rolled into a half circle by an end moment M = pi E I / L: the whole moment in
    the first load step (dt = 0.5, ramp until 0.5), then held for a second step."""
    ei = 2.1e11 * math.pi * 0.01**4 / 4
    integ: dict = {"scheme": "static"}
    if control is not None:
        integ["control"] = control
    beam = {
        "name": "rod",
        "kind": "beam",
        "material": {"young": 2.1e11, "poisson": 0.3, "density": 8000.0},
        "geometry": {"start": [0, 0, 0], "end": [0, 0, 1.0]},
        "section": {"shape": "circle", "radius": 0.01},
        "elements": {"count": 8, "nodes": 3},
        "integrator": integ,
        "newton": {"tolerance": 1e-9, "max_iterations": 10},
        "supports": [{"at": "start", "fix": "all"}],
        "loads": [{"at": "end", "moment": [0.0, math.pi * ei, 0.0], "ramp": {"until": 0.5}}],
    }
    # sleep off: a structure whose loads stopped changing is otherwise not solved again
    return {"name": "rollup", "time": {"dt": 0.5, "end": 1.0}, "output": {"paraview": False},
            "coupling": {"sleep": False}, "structures": [beam]}


def test_load_control_cuts_a_failing_step_and_grows_it_again(tmp_path):
    # fixed steps: one step of the whole moment does not converge in 10 iterations
    with pytest.raises(DivergenceError) as err:
        with gc.simulate(_rollup({"max_cutbacks": 0}), out_dir=tmp_path / "fixed") as sim:
            sim.run()
    msg = str(err.value)
    assert "\n" not in msg and len(msg) < 400, msg
    assert msg.startswith("Newton failed in load step 1 at load parameter t = 0.5"), msg
    assert len(msg.split("|du.R| = ")[1].split(";")[0].split(", ")) == 3, msg  # the last three
    assert len(err.value.history) == 10  # the whole history is kept (for the file)
    # the default control: halved until it converges (observed: 1/8 of the step, 9-10
    # iterations each), then, in the second step (the moment held), doubled after every three
    # easy sub-steps (at most 5 iterations) until it is the whole step again
    h = []
    with gc.simulate(_rollup(None), out_dir=tmp_path / "auto") as sim:
        for _ in range(2):
            sim.step()
            sub = sim.structure("rod").model.integrator.substeps
            h.append(np.array([s[1] for s in sub]))
            assert math.isclose(sub[-1][0], sim.coupling.time, abs_tol=1e-12), sub
            assert sum(h[-1]) == pytest.approx(0.5)
        tip = sim.nodes("rod").displacement[-1] + [0, 0, 1.0]
    assert h[0].max() < 0.5, h[0]  # cut
    assert np.any(h[1][1:] == 2 * h[1][:-1]) and h[1].max() > h[0].max(), h[1]  # grown again
    # the half circle of radius L / pi: the tip at x = 2 L / pi, back at z = 0 (8 quadratic
    # elements: observed 3.5e-6 L short in x, the discretization; z exact by symmetry)
    np.testing.assert_allclose(tip, [2 / math.pi, 0.0, 0.0], atol=1e-5)


def test_a_failed_static_run_writes_its_iteration_history(tmp_path):
    scene = tmp_path / "fails.yaml"
    d = _rollup({"max_cutbacks": 2})
    d["output"]["dir"] = "out"
    scene.write_text(yaml.safe_dump(d))
    r = gipsy("run", str(scene), "--out", str(tmp_path / "out"), "--quiet")
    assert r.returncode == DivergenceError.exit_code, r.stderr[-2000:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    path = Path(tmp_path / "out" / "newton_history.txt")
    assert str(path.name) in lines[0], lines[0]
    text = path.read_text().splitlines()
    # three attempts (the step dt = 0.5, then 1/2 and 1/4 of it) of 10 iterations each, one line
    # per iteration
    its = [ln for ln in text if " it=" in ln]
    assert len(its) == 30, text
    assert [ln.split()[1] for ln in its[::10]] == ["h=0.5", "h=0.25", "h=0.125"], its[::10]


def test_an_arc_length_run_restores_from_its_partition_free_state(tmp_path):
    control = {"method": "arc_length", "initial": 0.2, "max_ratio": 2.0}
    with gc.simulate(_truss(8, control), out_dir=tmp_path) as sim:
        beam = sim.structure("bar")
        for _ in range(4):
            sim.step()
        saved = beam.global_state(beam.save_state())  # as a checkpoint holds it
        for _ in range(2):
            sim.step()
        first = (beam.model.integrator.load_factor, beam.read("bar", "surface_position").copy())
        beam.restore_state(beam.local_state(saved))
        beam.advance(1.0)
        beam.advance(1.0)
        again = (beam.model.integrator.load_factor, beam.read("bar", "surface_position"))
    # the same two steps again: the path direction, arc length and load factor were restored
    assert again[0] == first[0] and np.array_equal(again[1], first[1])
