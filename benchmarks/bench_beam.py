# SPDX-License-Identifier: GPL-3.0-or-later
"""Time per step of the beam: full Newton, modified Newton, and the linear model (the baseline).

The rod of the paper's case 6.1 (Andreotti, Campello & Gay Neto 2020, section 6.1): radius 2.5 cm,
length 5 cm (as printed in the paper), rho 8000 kg/m^3, E 210 GPa, nu 0.3, clamped at the base,
10 three-node elements, dt = 2e-6 s. The particle impact is replaced by the contact force it
produces with the paper's penalty (eps_n = 1.41e7 N/m, particle r = 1 cm, rho 1300, v = 60 m/s):
a half-sine at the tip's contact sphere, peak v sqrt(m eps_n), duration pi sqrt(m/eps_n), written
through the coupling interface each step, then free vibration.

    docker/env.sh python3 benchmarks/bench_beam.py [--steps N]

Prints, per variant: seconds per step (after the JIT-compiling initialize), Newton iterations per
step, Jacobian factorizations, and the tip displacement at the end (the three must agree closely:
the motion is small).
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np
from mpi4py import MPI

from gipsy_dolfinx import beam_spec as bs
from gipsy_dolfinx.beam_structure import BeamStructure

RADIUS, LENGTH, DENSITY, YOUNG, POISSON = 0.025, 0.05, 8000.0, 210e9, 0.3
DT = 2e-6
EPS_N, R_P, RHO_P, V_P = 1.41e7, 0.01, 1300.0, 60.0


def rod(model: str, solver: str) -> bs.BeamSpec:
    """The paper's rod along z, clamped at z = 0; coupling points at the FE nodes."""
    return bs.BeamSpec(
        name="rod",
        geometry=bs.GeometrySpec(start=(0.0, 0.0, 0.0), end=(0.0, 0.0, LENGTH)),
        section=bs.SectionSpec(shape="circle", radius=RADIUS),
        material=bs.MaterialSpec(YOUNG, POISSON, DENSITY),
        elements=bs.ElementsSpec(10, 3),
        model=model,
        integrator=bs.IntegratorSpec(kind="newmark", solver=solver),
        supports=(bs.SupportSpec(at="start", fix="all"),),
    )


def run(model: str, solver: str, steps: int) -> dict:
    """Run ``steps`` steps of one variant; return its timings, counters and final tip displacement."""
    beam = BeamStructure(rod(model, solver), MPI.COMM_WORLD, dt=DT)
    t0 = time.perf_counter()
    beam.initialize()
    beam.model.initialize()
    t_init = time.perf_counter() - t0
    n = beam.read("rod", "surface_position").shape[0]
    m_p = RHO_P * 4.0 / 3.0 * math.pi * R_P**3
    peak, duration = V_P * math.sqrt(m_p * EPS_N), math.pi * math.sqrt(m_p / EPS_N)
    force = np.zeros((n, 3))
    iterations = 0
    MPI.COMM_WORLD.Barrier()
    t0 = time.perf_counter()
    for k in range(steps):
        t_mid = (k + 0.5) * DT
        force[-1, 0] = -peak * math.sin(math.pi * t_mid / duration) if t_mid < duration else 0.0
        beam.write("rod", "contact_force", force)
        beam.advance(DT)
        iterations += beam.model.integrator.solver.n_solve
        beam.model.integrator.solver.n_solve = 0
    MPI.COMM_WORLD.Barrier()
    elapsed = time.perf_counter() - t0
    tip = beam.model.node_displacements()[-1]
    counters = beam.model.integrator.counters
    beam.finalize()
    return {"per_step": elapsed / steps, "init": t_init, "iterations": iterations / steps,
            "factor": counters["factor"], "tip": tip}


def main() -> None:
    """Run the three variants and print the table (rank 0)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    args = parser.parse_args()
    variants = [("linear", "linear", "linear model (baseline)"), ("nonlinear", "newton", "full Newton"),
                ("nonlinear", "modified", "modified Newton")]
    results = {label: run(model, solver, args.steps) for model, solver, label in variants}
    if MPI.COMM_WORLD.rank != 0:
        return
    base = results["linear model (baseline)"]["per_step"]
    print(f"paper rod 6.1: 10 three-node elements, dt = {DT:g} s, {args.steps} steps, "
          f"{MPI.COMM_WORLD.size} rank(s)")
    print(f"{'variant':26s} {'ms/step':>9s} {'x linear':>9s} {'solves/step':>12s} {'factorizations':>15s} "
          f"{'init s':>7s}  tip displacement [m]")
    for label, r in results.items():
        print(f"{label:26s} {1e3 * r['per_step']:9.3f} {r['per_step'] / base:9.2f} {r['iterations']:12.2f} "
              f"{r['factor']:15d} {r['init']:7.2f}  {np.array2string(r['tip'], precision=4)}")


if __name__ == "__main__":
    main()
