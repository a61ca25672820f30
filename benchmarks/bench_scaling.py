# SPDX-License-Identifier: GPL-3.0-or-later
"""How the 6.2 family's cost grows with the grains and the shell's nodes, serially and on 2 ranks.

The scenes are case 6.2 (``cases/grains_on_shell/case_reduced.yaml``: the same grains, contact,
shell material, dt and sub-steps) with

- ``N`` grains (2 000, 8 000, 32 000) packed on a cubic lattice (85 % of its sites drawn at random)
  in a cylinder coaxial with the trough, radius 39 mm (centres 0.5 mm above the chute's top face),
  whose length grows with ``N`` (the pack has the same density at every size), centred at
  x = 75 mm, moving down at 0.5 m/s: the first layer lands within the warm-up, and the measured
  window is the pile pressing onto the chute;
- the chute meshed by ``make_mesh.py`` at 50 x 30 (6161 nodes, the paper's mesh) or 100 x 60
  (24 321 nodes); no container (the floor stays).

Each run is its own process (``mpirun -n 2`` for 2 ranks): engines built, ``--warmup`` coupling steps,
then ``--steps`` timed ones. Per run: the wall time per coupling step and its stages (structure,
DEM, exchange, manager = ``coupling``), the DEM stage split by the LIGGGHTS helper's clocks, each
rank's peak resident memory (``ru_maxrss``) and its CPU time, the bytes each rank sends into the
per-step collectives of the shell's gathers (counted by a proxy around its communicator, outside
the hot path), and the machine's load average before and after. The runs are interleaved over the
repeats (a change of load hits every size alike); the table gives medians.

    docker/env.sh python3 benchmarks/bench_scaling.py --out /tmp/scaling [--repeat 3] [--steps 100]
    docker/env.sh python3 benchmarks/bench_scaling.py --plain --out /tmp/scaling   # DEM vs plain LIGGGHTS

``--plain``: the same packs on the chute frozen as a mesh wall (its mid-surface as an STL, same
penalty contact), serial, ``gipsy run`` (``bench_plain.gipsy_run``) against ``liggghts -in`` on the
same generated input: particle-steps per second of both.
No threshold: the figures are the result.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml"
MESHES = {"6k": (50, 30), "25k": (100, 60)}
RADIUS = 1.0e-3  # the grains' radius [m] (case 6.2)
GAP = 0.05  # the packer's default gap (adapters/liggghts/packing.py)
CYL_R = 0.039  # the pack's cylinder [m]: centres at most 38 mm from the trough's axis
FILL = 0.85  # fraction of the lattice's sites drawn


# ---------------------------------------------------------------------------- scenes
def slice_sites() -> int:
    """Lattice sites in one slice (cell h) of the cylinder whose spheres lie wholly inside it."""
    h = 2.0 * RADIUS * (1.0 + GAP)
    k = np.arange(-40, 41)
    y, z = np.meshgrid((k + 0.5) * h, (k + 0.5) * h)
    return int(np.count_nonzero(np.hypot(y, z) <= CYL_R - RADIUS))


def pack_length(n: int) -> float:
    """The cylinder's length [m] holding ``n`` grains at :data:`FILL` of its sites."""
    h = 2.0 * RADIUS * (1.0 + GAP)
    return (math.ceil(n / (FILL * slice_sites())) + 0.5) * h


def make_mesh(folder: Path, size: str) -> Path:
    """The chute mesh of ``size`` in ``folder`` (gmsh, make_mesh.py's chute_mesh)."""
    path = folder / f"chute_{size}.msh"
    if not path.exists():
        sys.path.insert(0, str(ROOT / "cases" / "grains_on_shell"))
        from make_mesh import chute_mesh

        chute_mesh(path, *MESHES[size])
    return path


def write_stl(mesh: Path, path: Path) -> None:
    """The mid-surface of a T6 mesh as its 4 linear sub-triangles per element (ASCII STL)."""
    import meshio

    m = meshio.read(mesh)
    cells = next(c.data for c in m.cells if c.type == "triangle6")
    c = cells
    tri = np.stack([c[:, [0, 3, 5]], c[:, [3, 1, 4]], c[:, [5, 4, 2]], c[:, [3, 4, 5]]], 1).reshape(-1, 3)
    p = m.points[tri]
    nrm = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    lines = ["solid chute"]
    for q, n in zip(p, nrm, strict=True):
        lines.append(f"facet normal {n[0]:.6e} {n[1]:.6e} {n[2]:.6e}\nouter loop")
        lines += [f"vertex {v[0]:.9e} {v[1]:.9e} {v[2]:.9e}" for v in q]
        lines.append("endloop\nendfacet")
    lines.append("endsolid chute")
    path.write_text("\n".join(lines) + "\n")


def scene_yaml(folder: Path, grains: int, mesh: str, model: str, steps: int, plain: bool) -> Path:
    """Write the scene of ``grains`` on ``mesh`` into ``folder``; its path."""
    import yaml

    d = yaml.safe_load(CASE.read_text())
    d.pop("study", None)
    d["name"] = f"scaling_{grains}_{mesh}"
    d["time"]["end"] = steps * d["time"]["dt"]
    d["output"] = {"dir": "out", "every": d["time"]["end"]}
    p = d["dem"]["particles"][0]
    p["count"] = grains
    p["arrangement"] = "lattice"
    p["region"] = {"axis": "x", "center": [0.075, 0.0, 0.04], "radius": CYL_R, "length": pack_length(grains)}
    p["velocity"] = [0.0, 0.0, -0.5]
    walls = [w for w in d["dem"]["walls"] if "plane" in w]  # the floor; no container
    msh = make_mesh(folder, mesh)
    if plain:  # the chute frozen: its mid-surface as a mesh wall, the same penalty contact
        stl = folder / f"chute_{mesh}.stl"
        if not stl.exists():
            write_stl(msh, stl)
        walls.append({"mesh": stl.name, "material": "box"})
        d.pop("structures")
        d["contact"] = [c for c in d["contact"] if "chute" not in c["between"]]
        # no coupling step: the DEM's own step is the coupled run's sub-step
        d["time"]["dt"] = d["time"]["dt"] / d.pop("coupling")["substeps"]
        # the same 0.5 mm gap below the first layer: to the mid-surface here (no faces)
        p["region"]["radius"] = CYL_R + 0.0005
    else:
        st = d["structures"][0]
        st["mesh"] = msh.name
        st["model"] = model
    d["dem"]["walls"] = walls
    path = folder / f"scene_{grains}_{mesh}{'_plain' if plain else ''}.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


# ---------------------------------------------------------------------------- one run (in its process)
class CountingComm:
    """A communicator proxy counting the bytes a rank puts into Allreduce/allgather (benchmark only)."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner
        self.calls = 0
        self.bytes = 0

    def Allreduce(self, send: Any, recv: Any, op: Any = None) -> None:  # noqa: N802 (mpi4py's name)
        """Count the buffer, then reduce."""
        from mpi4py import MPI

        buf = recv if send is MPI.IN_PLACE else send
        self.calls += 1
        self.bytes += int(np.asarray(buf).nbytes)
        self._inner.Allreduce(send, recv, op=op if op is not None else MPI.SUM)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


def one_run(scene_path: Path, warmup: int, steps: int, out: Path) -> dict[str, Any] | None:
    """Build, warm up, time ``steps`` coupling steps; figures (rank 0) or None (other ranks)."""
    from gipsy_cosim.mpi_defaults import apply

    apply()  # gipsy's MPI defaults, before MPI starts (gipsy_cosim/__init__.py does it too)
    from mpi4py import MPI

    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    comm = MPI.COMM_WORLD
    t_build = time.perf_counter()
    scene, raw = load_scene(str(scene_path), [])
    sim = build(scene, scene_to_yaml(raw), out, scene_path.parent, comm=comm)
    try:
        c = sim.coupling
        c.initialize()
        t_build = time.perf_counter() - t_build
        counters = []
        held: dict[str, int] = {}
        for link in c.links:
            surf = getattr(link.participant, "coupling", None)
            if surf is not None and hasattr(surf, "comm"):
                surf.comm = CountingComm(surf.comm)
                counters.append(surf.comm)
            buf = c.buffers[link.name]
            held[link.name] = int(sum(np.asarray(a).nbytes for a in vars(buf).values()
                                      if isinstance(a, np.ndarray)))
        for _ in range(warmup):
            c.step()
        helper = getattr(sim.dem, "coupling_timers", None)
        split0 = helper() if helper is not None else None
        hooks = getattr(getattr(sim.dem, "lmp", None), "timers", None)  # the fix's four clocks (rank 0's)
        hooks0 = hooks() if hooks is not None else None
        st0 = dict(sim.timers.as_dict())
        b0 = [(k.calls, k.bytes) for k in counters]
        comm.Barrier()
        t0, cpu0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            c.step()
        comm.Barrier()
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        st = {k: v - st0.get(k, 0.0) for k, v in sim.timers.as_dict().items() if k != "setup"}
        split = None
        if split0 is not None:
            s1 = helper()
            split = {k: s1[k] - split0[k] for k in s1}
        if hooks0 is not None and split is not None:
            h1 = hooks()
            split |= {f"hook: {k}": h1[k] - hooks0[k] for k in h1}
        shell_calls = sum(k.calls - a for k, (a, _) in zip(counters, b0, strict=True)) / steps
        shell_bytes = sum(k.bytes - b for k, (_, b) in zip(counters, b0, strict=True)) / steps
        points = {lk.name: int(len(c.buffers[lk.name].x0)) for lk in c.links}
        natoms = int(sim.dem.lmp.natoms) if hasattr(sim.dem.lmp, "natoms") else None
        refreshes = activity_refreshes(sim.dem)
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # MiB (Linux: kB)
        per_rank = comm.gather({"rss_mib": rss, "cpu": cpu}, root=0)
    finally:
        sim.finalize()
    if comm.rank != 0:
        return None
    return {
        "ranks": comm.size, "steps": steps, "warmup": warmup, "wall": wall, "cpu_rank0": cpu,
        "per_step_ms": 1e3 * wall / steps,
        "stages_ms": {k: 1e3 * v / steps for k, v in st.items()},
        "dem_split_ms": None if split is None else {k: 1e3 * v / steps for k, v in split.items()},
        "setup_s": t_build, "ranks_figures": per_rank, "points": points, "natoms": natoms,
        "shell_collectives_per_step": shell_calls, "shell_bytes_per_step_per_rank": shell_bytes,
        "buffers_bytes_per_rank": held, "substeps": scene.coupling.substeps,
        "activity_refreshes": refreshes,
    }


def activity_refreshes(dem: Any) -> dict[str, int] | None:
    """Edge/corner activity refreshes of each shell's mesh since it was made (the helper's count).

    The shape moves at every DEM step: a refresh at every step would count every DEM step so far.
    """
    lmp, surfaces = getattr(dem, "lmp", None), getattr(dem, "surfaces", None)
    if lmp is None or not hasattr(lmp, "shell_activity") or not surfaces:
        return None
    return {
        name: lmp.shell_activity(s.index, len(s.spec.triangles))[2]
        for name, s in surfaces.items()
        if hasattr(s.spec, "triangles")
    }


def plain_run(scene_path: Path, out: Path) -> dict[str, Any]:
    """Serial: ``gipsy run`` of the DEM-only scene against ``liggghts -in`` of its input."""
    from gipsy_cosim.mpi_defaults import apply

    apply()  # gipsy's MPI defaults, before MPI starts (gipsy_cosim/__init__.py does it too)
    from mpi4py import MPI

    from gipsy_cosim.bench_plain import gipsy_run, plain_liggghts
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(str(scene_path), [])
    run, script = gipsy_run(scene, scene_to_yaml(raw), out / "gipsy_run", scene_path.parent, MPI.COMM_WORLD)
    plain = plain_liggghts(script, out / "plain")
    dem_steps = int(round(scene.time.end / scene.dem_dt))
    return {"gipsy_stepping": run["stepping"], "gipsy_wall": run["wall"], "plain": plain,
            "dem_steps": dem_steps, "grains": scene.dem.particles[0].count}


# ---------------------------------------------------------------------------- driver
def _load() -> float:
    return os.getloadavg()[0]


def launch(args: list[str], ranks: int) -> dict[str, Any]:
    """Run this script with ``args`` in its own process (mpirun for 2 ranks); its JSON line."""
    cmd = [sys.executable, str(Path(__file__).resolve()), *args]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_COMM_WORLD", "PMIX", "PMI_"))}
    if ranks > 1:
        cmd = ["mpirun", "--oversubscribe", "-n", str(ranks), *cmd]
    l0, t0 = _load(), time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        said = f"{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}):\n{said}")
    line = [x for x in done.stdout.splitlines() if x.startswith("{")][-1]
    fig = json.loads(line)
    fig["load_before"], fig["load_after"] = l0, _load()
    fig["process_wall"] = time.perf_counter() - t0
    return fig


def slope(sizes: list[float], costs: list[float]) -> float:
    """Least-squares slope of log cost against log size."""
    return float(np.polyfit(np.log(sizes), np.log(costs), 1)[0])


def med(xs: list[float]) -> float:
    """The median."""
    return float(statistics.median(xs))


def main() -> None:
    """Command line (driver, or one run with ``--one``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/bench_scaling"))
    ap.add_argument("--grains", type=int, nargs="+", default=[2000, 8000, 32000])
    ap.add_argument("--meshes", nargs="+", default=["6k", "25k"], choices=sorted(MESHES))
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--model", default="linear", choices=["linear", "nonlinear", "auto"])
    ap.add_argument("--plain", action="store_true", help="DEM-only scenes: gipsy run against plain LIGGGHTS")
    ap.add_argument("--one", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--one-plain", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one is not None:
        fig = one_run(a.one, a.warmup, a.steps, a.out)
        if fig is not None:
            print(json.dumps(fig))
        return
    if a.one_plain is not None:
        print(json.dumps(plain_run(a.one_plain, a.out)))
        return
    a.out.mkdir(parents=True, exist_ok=True)
    combos = [(g, "6k") for g in a.grains] + [(a.grains[0], m) for m in a.meshes if m != "6k"]
    if "6k" not in a.meshes:
        combos = [(a.grains[0], m) for m in a.meshes]
    total = a.warmup + a.steps
    results: list[dict[str, Any]] = []
    log = a.out / ("plain.jsonl" if a.plain else "runs.jsonl")
    for rep in range(a.repeat):
        for g, m in combos if not a.plain else [(g, "6k") for g in a.grains]:
            scene = scene_yaml(a.out, g, m, a.model, total, a.plain)
            for r in [1] if a.plain else a.ranks:
                run_dir = a.out / f"run_{g}_{m}_{r}"
                if a.plain:
                    fig = launch(["--one-plain", str(scene), "--out", str(run_dir)], 1)
                else:
                    fig = launch(["--one", str(scene), "--out", str(run_dir), "--warmup", str(a.warmup),
                                  "--steps", str(a.steps)], r)
                utc = time.strftime("%H:%M:%S", time.gmtime())
                fig.update({"grains": g, "mesh": m, "repeat": rep, "utc": utc})
                results.append(fig)
                with log.open("a") as f:
                    f.write(json.dumps(fig) + "\n")
                print(summary_line(fig, a.plain), flush=True)
    print(table(results, a.plain))


def summary_line(f: dict[str, Any], plain: bool) -> str:
    """One run, one line."""
    if plain:
        p = f["plain"]
        return (f"{f['grains']:>6} grains plain: gipsy {f['gipsy_stepping']:.2f} s, liggghts loop "
                f"{p.get('loop', float('nan')):.2f} s, load {f['load_before']:.1f}-{f['load_after']:.1f}")
    s = f["stages_ms"]
    rss = max(x["rss_mib"] for x in f["ranks_figures"])
    return (f"{f['grains']:>6} grains, mesh {f['mesh']:>3}, {f['ranks']} rank(s): "
            f"{f['per_step_ms']:8.1f} ms/step (structure {s.get('structure', 0):.1f}, "
            f"dem {s.get('dem', 0):.1f}, exchange {s.get('exchange', 0):.2f}, "
            f"manager {s.get('coupling', 0):.2f}), rss {rss:.0f} MiB, "
            f"load {f['load_before']:.1f}-{f['load_after']:.1f}"
            + (f", activity refreshes {f['activity_refreshes']}" if f.get("activity_refreshes") else ""))


def table(results: list[dict[str, Any]], plain: bool) -> str:
    """Medians over the repeats, and the fitted slopes."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for f in results:
        groups.setdefault((f["grains"], f["mesh"], f.get("ranks", 1)), []).append(f)
    lines = []
    if plain:
        lines.append("| grains | DEM steps | gipsy run [s] | plain LIGGGHTS loop [s] | gipsy / plain | "
                     "plain particle-steps/s | load |")
        lines.append("|---|---|---|---|---|---|---|")
        for (g, _, _), fs in sorted(groups.items()):
            gs, pl = med([f["gipsy_stepping"] for f in fs]), med([f["plain"]["loop"] for f in fs])
            n = fs[0]["dem_steps"]
            ld = f"{min(f['load_before'] for f in fs):.1f}-{max(f['load_after'] for f in fs):.1f}"
            lines.append(f"| {g} | {n} | {gs:.2f} | {pl:.2f} | {gs / pl:.2f} | {g * n / pl:.3g} | {ld} |")
        return "\n".join(lines)
    lines.append("| grains | nodes | ranks | ms/step | structure | DEM | exchange | manager "
                 "| DEM particle-steps/s | rss/rank [MiB] | load | n |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (g, m, r), fs in sorted(groups.items(), key=lambda kv: (kv[0][2], kv[0][1], kv[0][0])):
        ms = med([f["per_step_ms"] for f in fs])
        st = {k: med([f["stages_ms"].get(k, 0.0) for f in fs])
              for k in ("structure", "dem", "exchange", "coupling")}
        dem_ps = g * fs[0]["substeps"] / (st["dem"] * 1e-3) if st["dem"] > 0 else float("nan")
        rss = med([max(x["rss_mib"] for x in f["ranks_figures"]) for f in fs])
        ld = f"{min(f['load_before'] for f in fs):.1f}-{max(f['load_after'] for f in fs):.1f}"
        lines.append(f"| {g} | {m} | {r} | {ms:.1f} | {st['structure']:.1f} | {st['dem']:.1f} "
                     f"| {st['exchange']:.2f} | {st['coupling']:.2f} | {dem_ps:.3g} | {rss:.0f} | {ld} "
                     f"| {len(fs)} |")
    for r in sorted({k[2] for k in groups}):
        gs = sorted(k[0] for k in groups if k[1] == "6k" and k[2] == r)
        if len(gs) >= 2:
            dem = [med([f["stages_ms"]["dem"] for f in groups[(g, "6k", r)]]) for g in gs]
            wall = [med([f["per_step_ms"] for f in groups[(g, "6k", r)]]) for g in gs]
            lines.append(f"{r} rank(s), 6k nodes: slope of log DEM stage vs log grains {slope(gs, dem):.2f}, "
                         f"of log step {slope(gs, wall):.2f}")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
