# SPDX-License-Identifier: GPL-3.0-or-later
"""The nonlinear shell's residual compiled for this machine (adapters/dolfinx/native_kernels.py).

The Newton loop's residual is compiled with ``-O3 -march=native``; it must be the residual of
dolfinx's default flags to round-off, on a state with finite rotations (a cantilever plate bent
in its first mode with a 5 cm tip deflection, the director along the slope: 0.1 rad).
"""

from __future__ import annotations

import numpy as np
import pytest
from dolfinx import fem

from gipsy_dolfinx import native_kernels as nk
from gipsy_dolfinx import shell_mesh as sm
from gipsy_dolfinx.shell_spec import ShellIntegrator, ShellMaterial, ShellNewton, ShellSpec, ShellSupport
from gipsy_dolfinx.shell_structure import ShellStructure

from .test_shell_dynamics import RHO, B, E, L, T, _first_mode


def test_the_flags_are_given_unless_switched_off_or_set_by_the_caller(monkeypatch):
    monkeypatch.delenv("GIPSY_NATIVE_KERNELS", raising=False)
    assert nk.residual_jit_options(None) == {"cffi_extra_compile_args": nk.NATIVE_FLAGS}
    assert nk.residual_jit_options({"cache_dir": "c"}) == {"cache_dir": "c",
                                                          "cffi_extra_compile_args": nk.NATIVE_FLAGS}
    own = {"cffi_extra_compile_args": ["-O1"]}
    assert nk.residual_jit_options(own) is own
    monkeypatch.setenv("GIPSY_NATIVE_KERNELS", "0")
    assert nk.residual_jit_options(None) is None


@pytest.mark.engine
def test_the_native_residual_is_the_default_one_to_round_off():
    # the plate of test_shell_predictor (the same forms: compiled once for both)
    spec = ShellSpec(name="plate", thickness=T, material=ShellMaterial(E, 0.0, RHO),
                     surface=sm.plate(L, B, 8, 1), model="nonlinear", integrator=ShellIntegrator("newmark"),
                     newton=ShellNewton(modified=True), supports=(ShellSupport(group="x0"),))
    s = ShellStructure(spec)
    s.initialize()
    assert s.model.residual_jit_options == nk.residual_jit_options(None)
    X = s.coupling.reference_points
    w, dw = _first_mode(X[:, 0])
    q0 = np.zeros((len(X), 6))
    q0[:, 2], q0[:, 4] = 0.025 * w, -0.025 * dw
    s.set_initial(q0)
    s.advance(1e-3)  # builds the solver (its residual: native flags), one step from q0
    solver = s.integrator.solver
    assert solver.residual_jit_options["cffi_extra_compile_args"] == nk.NATIVE_FLAGS
    plain = fem.form(s.integrator.residual_form)  # dolfinx's default flags
    native, default = (np.zeros_like(s.model.w.x.array) for _ in range(2))
    fem.assemble_vector(native, solver.F_form)
    fem.assemble_vector(default, plain)
    s.finalize()
    scale = np.abs(default).max()
    assert scale > 0
    # fused multiply-adds and vectorised sums may round differently; nine quadrature points and
    # 18 basis functions per cell leave a few hundred roundings per entry: 1e-12 of the largest
    # entry is far above them and far below any change of the formula (observed: equal to the bit)
    np.testing.assert_allclose(native, default, rtol=0, atol=1e-12 * scale)
