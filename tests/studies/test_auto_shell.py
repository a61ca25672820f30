# SPDX-License-Identifier: GPL-3.0-or-later
"""What ``model: auto`` costs in accuracy for a shell, against the nonlinear shell as reference.

A cantilever plate (L = 1, B = 0.1, t = 0.01, E = 7e10, rho = 2700; 8 x 1 squares of 6-node
triangles; first period 0.12 s) under a tip line force ramped over 0.1 s, Newmark, 150 steps of
1 ms. At P L^2/EI = 0.01 auto never switches (it is the linear shell); at P L^2/EI = 2 it must
switch and follow the nonlinear shell, while the linear shell is far off.
"""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_auto import AutoShellStructure
from gipsy_dolfinx.shell_spec import (
    ShellIntegrator,
    ShellLoad,
    ShellMaterial,
    ShellSpec,
    ShellSupport,
)
from gipsy_dolfinx.shell_structure import ShellStructure

pytestmark = [pytest.mark.engine, pytest.mark.mpi]
L, B, T, E, RHO = 1.0, 0.1, 0.01, 7.0e10, 2700.0
EI = E * B * T**3 / 12
DT, N = 1.0e-3, 150


def _structure(model: str, load: float):
    spec = ShellSpec(
        name="plate",
        thickness=T,
        material=ShellMaterial(E, 0.0, RHO),
        surface=sm.plate(L, B, 8, 1),
        model=model,
        integrator=ShellIntegrator("newmark"),
        supports=(ShellSupport(group="x0"),),
        loads=(ShellLoad(group="x1", force=(0.0, 0.0, -load * EI), ramp_until=0.1),),
    )
    s = (AutoShellStructure if model == "auto" else ShellStructure)(spec)
    s.initialize()
    return s


def _history(model: str, load: float):
    s = _structure(model, load)
    X = s.coupling.reference_points
    tip = int(np.argmax(X[:, 0] + 1e-3 * X[:, 1]))
    out = np.empty((N, 3))
    for i in range(N):
        s.advance(DT)
        out[i] = s.read("plate", "surface_position")[tip]
    s.finalize()
    return out, X[tip], s


def _error(h: np.ndarray, ref: np.ndarray, x0: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(h - ref, axis=1)) / np.max(np.linalg.norm(ref - x0, axis=1)))


def test_small_deflection_auto_is_the_linear_shell():
    ref, x0, _ = _history("nonlinear", 0.01)
    lin, _, _ = _history("linear", 0.01)
    auto, _, s = _history("auto", 0.01)
    assert s.switch_time is None and s._nl is None
    # the same computation: bitwise serially; on 2 ranks two runs of the linear shell itself differ
    # by ~5e-17 m (parallel assembly/LU order), so 1e-14 m on positions of size 1 m
    assert np.allclose(auto, lin, rtol=0, atol=1e-14), np.max(np.abs(auto - lin))
    # tip rotation ~0.005 rad: observed 2.4e-3 (as for the beam: the ignored axial shortening)
    assert _error(lin, ref, x0) < 1e-2, _error(lin, ref, x0)


def test_large_deflection_auto_switches_and_follows_the_nonlinear_shell():
    ref, x0, _ = _history("nonlinear", 2.0)
    lin, _, _ = _history("linear", 2.0)
    auto, _, s = _history("auto", 2.0)
    # observed: switch at t = 28 ms with max |theta| = 0.108 rad
    assert s.switch_time is not None and 0.015 < s.switch_time < 0.045, s.switch_time
    assert 0.1 < s.switch_indicator < 0.13, s.switch_indicator
    e_auto, e_lin = _error(auto, ref, x0), _error(lin, ref, x0)
    # observed 0.42 % (the linear phase's error at 0.1 rad carried on); 2 % is ~5x that
    assert e_auto < 0.02, e_auto
    assert e_lin > 10 * e_auto, (e_lin, e_auto)  # linear: observed 59 %


def test_shell_switch_copies_the_state_and_a_linear_snapshot_switches_again():
    s = _structure("auto", 2.0)
    for _ in range(40):
        s.advance(DT)
    assert s.switched
    nl = s._nl
    # restore a snapshot from before the switch: back to the linear model, then the same switch
    s2 = _structure("auto", 2.0)
    for _ in range(20):
        s2.advance(DT)
    snap = s2.save_state()
    for _ in range(20):
        s2.advance(DT)
    x40 = s2.read("plate", "surface_position").copy()
    s2.restore_state(snap)
    assert not s2.switched and s2.time == pytest.approx(20 * DT)
    for _ in range(20):
        s2.advance(DT)
    assert s2._nl is not None and s2.switched
    # same computation again (tolerance: the 2-rank run-to-run noise, as above)
    assert np.allclose(s2.read("plate", "surface_position"), x40, rtol=0, atol=1e-14)
    assert np.allclose(x40, s.read("plate", "surface_position"), rtol=0, atol=1e-14)
    assert s._nl is nl  # built once
    s.finalize()
    s2.finalize()


@pytest.mark.parametrize("steps", [20, 40])  # before and after the switch (step 28)
def test_a_fresh_auto_shell_restores_a_snapshot(steps):
    """As a restart does: a new structure, restored, continues as the old one."""
    s = _structure("auto", 2.0)
    for _ in range(steps):
        s.advance(DT)
    snap = s.save_state()
    for _ in range(10):
        s.advance(DT)
    fresh = _structure("auto", 2.0)
    fresh.restore_state(snap)
    assert fresh.time == pytest.approx(steps * DT) and fresh.switched == (steps > 28)
    for _ in range(10):
        fresh.advance(DT)
    assert np.allclose(fresh.read("plate", "surface_position"), s.read("plate", "surface_position"),
                       rtol=0, atol=1e-14)
    s.finalize()
    fresh.finalize()
