# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's fast step (adapters/dolfinx/beam_step.py) against the generic solver and integrator.

The fast classes do the generic ones' arithmetic in the same order on arrays made once, so the
states must agree BIT FOR BIT (tolerance 0): displacement, rotation increment, velocity,
acceleration, the nodal rotations and the quadrature-point history, after steps with end loads,
contact forces and moments at points between the nodes (the moment path, the add.at path of
non-unique index maps), and with a clamp whose first step lifts (g - w = 0 from the start here,
so the lifting is exercised by a prescribed rotation; and a plain clamp, whose values the fast
solver reads once). The generic path is the same model
with :func:`.integrators.make_solver`'s plain classes and the plain Newmark/generalized-alpha
step (monkeypatched in; the product has no switch).

It also counts what the time loop builds: no form, expression, vector, matrix or KSP is made
while stepping (all of them at initialize).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from mpi4py import MPI

pytestmark = [pytest.mark.engine, pytest.mark.mpi]

STEPS = 12
DT = 2e-3


def _spec(cantilever, solver, kind, model="nonlinear", turned=True):
    from gipsy_dolfinx import beam_spec as bs

    turn = {"rotation": (0.0, 0.0, 0.02), "ramp": 4 * DT} if turned else {}  # else a plain clamp
    return cantilever(
        count=6, model=model, kind=kind, solver=solver,
        loads=(bs.LoadSpec(at="end", force=(0.0, 2e-3, 1e-3), moment=(1e-4, 0.0, 2e-4), ramp=5 * DT),),
        supports=(bs.SupportSpec(at="start", fix="all", **turn),),
        coupling_points=(0.0, 0.13, 0.4, 0.5, 0.77, 1.0),  # between nodes, and at the ends
    )


def _run(spec):
    from gipsy_dolfinx.beam_structure import BeamStructure

    beam = BeamStructure(spec, MPI.COMM_WORLD, dt=DT, interface_loads="mean")
    beam.initialize()
    m = beam.model
    n = m.contact.n
    s = np.linspace(0.0, 1.0, n)[:, None]
    for k in range(STEPS):
        amp = np.sin(0.7 * k)
        beam.write("rod", "contact_force", amp * np.hstack([0 * s, 1e-3 * s, -2e-3 * s**2]))
        beam.write("rod", "contact_moment", amp * np.hstack([1e-5 * s, 0 * s, 3e-5 * s]) * (k % 3 != 2))
        beam.advance(DT)
    it = m.integrator
    out = {"w": m.w.x.array, "v": it.v_n.x.array, "a": it.a_n.x.array, "Q_nodes": m.Q_nodes,
           "Qn": m.Qn.x.array, "kn": m.kn.x.array, "Qm": m.Qm.x.array}
    out = {k: np.array(v, copy=True) for k, v in out.items()}
    out["solves"] = it.solver.n_solve
    out["class"] = (type(it).__name__, type(it.solver).__name__)
    beam.finalize()
    return out


def _generic(monkeypatch):
    from gipsy_dolfinx import beam_model, integrators

    monkeypatch.setattr(beam_model, "BeamNewmark", integrators.Newmark)
    monkeypatch.setattr(beam_model, "BeamGeneralizedAlpha", integrators.GeneralizedAlpha)
    monkeypatch.setattr(beam_model.BeamModel, "solver_class", staticmethod(lambda base: base))


@pytest.mark.parametrize(
    "solver,kind,model,turned",
    [("modified", "newmark", "nonlinear", True), ("modified", "newmark", "nonlinear", False),
     ("newton", "generalized_alpha", "nonlinear", True), ("linear", "newmark", "linear", True)],
)
def test_fast_step_is_bitwise_the_generic_step(cantilever, monkeypatch, solver, kind, model, turned):
    spec = _spec(cantilever, solver, kind, model, turned)
    fast = _run(spec)
    assert fast["class"][0].startswith("Beam") and fast["class"][1].startswith("Beam"), fast["class"]
    with monkeypatch.context() as mp:
        _generic(mp)
        generic = _run(spec)
    assert not generic["class"][0].startswith("Beam") and not generic["class"][1].startswith("Beam")
    assert fast["solves"] == generic["solves"]
    assert np.abs(fast["w"]).max() > 0 and np.abs(fast["v"]).max() > 0  # the beam moved
    for key in ("w", "v", "a", "Q_nodes", "Qn", "kn", "Qm"):
        a, b = fast[key], generic[key]
        assert a.tobytes() == b.tobytes(), (key, float(np.max(np.abs(a - b))))


def test_the_time_loop_builds_no_form_vector_matrix_or_solver(cantilever, monkeypatch):
    from dolfinx import fem, la
    from dolfinx.fem import petsc as fem_petsc

    from gipsy_dolfinx import newton
    from gipsy_dolfinx.beam_structure import BeamStructure

    spec = _spec(cantilever, "modified", "newmark")
    beam = BeamStructure(spec, MPI.COMM_WORLD, dt=DT, interface_loads="mean")
    beam.initialize()
    calls: Counter[str] = Counter()

    def count(module, name):
        real = getattr(module, name)

        def spy(*a, **k):
            calls[f"{module.__name__}.{name}"] += 1
            return real(*a, **k)

        monkeypatch.setattr(module, name, spy)

    for module, name in ((fem, "form"), (fem, "Expression"), (fem, "Function"), (la, "vector"),
                         (fem_petsc, "create_vector"), (fem_petsc, "create_matrix"),
                         (newton, "make_lu_solver")):
        count(module, name)
    n = beam.model.contact.n
    for k in range(STEPS):
        beam.write("rod", "contact_force", np.full((n, 3), 1e-4 * np.sin(k)))
        beam.write("rod", "contact_moment", np.full((n, 3), 1e-6 * np.cos(k)))
        beam.advance(DT)
    assert beam.model.integrator.solver.n_solve >= STEPS
    assert beam.model.integrator.solver.n_factor >= 1
    assert calls == {}, calls
    beam.finalize()
