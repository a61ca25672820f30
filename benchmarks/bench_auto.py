# SPDX-License-Identifier: GPL-3.0-or-later
"""What ``model: auto`` saves: the time loop of the linear, auto and nonlinear beam on the same work.

Work: a cantilever (L = 1, r = 0.01, E = 1e7, ``--elements`` P2 elements), tip force ramped over
4 s, Newmark, ``--steps`` steps of 0.02 s, at two load levels P L^2/EI:

- ``small`` (0.01): rotations stay below switch_rotation (0.1 rad); auto never switches;
- ``large`` (2): auto switches near t = 0.9 s and runs nonlinear from there.

    docker/env.sh python3 benchmarks/bench_auto.py [--elements 40] [--steps 250]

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

from gipsy_cosim.adapters.dolfinx import beam_spec as bs
from gipsy_cosim.adapters.dolfinx.beam_auto import AutoBeamStructure
from gipsy_cosim.adapters.dolfinx.beam_structure import BeamStructure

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


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--steps", type=int, default=250)
    a = ap.parse_args()
    for model in ("linear", "nonlinear"):  # warm the JIT cache
        run(model, 0.01, a.elements, 2)
    print(f"cantilever, {a.elements} P2 elements, {a.steps} Newmark steps of {DT} s")
    print(f"{'load':>6} {'model':>10} {'loop [s]':>9} {'x linear':>9} {'tip error':>10} {'switch t [s]':>12}")
    for name, load in (("small", 0.01), ("large", 2.0)):
        res = {m: run(m, load, a.elements, a.steps) for m in ("linear", "auto", "nonlinear")}
        ref = res["nonlinear"][1]
        scale = np.max(np.linalg.norm(ref - [1, 0, 0], axis=1))
        base = res["linear"][0]
        for m, (sec, tip, sw) in res.items():
            err = np.max(np.linalg.norm(tip - ref, axis=1)) / scale
            sws = "-" if sw is None else f"{sw:.3g}"
            print(f"{name:>6} {m:>10} {sec:9.3f} {sec / base:9.2f} {err:10.2e} {sws:>12}")


if __name__ == "__main__":
    main()
