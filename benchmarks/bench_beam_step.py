# SPDX-License-Identifier: GPL-3.0-or-later
"""The rod of case 6.1 alone: time per step of its solve under the loads of the coupled run.

What ``gipsy bench`` calls "structure alone", for cases/rod_impact (nonlinear rod, 10 three-node
elements, modified Newton, Newmark, ``interface_loads: mean``), with a baseline from the same run:

1. the coupled case is run once for ``--steps`` steps and the contact loads the rod is solved
   under are recorded (the steps it sleeps through are not solved and not replayed);
2. each variant replays them in a fresh process, ``--runs`` times, interleaved: ``current`` (this
   checkout) and, with ``--baseline DIR``, the adapter package of another revision, imported in
   place of this one (``DIR/gipsy_dolfinx``; the core is this checkout's);
3. only ``advance`` is timed (the coupling's reads of positions and velocities are timed apart).

Prints the median per-step times (and each run's), the ratio to the baseline, the machine load
(``os.getloadavg``, before and after) and the largest difference of the node displacements and
velocities over every step against the baseline (bitwise equality is reported as 0).

    git archive REV adapters/dolfinx | tar -x -C /tmp/base
    mv /tmp/base/adapters/dolfinx /tmp/base/gipsy_dolfinx
    docker/env.sh python3 benchmarks/bench_beam_step.py --baseline /tmp/base [--steps 5000] [--runs 3]

``--ab`` (``--ab native``) compares, in one process, the beam's compiled Newton solve and Newmark
update (:mod:`gipsy_dolfinx.beam_native`) with the Python path (``GIPSY_BEAM_NATIVE=0``): two rods
advanced in turn under the same loads, step by step, and the largest differences of their
positions and velocities. ``--ab kernel`` compares, both compiled, the residual kernel built with
dolfinx's default flags and with ``-O3 -march=native`` (measured: the same speed, the same bits).
``--ab forms`` compares the internal forces as UFL's derivative of the strain energy
(``BeamModel.energy_derivative = True``, the form before issue 18) with the written-out virtual
work (the default): two rods advanced in turn under the same loads, step by step, so that both see
the same machine load (wall times of separate processes on the shared machine scatter by 2x).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"


def record(steps: int, path: Path) -> int:
    """Run the coupled case for ``steps`` steps; save the rod's recorded loads to ``path``."""
    from gipsy_cosim.bench import LoadRecorder
    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(str(CASE), ["output.paraview=false"])
    with tempfile.TemporaryDirectory() as tmp:
        sim = build(scene, scene_to_yaml(raw), Path(tmp), CASE.parent)
        try:
            link = sim.coupling.links[0]
            rec = LoadRecorder(link.participant)
            link.participant = rec
            sim.coupling.initialize()
            for i in range(steps):
                rec.step = i
                sim.coupling.step()
        finally:
            sim.finalize()
    hist = rec.history
    fields = {k: np.array([f[k] for _, f in hist]) for k in ("contact_force", "contact_moment")
              if all(k in f for _, f in hist)}
    np.savez(path, step=np.array([s for s, _ in hist]), **fields)
    return len(hist)


def replay(loads: Path, out: Path) -> None:
    """Replay the recorded loads on a fresh rod; save the timings and the state of every step."""
    from mpi4py import MPI

    import gipsy_dolfinx
    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.scene import load_scene

    with np.load(loads) as npz:  # into memory: an NpzFile reads its member again at each index
        data = {k: npz[k] for k in npz.files}
    scene, _ = load_scene(str(CASE), ["output.paraview=false"])
    with tempfile.TemporaryDirectory() as tmp:
        plan = Assembly(scene, CASE.parent, Path(tmp)).structures[0]
        rod = plan.build(MPI.COMM_WORLD, scene.time.dt)
        name, dt = scene.structures[0].name, scene.time.dt
        fields = [k for k in ("contact_force", "contact_moment") if k in data]
        n = data["step"].size
        per_step = np.empty(n)
        per_read = np.empty(n)
        per_cpu = np.empty(n)
        disp = np.empty((n,) + data["contact_force"].shape[1:])
        vel = np.empty_like(disp)
        clock, cpu = time.perf_counter, time.process_time
        x0 = rod.read(name, "surface_position")
        for k in range(n):
            for f in fields:
                rod.write(name, f, data[f][k])
            c0, t0 = cpu(), clock()
            rod.advance(dt)
            t1, c1 = clock(), cpu()
            x = rod.read(name, "surface_position")
            v = rod.read(name, "surface_velocity")
            t2 = clock()
            per_step[k], per_read[k], per_cpu[k] = t1 - t0, t2 - t1, c1 - c0
            disp[k], vel[k] = x - x0, v
        rod.finalize()
    np.savez(out, per_step=per_step, per_read=per_read, per_cpu=per_cpu, disp=disp, vel=vel,
             source=str(Path(gipsy_dolfinx.__file__).parent))


#: ``--ab`` comparisons: (old, new) variant names and how each rod is built
AB = {
    # the beam's Newton solve and Newmark update in one compiled call (beam_native) against the
    # Python path (GIPSY_BEAM_NATIVE=0)
    "native": ("python", "native"),
    # the internal forces as UFL's derivative of the strain energy against their written-out variation
    "forms": ("energy_derivative", "virtual_work"),
    # the compiled solve with the residual kernel compiled by dolfinx's default flags (-O2) against
    # -O3 -march=native (native_kernels.residual_jit_options)
    "kernel": ("native_O2", "native_O3"),
}


def _build_variant(v: str, scene, tmp: str, dt: float):
    """A rod of case 6.1 for variant ``v`` of :data:`AB`."""
    from mpi4py import MPI

    from gipsy_cosim.assembly import Assembly
    from gipsy_dolfinx.beam_model import BeamModel

    old_env = os.environ.get("GIPSY_BEAM_NATIVE")
    os.environ["GIPSY_BEAM_NATIVE"] = "0" if v == "python" else "1"
    BeamModel.energy_derivative = v == "energy_derivative"
    if v == "native_O3":  # read by integrators.make_solver; a class attribute for this build only
        from gipsy_dolfinx.native_kernels import residual_jit_options

        BeamModel.residual_jit_options = residual_jit_options(None)
    try:
        rod = Assembly(scene, CASE.parent, Path(tmp)).structures[0].build(MPI.COMM_WORLD, dt)
    finally:
        BeamModel.energy_derivative = False
        if "residual_jit_options" in vars(BeamModel):
            del BeamModel.residual_jit_options
        if old_env is None:
            del os.environ["GIPSY_BEAM_NATIVE"]
        else:
            os.environ["GIPSY_BEAM_NATIVE"] = old_env
    return rod


def replay_ab(loads: Path, runs: int, what: str = "native") -> dict:
    """Two variants of :data:`AB` in one process, step by step in turn (``--ab``; see the docstring).

    ``native``: the compiled solve against the Python path; ``forms``: ``energy_derivative`` (UFL's
    derivative of the strain energy, the form before issue 18) against the written-out virtual
    work. Each run builds both rods afresh and advances them under the same loads, alternating which
    goes first, so both see the same machine load.
    """
    from gipsy_cosim.scene import load_scene

    with np.load(loads) as npz:
        data = {k: npz[k] for k in npz.files}
    scene, _ = load_scene(str(CASE), ["output.paraview=false"])
    name, dt = scene.structures[0].name, scene.time.dt
    fields = [k for k in ("contact_force", "contact_moment") if k in data]
    n = data["step"].size
    old, new = AB[what]
    variants = (old, new)
    wall: dict[str, list[float]] = {v: [] for v in variants}
    cpu: dict[str, list[float]] = {v: [] for v in variants}
    disp = {v: np.empty((n,) + data["contact_force"].shape[1:]) for v in variants}
    vel = {v: np.empty((n,) + data["contact_force"].shape[1:]) for v in variants}
    clock, cpu_clock = time.perf_counter, time.process_time
    for _ in range(runs):
        rods = {}
        with tempfile.TemporaryDirectory() as tmp:
            for v in variants:
                rods[v] = _build_variant(v, scene, tmp, dt)
            x0 = rods[new].read(name, "surface_position")
            w_sum = dict.fromkeys(variants, 0.0)
            c_sum = dict.fromkeys(variants, 0.0)
            order = list(variants)
            for k in range(n):
                for v in order if k % 2 == 0 else order[::-1]:
                    rod = rods[v]
                    for f in fields:
                        rod.write(name, f, data[f][k])
                    c0, t0 = cpu_clock(), clock()
                    rod.advance(dt)
                    t1, c1 = clock(), cpu_clock()
                    w_sum[v] += t1 - t0
                    c_sum[v] += c1 - c0
                    disp[v][k] = rod.read(name, "surface_position") - x0
                    vel[v][k] = rod.read(name, "surface_velocity")
            for v, rod in rods.items():
                wall[v].append(w_sum[v] / n)
                cpu[v].append(c_sum[v] / n)
                solver = rod.model.integrator.solver
                native = getattr(solver, "native_solves", None)
                if native is not None:
                    finish = "compiled" if rod.model._native_finish else "Python"
                    print(f"{v}: {native} of {n} solves compiled ({solver.native_reason or 'set up'}), "
                          f"end of step {finish}")
                rod.finalize()
    return {"steps": n, "wall": wall, "cpu": cpu, "old": old, "new": new,
            "disp_diff": _diff(disp[new], disp[old]), "vel_diff": _diff(vel[new], vel[old])}


def _child(variant: str, baseline: str | None, loads: Path, out: Path) -> dict:
    env = dict(os.environ)
    if variant == "baseline":
        env["PYTHONPATH"] = os.pathsep.join(p for p in (baseline, env.get("PYTHONPATH")) if p)
    subprocess.run([sys.executable, __file__, "--replay", str(loads), "--out", str(out)], env=env, check=True)
    d = np.load(out)
    return {k: d[k] for k in d.files}


def _diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference relative to the largest magnitude (0 if bitwise equal)."""
    if a.tobytes() == b.tobytes():
        return 0.0
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _report_ab(loads: Path, runs: int, json_path: str | None, what: str) -> None:
    """Run and print :func:`replay_ab`."""
    load_before = os.getloadavg()
    fig = replay_ab(loads, runs, what)
    fig["load_before"], fig["load_after"] = load_before, os.getloadavg()
    old, new = fig["old"], fig["new"]
    print(f"case 6.1 rod alone, {old} and {new} in one process in turn: {fig['steps']} solved steps, "
          f"{runs} runs")
    print(f"load average (1, 5, 15 min): before {fig['load_before']}, after {fig['load_after']}")
    for v in fig["wall"]:
        w, c = fig["wall"][v], fig["cpu"][v]
        fig[f"{v}_median"] = statistics.median(w)
        fig[f"{v}_cpu_median"] = statistics.median(c)
        print(f"{v:18s} advance {1e3 * statistics.median(w):7.4f} ms/step wall (runs: "
              f"{', '.join(f'{1e3 * t:.4f}' for t in w)}), {1e3 * statistics.median(c):7.4f} ms/step CPU "
              f"(runs: {', '.join(f'{1e3 * t:.4f}' for t in c)})")
    ratio = fig[f"{new}_median"] / fig[f"{old}_median"]
    cpu_ratio = fig[f"{new}_cpu_median"] / fig[f"{old}_cpu_median"]
    fig["ratio"], fig["cpu_ratio"] = ratio, cpu_ratio
    print(f"{new} / {old} = {ratio:.3f} wall ({1 / ratio:.2f}x faster), {cpu_ratio:.3f} CPU "
          f"({1 / cpu_ratio:.2f}x faster); over every step, relative to the largest value: displacements "
          f"differ by {fig['disp_diff']:.3e}, velocities by {fig['vel_diff']:.3e} (0 = bitwise)")
    if json_path:
        Path(json_path).write_text(json.dumps(fig, indent=1, default=float))


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="coupling steps recorded (5000: 10 ms)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--baseline", help="a folder holding another revision's gipsy_dolfinx")
    ap.add_argument("--loads", help="reuse a recorded load history (.npz)")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--ab", nargs="?", const="native", choices=sorted(AB),
                    help="in one process, two rods advanced in turn step by step (robust under load): "
                         "native (default): the compiled Newton solve and Newmark update against the Python "
                         "path; forms: the internal forces as UFL's derivative of the energy against the "
                         "written-out virtual work")
    ap.add_argument("--replay", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.replay:
        replay(Path(args.replay), Path(args.out))
        return
    with tempfile.TemporaryDirectory() as tmp:
        loads = Path(args.loads) if args.loads else Path(tmp) / "loads.npz"
        if not loads.exists():
            record(args.steps, loads)
        if args.ab:
            _report_ab(loads, args.runs, args.json, args.ab)
            return
        variants = ["current"] + (["baseline"] if args.baseline else [])
        load_before = os.getloadavg()
        runs: dict[str, list[dict]] = {v: [] for v in variants}
        for r in range(args.runs):
            for v in variants if r % 2 == 0 else variants[::-1]:
                runs[v].append(_child(v, args.baseline, loads, Path(tmp) / f"{v}{r}.npz"))
        load_after = os.getloadavg()
    fig: dict = {"load_before": load_before, "load_after": load_after, "variants": {}}
    n = runs["current"][0]["per_step"].size
    print(f"case 6.1 rod alone: {n} solved steps replayed, {args.runs} runs per variant (interleaved)")
    print(f"load average (1, 5, 15 min): before {load_before}, after {load_after}")
    for v, rs in runs.items():
        totals = [float(r["per_step"].sum()) / n for r in rs]
        cpus = [float(r["per_cpu"].sum()) / n for r in rs]
        reads = [float(r["per_read"].sum()) / n for r in rs]
        med, cpu_med = statistics.median(totals), statistics.median(cpus)
        fig["variants"][v] = {"per_step": totals, "median": med, "cpu": cpus, "cpu_median": cpu_med,
                              "read_median": statistics.median(reads), "source": str(rs[0]["source"])}
        walls = ", ".join(f"{1e3 * t:.4f}" for t in totals)
        cpu_runs = ", ".join(f"{1e3 * t:.4f}" for t in cpus)
        print(f"{v:9s} advance {1e3 * med:7.4f} ms/step wall (runs: {walls}), "
              f"{1e3 * cpu_med:7.4f} ms/step CPU (runs: {cpu_runs}); "
              f"reads {1e3 * statistics.median(reads):.4f} ms/step wall; from {rs[0]['source']}")
    if "baseline" in runs:
        cur, base = runs["current"][0], runs["baseline"][0]
        ratio = fig["variants"]["current"]["median"] / fig["variants"]["baseline"]["median"]
        fig["ratio"] = ratio
        cur_v, base_v = fig["variants"]["current"], fig["variants"]["baseline"]
        fig["cpu_ratio"] = cur_v["cpu_median"] / base_v["cpu_median"]
        fig["disp_diff"], fig["vel_diff"] = _diff(cur["disp"], base["disp"]), _diff(cur["vel"], base["vel"])
        print(f"current / baseline = {ratio:.3f} wall ({1 / ratio:.2f}x faster), {fig['cpu_ratio']:.3f} CPU "
              f"({1 / fig['cpu_ratio']:.2f}x faster)")
        print(f"largest difference over every step, relative to the largest value: displacement "
              f"{fig['disp_diff']:.3e}, velocity {fig['vel_diff']:.3e} (0 = bitwise)")
    same = all(_diff(r["disp"], runs["current"][0]["disp"]) == 0 for r in runs["current"])
    print(f"current runs agree bitwise with each other: {same}")
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=1, default=float))


if __name__ == "__main__":
    main()
