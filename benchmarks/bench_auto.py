# SPDX-License-Identifier: GPL-3.0-or-later
"""What ``model: auto`` saves: the time loop of the linear, auto and nonlinear beam on the same work.

Work: a cantilever (L = 1, r = 0.01, E = 1e7, ``--elements`` P2 elements), tip force ramped over
4 s, Newmark, ``--steps`` steps of 0.02 s, at two load levels P L^2/EI:

- ``small`` (0.01): rotations stay below switch_rotation (0.1 rad); auto never switches;
- ``large`` (2): auto switches near t = 0.9 s and runs nonlinear from there.

    docker/env.sh python3 benchmarks/bench_auto.py [--elements 40] [--steps 250] [--shell]

``--shell`` adds the same comparison for a shell: the cantilever plate of
tests/studies/test_auto_shell.py (8 x 1 squares, 150 steps of 1 ms, tip line force ramped over 0.1 s).

Each model runs once untimed first (forms compiled into the JIT cache, so every timed run loads
them alike); the timed figure is the loop of ``advance`` + the tip read, including for auto the
building of the nonlinear model at the switch. Printed: seconds, ratio to the linear model (the
baseline), and the error of the tip history against the nonlinear model (largest tip-position
difference over the largest tip deflection; tests/studies/test_auto.py asserts it).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from gipsy_dolfinx import beam_spec as bs
from gipsy_dolfinx.beam_auto import AutoBeamStructure
from gipsy_dolfinx.beam_structure import BeamStructure

EI = 1.0e7 * math.pi * 0.01**4 / 4
DT = 0.02


def spec(model: str, load: float, elements: int) -> bs.BeamSpec:
    """The cantilever of one model and load level (P L^2 / EI)."""
    return bs.BeamSpec(
        name="rod",
        geometry=bs.GeometrySpec(start=(0, 0, 0), end=(1, 0, 0)),
        section=bs.SectionSpec(radius=0.01),
        material=bs.MaterialSpec(1.0e7, 0.3, 1000.0),
        elements=bs.ElementsSpec(elements, 3),
        model=model,
        integrator=bs.IntegratorSpec(kind="newmark", solver="linear" if model == "linear" else "newton"),
        supports=(bs.SupportSpec(at="start", fix="all"),),
        loads=(bs.LoadSpec(at="end", force=(0, 0, -load * EI), ramp=4.0),),
    )


def run(model: str, load: float, elements: int, steps: int) -> tuple[float, np.ndarray, float | None]:
    """Loop seconds, tip history and switch time of one model."""
    s = (AutoBeamStructure if model == "auto" else BeamStructure)(spec(model, load, elements), dt=DT)
    if model == "auto":
        s.report = False
    s.initialize()
    tip = np.empty((steps, 3))
    t0 = time.perf_counter()
    for i in range(steps):
        s.advance(DT)
        tip[i] = s.read("rod", "surface_position")[-1]
    sec = time.perf_counter() - t0
    s.finalize()
    return sec, tip, getattr(s, "switch_time", None)


def run_shell(model: str, load: float, steps: int = 150) -> tuple[float, np.ndarray, float | None]:
    """Loop seconds, tip history and switch time of the cantilever plate."""
    from gipsy_dolfinx import shell_mesh as sm
    from gipsy_dolfinx import shell_spec as ss
    from gipsy_dolfinx.shell_auto import AutoShellStructure
    from gipsy_dolfinx.shell_structure import ShellStructure

    E, T, B = 7.0e10, 0.01, 0.1
    spec = ss.ShellSpec(
        name="plate",
        thickness=T,
        material=ss.ShellMaterial(E, 0.0, 2700.0),
        surface=sm.plate(1.0, B, 8, 1),
        model=model,
        integrator=ss.ShellIntegrator("newmark"),
        supports=(ss.ShellSupport(group="x0"),),
        loads=(ss.ShellLoad(group="x1", force=(0.0, 0.0, -load * E * B * T**3 / 12), ramp_until=0.1),),
    )
    s = (AutoShellStructure if model == "auto" else ShellStructure)(spec)
    if model == "auto":
        s.report = False
    s.initialize()
    X = s.coupling.reference_points
    k = int(np.argmax(X[:, 0] + 1e-3 * X[:, 1]))
    tip = np.empty((steps, 3))
    t0 = time.perf_counter()
    for i in range(steps):
        s.advance(1.0e-3)
        tip[i] = s.read("plate", "surface_position")[k] - X[k] + [1, 0, 0]
    sec = time.perf_counter() - t0
    s.finalize()
    return sec, tip, getattr(s, "switch_time", None)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--steps", type=int, default=250)
    ap.add_argument("--shell", action="store_true", help="also the cantilever plate")
    a = ap.parse_args()
    for model in ("linear", "nonlinear"):  # warm the JIT cache
        run(model, 0.01, a.elements, 2)
    print(f"cantilever, {a.elements} P2 elements, {a.steps} Newmark steps of {DT} s")
    head = ("work", "model", "loop [s]", "x linear", "tip error", "switch t [s]")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (11, 10, 9, 9, 10, 12), strict=True)))
    cases = [("beam", lambda m, load: run(m, load, a.elements, a.steps))]
    if a.shell:
        for m in ("linear", "nonlinear"):
            run_shell(m, 0.01, 2)
        cases.append(("shell", run_shell))
    for kind, fn in cases:
        for name, load in (("small", 0.01), ("large", 2.0)):
            table(f"{kind} {name}", {m: fn(m, load) for m in ("linear", "auto", "nonlinear")})


def table(name: str, res: dict) -> None:
    """Print the rows of one work: seconds, ratio to linear, error against nonlinear, switch time."""
    ref = res["nonlinear"][1]
    scale = np.max(np.linalg.norm(ref - [1, 0, 0], axis=1))
    base = res["linear"][0]
    for m, (sec, tip, sw) in res.items():
        err = np.max(np.linalg.norm(tip - ref, axis=1)) / scale
        sws = "-" if sw is None else f"{sw:.3g}"
        print(f"{name:>11} {m:>10} {sec:9.3f} {sec / base:9.2f} {err:10.2e} {sws:>12}")

if __name__ == "__main__":
    main()
