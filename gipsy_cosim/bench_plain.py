# SPDX-License-Identifier: GPL-3.0-or-later
"""``gipsy bench`` for a scene with nothing to couple: ``gipsy run`` against a plain LIGGGHTS script.

Both run the scene's whole time span (``time.end``) in this process's working folder:

1. **gipsy run**: :meth:`Simulation.run <gipsy_cosim.run.Simulation.run>` with its output frames,
   the monitor and the stop flag, as ``gipsy run`` does; timed from the run's start (engine set-up
   excluded). ``stepping`` is that wall time less the output stage (frames, results.h5).
2. **plain LIGGGHTS**: the ``liggghts`` executable (``liggghts -in``) on the same generated input
   (the commands gipsy sent, ``input.liggghts``), with the particle sizes, masses and initial
   velocities gipsy sets through the library written as ``set``/``velocity`` commands, then one
   ``run N`` of the same DEM steps and nothing else (no output, no coupling fix). Its figure is
   LIGGGHTS' own "Loop time" of that run.

The figure: gipsy run stepping / plain loop time (and with its output). Serial only: under MPI
the plain script is not run (a second mpirun inside mpirun is not portable).
"""

from __future__ import annotations

import math
import re
import resource
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["gipsy_run", "plain_script", "plain_liggghts"]

_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs? for (\d+) steps")


def gipsy_run(scene: Any, raw: str, out: Path, base: Path, comm: Any) -> tuple[dict[str, Any], str | None]:
    """The whole run as ``gipsy run`` makes it; its figures and the plain script of its input."""
    from gipsy_cosim.run import build

    sim = build(scene, raw, out, base, comm=comm)
    try:
        hooks0 = sim.dem.coupling_timers()["fix_hooks"]
        comm.Barrier()
        t0, cpu0 = time.perf_counter(), time.process_time()
        sim.start()
        sim.run()
        comm.Barrier()
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        stages = {k: v for k, v in sim.timers.as_dict().items() if k != "setup"}
        script = plain_script(sim, scene.n_steps) if sim.rank == 0 else None
        fig = {
            "wall": wall,
            "stepping": wall - stages.get("output", 0.0),
            "cpu": cpu,  # process CPU time of the run, output included [s]
            "stages": stages,
            # the coupling fix's per-step work inside the DEM stage (energy books, drag, shells)
            "fix_hooks": sim.dem.coupling_timers()["fix_hooks"] - hooks0,
            "long_runs": sim._free.runs,
            "steps_in_long_runs": sim._free.steps,
        }
        return fig, script
    finally:
        sim.close()


def plain_script(sim: Any, coupling_steps: int) -> str:
    """The generated input, the library-set particle values as commands, and one ``run`` (rank 0)."""
    eng = sim.dem
    lay = eng.layout
    lines = Path(eng.lmp.input).read_text().splitlines()
    if lay.nparticles:  # set where gipsy sets them: after the atoms, before the groups and fixes
        v, w = np.asarray(lay.velocities, dtype=float), np.asarray(lay.spins, dtype=float)
        r = np.asarray(lay.radii)
        d = [float(x) for x in 2.0 * r]
        rho = [float(x) for x in np.asarray(lay.masses) / (4.0 / 3.0 * math.pi * r**3)]
        n = lay.nparticles
        if len(set(d)) == 1 and len(set(rho)) == 1:
            sets = [f"set atom 1*{n} diameter {d[0]!r} density {rho[0]!r}"]
        else:
            sets = [f"set atom {k + 1} diameter {d[k]!r} density {rho[k]!r}" for k in range(n)]
        at = next(k for k, ln in enumerate(lines) if ln.startswith("group particles"))
        if np.all(v == v[0]) and np.all(w == 0.0):
            vel = ["velocity particles set {!r} {!r} {!r} units box".format(*(float(c) for c in v[0]))]
        else:  # one line per particle (each `set` scans the atoms: for bench-sized scenes)
            vel = [
                "set atom {} vx {!r} vy {!r} vz {!r} omegax {!r} omegay {!r} omegaz {!r}".format(
                    k + 1, *(float(c) for c in v[k]), *(float(c) for c in w[k])
                )
                for k in range(n)
            ]
        lines = [*lines[:at], *sets, lines[at], *vel, *lines[at + 1 :]]
    steps = int(round(coupling_steps * sim.scene.time.dt / eng.spec.dt))
    lines.append(f"run {steps}")
    return "\n".join(lines) + "\n"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def plain_liggghts(script: str, folder: Path) -> dict[str, Any]:
    """Run ``liggghts -in`` on ``script`` in ``folder``: its loop time, process wall and CPU [s].

    The script is also run with ``run 0`` for its last line (the set-up alone): ``loop_cpu`` is
    the CPU time of the whole script less that of its set-up.
    """
    exe = shutil.which("liggghts")
    if exe is None:
        return {"skipped": "no liggghts executable on PATH"}
    # absolute: liggghts runs in the folder, and a relative --out (the default output folder of a
    # scene given by a relative path) named the script from the wrong place ("Cannot open input")
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    out: dict[str, Any] = {}
    for name, text in (("setup", script.rsplit("run ", 1)[0] + "run 0\n"), ("plain", script)):
        path = folder / f"{name}.liggghts"
        path.write_text(text)
        log = folder / f"{name}.log"
        t0, cpu0 = time.perf_counter(), _children_cpu()
        # not "-screen none": LIGGGHTS 3.8 reading a mesh wall's file prints to the screen pointer
        # unchecked (InputMeshTri::meshtrifile), a segmentation fault when there is no screen
        cmd = [exe, "-in", str(path), "-log", str(log), "-screen", str(folder / f"{name}.screen")]
        res = subprocess.run(cmd, cwd=folder, capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
        text_log = log.read_text() if log.exists() else ""
        loops = _LOOP.findall(text_log)
        if res.returncode != 0 or not loops:
            said = (text_log or res.stderr)[-500:]
            return {"skipped": f"liggghts -in failed (exit {res.returncode}): {said}"}
        out[name] = (float(loops[-1][0]), int(loops[-1][2]), wall, cpu, str(path))
    loop, steps, wall, cpu, path = out["plain"]
    return {
        "loop": loop, "steps": steps, "process_wall": wall, "process_cpu": cpu,
        "loop_cpu": cpu - out["setup"][3], "script": path,
    }
