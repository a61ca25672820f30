# SPDX-License-Identifier: GPL-3.0-or-later
"""The nonlinear shell's Newton step on a 6.2-like chute: iterations and time per step, per option.

The chute of case 6.2 (``cases/grains_on_shell``: the circular trough, aluminium, 1 mm, clamped at
x = 0, Newmark, dt = 1e-4 s, modified Newton to 1e-8), the reduced mesh (120 T6) or the paper's
(3000 T6), under a grains-like load instead of the DEM: the grains' weight (0.171 N) lands on the
trough's middle strip over 5 ms from t = 2 ms, spread over its nodes with weights drawn anew at
every step (seeded: every option sees the same loads) and relaxed in time with w = 0.1 as the
coupling does, so the load is as rough as the grains'. Each option has its own shell; all are
first run through the landing (``--warmup`` steps), then timed over ``--steps`` steps, the
options taking turns, ``--repeats`` times (the median is printed, with the ratio to the first
option, the old path, or to ``--baseline``, timed in the same turns), beside the CPU time per step
of the busiest rank (which a loaded machine inflates much less than the wall time). The tip (the
largest downward displacement at the end) is printed against the baseline's.

Options (``--options``, default all):

``old``           LU, no predictor, tolerance relative to the first increment (before this bench)
``step``          the test against the step's own increment (``reference="step"``, with the
                  error estimated from the contraction), no predictor: the shell's default
``step+ca``       ... and the constant-acceleration predictor
``step+en``       ... and the explicit Newmark predictor
``ldlt``          step with MUMPS' symmetric LDL^T instead of LU
``blr``           step with MUMPS' block low-rank LU (ICNTL(35) = 2, CNTL(7) = 1e-8)
``refresh10``     step with a new factorization every 10 steps
``step-O2``       step with the residual compiled with dolfinx's default flags (``-O2``), as
                  before :mod:`gipsy_dolfinx.native_kernels`; every other option's residual is
                  compiled for this machine (``-O3 -march=native``)
``prev``          step as it was before session 5: MUMPS' LU always, and the error estimated
                  from this solve's rates only (no learned rates, :mod:`gipsy_dolfinx.step_test`)
``lu``            step (with learned rates) but MUMPS' LU always (no :mod:`gipsy_dolfinx.symmetric_factor`)
``nolearn``       step (LDL^T when symmetric) without learned rates
``field``         step with the stored rotation evaluated by the residual's kernel at every
                  assembly, as before session 9 (:mod:`gipsy_dolfinx.shell_stored_points`)
``amf``, ``amd``  step with MUMPS' AMF (ICNTL(7) = 2) or AMD (0) ordering instead of its default

Every option but ``prev``, ``lu`` and ``nolearn`` has the shell's defaults for these two: LDL^T
when the Jacobian is symmetric (here it is) and learned rates.

Also printed: the cost of a residual assembly, of a Jacobian assembly and of a solve with the
kept factorization (medians of 5), the pieces a Krylov solve preconditioned by the kept
factorization would be made of, and the machine's load (``uptime``).

    docker/env.sh [mpirun -n 2] python3 benchmarks/bench_shell_newton.py [--mesh reduced|paper]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from gipsy_cosim.scene.loading import load_scene
from gipsy_dolfinx.factorizations import use_factorization
from gipsy_dolfinx.shell_model import ShellModel
from gipsy_dolfinx.shell_plugin import shell_spec
from gipsy_dolfinx.shell_structure import ShellStructure

CASE = Path(__file__).resolve().parent.parent / "cases" / "grains_on_shell"
DT = 1e-4
WEIGHT = 0.171  # N: the paper case's 2080 grains

#: option -> (predictor, reference, factorization, blr tolerance, refresh every n steps,
#: residual compiled for this machine)
OPTIONS = {
    "old": ("none", "first", "lu", None, 0, True),
    "step": ("none", "step", "lu", None, 0, True),
    "step+ca": ("constant_acceleration", "step", "lu", None, 0, True),
    "step+en": ("explicit_newmark", "step", "lu", None, 0, True),
    "ldlt": ("none", "step", "ldlt", None, 0, True),
    "blr": ("none", "step", "lu", 1e-8, 0, True),
    "refresh10": ("none", "step", "lu", None, 10, True),
    "step-O2": ("none", "step", "lu", None, 0, False),
    "prev": ("none", "step", "lu", None, 0, True),
    "lu": ("none", "step", "lu", None, 0, True),
    "nolearn": ("none", "step", "lu", None, 0, True),
    "amf": ("none", "step", "lu", None, 0, True),
    "amd": ("none", "step", "lu", None, 0, True),
    "field": ("none", "step", "lu", None, 0, True),
}
#: options with another MUMPS ordering (ICNTL(7)) for the kept factorization: 2 AMF, 0 AMD
ORDERINGS = {"amf": 2, "amd": 0}
#: options with MUMPS' LU always (no LDL^T for a symmetric Jacobian), and without learned rates
ALWAYS_LU = ("old", "prev", "lu")
NO_LEARNED_RATES = ("prev", "nolearn")


class Run:
    """One option's shell, stepped under the shared load history."""

    def __init__(self, spec, option: str) -> None:
        predictor, reference, factor, blr, refresh, native = OPTIONS[option]
        self.refresh = refresh
        self.s = ShellStructure(spec, MPI.COMM_WORLD)
        self.s.predictor, self.s.newton_reference = predictor, reference  # instance, not class
        ShellModel.stored_at_points = option != "field"  # read when the model is built, in initialize
        try:
            self.s.initialize()
        finally:
            ShellModel.stored_at_points = True
        if not native:  # dolfinx's default compile flags for the residual
            self.s.model.residual_jit_options = self.s.model.jit_options
        if option in ALWAYS_LU:
            self.s.model.solver_class = None  # the generic solver classes: LU
        self.s.integrator = self.s._make_integrator(DT)
        if option in ORDERINGS:  # read when the solver's KSP is made (again, for LDL^T)
            from petsc4py import PETSc

            PETSc.Options()[self.s.integrator.solver.prefix + "mat_mumps_icntl_7"] = ORDERINGS[option]
        if option in NO_LEARNED_RATES:
            self.s.integrator.solver._step.window = 0
        if factor != "lu" or blr is not None:
            use_factorization(self.s.integrator.solver, factor, blr)
        x = self.s.coupling.reference_points
        self.strip = np.abs(x[:, 1]) < 0.02  # the trough's middle strip
        self.applied = np.zeros((self.s.n_points, 3))
        self.step = 0

    def load(self) -> np.ndarray:
        """The grains-like load of this step (the same sequence for every option)."""
        rng = np.random.default_rng(1000 + self.step)
        t = self.step * DT
        ramp = min(1.0, max(0.0, (t - 0.002) / 0.005))
        w = rng.random(self.s.n_points) * self.strip
        f = np.zeros_like(self.applied)
        f[:, 2] = -WEIGHT * ramp * w / w.sum()
        self.applied += 0.1 * (f - self.applied)
        return self.applied

    def advance(self, n: int) -> tuple[float, float, float]:
        """``n`` steps: (wall time per step, CPU time per step of the busiest rank, iterations per step)."""
        its = 0
        comm = MPI.COMM_WORLD
        comm.Barrier()
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(n):
            self.s.write(self.s.name, "contact_force", self.load())
            if self.refresh and self.step % self.refresh == 0:
                self.s.integrator.solver.invalidate()
            self.s.advance(DT)
            its += self.s.last_result.iterations
            self.step += 1
        cpu = comm.allreduce(time.process_time() - c0, op=MPI.MAX)  # before the barrier: no waiting in it
        comm.Barrier()
        return (time.perf_counter() - t0) / n, cpu / n, its / n

    def tip(self) -> float:
        """The largest downward displacement now [m]."""
        return float(self.s.node_values()[:, 2].min())


def _pieces(run: Run) -> dict[str, float]:
    """Median cost of a residual, a Jacobian and a kept-factor solve (the old path's shell)."""
    solver = run.s.integrator.solver
    comm = MPI.COMM_WORLD

    def med(fn, n=5):
        ts = []
        for _ in range(n):
            comm.Barrier()
            t0 = time.perf_counter()
            fn()
            comm.Barrier()
            ts.append(time.perf_counter() - t0)
        return statistics.median(ts)

    out = {"residual assembly": med(solver.assemble_rhs),
           "solve with the kept factorization": med(lambda: solver.ksp.solve(solver.b, solver.du))}
    out["Jacobian assembly"] = med(solver.assemble_jacobian, 3)
    solver.ksp.solve(solver.b, solver.du)  # refactorizes (the old path's next steps start afresh)
    return out


def main() -> None:
    """Run the options in turns and print the table (rank 0)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", choices=("reduced", "paper"), default="reduced")
    ap.add_argument("--warmup", type=int, default=80, help="steps before timing (the landing: 70)")
    ap.add_argument("--steps", type=int, default=30, help="timed steps per turn")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--options", nargs="+", default=list(OPTIONS), choices=list(OPTIONS))
    ap.add_argument("--baseline", default="old", choices=list(OPTIONS),
                    help="the option the others are compared with (run first in each turn)")
    ap.add_argument("--tolerance", type=float, default=None, help="Newton's tolerance (the case's: 1e-8)")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    yaml = CASE / ("case.yaml" if args.mesh == "paper" else "case_reduced.yaml")
    scene, _ = load_scene(yaml)
    # the loads go to the nodes (contact_side mid): the DEM's face points are not needed here
    spec = dataclasses.replace(shell_spec(scene, 0, CASE), contact_side="mid")
    if args.tolerance is not None:
        spec = dataclasses.replace(spec, newton=dataclasses.replace(spec.newton, tolerance=args.tolerance))
    ref = args.baseline
    options = [ref] + [o for o in args.options if o != ref]
    runs = {o: Run(spec, o) for o in options}
    for r in runs.values():
        r.advance(args.warmup)
    times: dict[str, list[float]] = {o: [] for o in options}
    cpus: dict[str, list[float]] = {o: [] for o in options}
    its: dict[str, list[float]] = {o: [] for o in options}
    for _ in range(args.repeats):
        for o, r in runs.items():
            t, c, i = r.advance(args.steps)
            times[o].append(t)
            cpus[o].append(c)
            its[o].append(i)
    pieces = _pieces(runs[ref])
    tips = {o: r.tip() for o, r in runs.items()}
    if comm.rank == 0:
        n_cells = len(spec.surface_mesh().cells)
        print(f"bench_shell_newton: case 6.2's chute ({args.mesh}: {n_cells} T6, "
              f"{runs[ref].s.integrator.solver.A.getSize()[0]} unknowns), {comm.size} rank(s), "
              f"{args.warmup} warm-up steps, {args.repeats} x {args.steps} timed steps each, "
              f"Newton tolerance {spec.newton.tolerance:g}")
        print(f"  load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} "
              "(1, 5, 15 min)")
        base, base_cpu = statistics.median(times[ref]), statistics.median(cpus[ref])
        print(f"  {'option':<10s} {'it/step':>8s} {'ms/step':>9s} {'/ ' + ref:>9s} {'CPU ms/step':>12s}"
              f" {'/ ' + ref:>9s} {'tip rel. to ' + ref:>18s} {'tip [m]':>13s}")
        for o in options:
            t, c = statistics.median(times[o]), statistics.median(cpus[o])
            rel = (tips[o] - tips[ref]) / abs(tips[ref])
            print(f"  {o:<10s} {statistics.median(its[o]):8.2f} {1e3 * t:9.1f} {t / base:9.3f}"
                  f" {1e3 * c:12.1f} {c / base_cpu:9.3f} {rel:18.1e} {tips[o]:13.6e}")
        for k, v in pieces.items():
            print(f"  {k:<34s} {1e3 * v:8.2f} ms")
    for r in runs.values():
        r.s.finalize()


if __name__ == "__main__":
    main()
