# SPDX-License-Identifier: GPL-3.0-or-later
"""``gipsy bench``: the cost of a coupled run against its engines alone, and files against memory.

In one process (all ranks), for ``N`` coupling steps of a scene:

1. **coupled**: the staggered coupling with the in-memory exchange (no output frames), with the
   stage timers of :mod:`gipsy_cosim.timing`; the loads each structure receives are recorded.
2. **DEM alone**: a fresh LIGGGHTS engine on the same scene with every structure frozen in its
   reference shape (never written), ``N`` advances of the coupling step, through the same one
   helper call per step as the coupled run (``advance_bound``, no target taken) when the engine
   has it.
3. **structure alone**: a fresh copy of each structure, solved under the recorded load history
   (the same loads, the same steps it was solved in the coupled run). Only the solve is timed:
   a structure with ``split_advance`` (the beam) takes each step's loads in outside the timer,
   so that the baseline is the engine's own work, the call the chunked step makes
   (:mod:`gipsy_cosim.fused`), and not the Python around it.
4. **file exchange**: the coupled run again, with every field passing through a text file on its
   way between an engine and the manager (written with ``numpy.savetxt``, read back with
   ``numpy.loadtxt``), as the paper's earlier scheme exchanged surface states and forces.

Figures: the time of each stage, the coupling overhead ratio (exchange + manager time over engine
time, from the coupled run's timers), the coupled wall time over the engines-alone sum, and the
file/memory ratio of wall times. They are printed (rank 0) and written to JSON.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.assembly import Assembly
from gipsy_cosim.bound_exchange import can_bind
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene import Scene

__all__ = ["FileExchange", "LoadRecorder", "run_bench", "format_report"]


class _Proxy:
    """Forwards everything to the wrapped participant."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)


class LoadRecorder(_Proxy):
    """A structure participant that records the interface load of every step it is solved in."""

    def __init__(self, inner: Any) -> None:
        super().__init__(inner)
        self._latest: dict[str, np.ndarray] = {}
        self.history: list[tuple[int, dict[str, np.ndarray]]] = []  # (step index, fields)
        self.step = 0

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Keep a copy of the load, then pass it on."""
        self._latest[field] = np.array(values, dtype=float, copy=True)
        self._inner.write(mesh, field, values)

    def advance(self, dt: float) -> None:
        """Record the loads of this solve, then solve."""
        self.history.append((self.step, {k: v.copy() for k, v in self._latest.items()}))
        self._inner.advance(dt)

    @property
    def bind(self) -> Any:
        """The inner structure's ``bind``, recording which arrays hold the loads (None: it has none)."""
        inner = getattr(self._inner, "bind", None)
        if not callable(inner) or not callable(getattr(self._inner, "advance_bound", None)):
            return None

        def bind(mesh: str, force: np.ndarray, moment: np.ndarray | None, *state: Any) -> None:
            self._bound = {"contact_force": force} | ({} if moment is None else {"contact_moment": moment})
            inner(mesh, force, moment, *state)

        return bind

    def record_bound_steps(self, first: int, forces: np.ndarray, moments: np.ndarray | None) -> None:
        """Record the bound loads of a chunk's solves, from step ``first`` (gipsy_cosim.fused)."""
        for j in range(forces.shape[0]):
            fields = {"contact_force": forces[j].copy()}
            if moments is not None and "contact_moment" in self._bound:
                fields["contact_moment"] = moments[j].copy()
            self.history.append((first + j, fields))

    def advance_bound(self, dt: float) -> float:
        """Record the bound loads of this solve, then solve through the bound arrays."""
        self.history.append((self.step, {k: v.copy() for k, v in self._bound.items()}))
        return self._inner.advance_bound(dt)


class FileExchange(_Proxy):
    """A participant whose coupling fields pass through text files (the paper's earlier scheme).

    Every :meth:`write` puts the values into a text file and reads them back before giving them to
    the engine; every :meth:`read` takes the engine's values through a file the same way. Each rank
    uses its own files (every rank holds the full arrays).
    """

    bind = None  # no bound exchange: every field goes through write/read
    advance_bound = None
    fused_dem = fused_surface = None  # nor the chunked step's (gipsy_cosim.fused)

    def __init__(self, inner: Any, folder: Path, rank: int) -> None:
        super().__init__(inner)
        self._folder = Path(folder)
        self._rank = rank

    def _through_file(self, mesh: str, field: str, values: np.ndarray) -> np.ndarray:
        a = np.asarray(values, dtype=float)
        path = self._folder / f"{mesh}.{field}.rank{self._rank}.txt"
        np.savetxt(path, a.reshape(a.shape[0], -1) if a.ndim > 1 else a.reshape(-1, 1))
        back = np.loadtxt(path, ndmin=2)
        return back.reshape(a.shape)

    def write(self, mesh: str, field: str, values: np.ndarray) -> None:
        """Values to the engine, through a file."""
        self._inner.write(mesh, field, self._through_file(mesh, field, values))

    def read(self, mesh: str, field: str) -> np.ndarray:
        """Values from the engine, through a file."""
        return self._through_file(mesh, field, self._inner.read(mesh, field))


def _coupled(scene: Scene, raw: str, out: Path, base: Path, comm: Any, steps: int, files: bool) -> dict:
    """N coupling steps (no output frames); stage times, wall time and recorded loads."""
    from gipsy_cosim.run import build

    sim = build(scene, raw, out, base, comm=comm)
    links = sim.coupling.links
    try:
        recorders = []
        for link in links:
            link.participant = LoadRecorder(link.participant)
            recorders.append(link.participant)
        if files:
            folder = out / "exchange_files"
            if sim.rank == 0:
                folder.mkdir(parents=True, exist_ok=True)
            comm.Barrier()
            if sim.coupling.dem is not None:
                sim.coupling.dem = FileExchange(sim.coupling.dem, folder, sim.rank)
            for link in links:
                link.participant = FileExchange(link.participant, folder, sim.rank)
        c = sim.coupling
        helper = getattr(sim.dem, "coupling_timers", None)  # the helper's own clocks (LIGGGHTS)
        before = helper() if helper is not None else None
        comm.Barrier()
        t0, cpu0 = time.perf_counter(), time.process_time()
        c.initialize()
        refs = {link.name: c.buffers[link.name].x0.copy() for link in links}
        i = 0
        while i < steps:  # in chunks where the step is the plain one (gipsy_cosim.fused), as gipsy run does
            for r in recorders:
                r.step = i
            i += c.steps(steps - i)
        comm.Barrier()
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        split = None
        if before is not None:
            after = helper()
            split = {k: after[k] - before[k] for k in after}
        result = {
            "dem_split": split,
            "wall": wall,
            "cpu": cpu,
            "stages": {k: v for k, v in sim.timers.as_dict().items() if k != "setup"},
            "setup": sim.timers.as_dict().get("setup", 0.0),
            "solves": {link.name: link.solves for link in links},
            "histories": {link.name: r.history for link, r in zip(links, recorders, strict=True)},
            "references": refs,
            # what the run arrived at, to check that the other stages did the same work
            "final": {
                name: {
                    "displacement_norm": float(np.linalg.norm(c.buffers[name].x1 - refs[name])),
                    "contact_force": c.total_contact_force(name).tolist(),
                    "load_impulse": _impulse(r.history, sim.scene.time.dt),
                }
                for name, r in zip(refs, recorders, strict=True)
            },
        }
        return result
    finally:
        sim.finalize()


def _impulse(history: list[tuple[int, dict[str, np.ndarray]]], dt: float) -> list[float]:
    """Impulse of the recorded interface forces over the run [N s] (resultant)."""
    total = np.zeros(3)
    for _, fields in history:
        if "contact_force" in fields:
            total += fields["contact_force"].sum(axis=0) * dt
    return total.tolist()


def _dem_alone(
    assembly: Assembly, comm: Any, steps: int, refs: dict[str, np.ndarray]
) -> tuple[float, float] | tuple[None, None]:
    """N DEM advances with every structure frozen in its reference shape: wall and CPU time [s]."""
    scene = assembly.scene
    if assembly.dem is None:
        return None, None
    dem = assembly.dem.build(comm, refs)
    try:
        step = dem.advance
        if can_bind(dem):  # the coupled run's one helper call per step, with no target taken
            keep = []
            for name, x in refs.items():
                arrays = [np.array(x, dtype=float), *(np.zeros((len(x), 3)) for _ in range(4))]
                keep.append(arrays)
                dem.bind(name, *arrays)
            flags = np.zeros(len(refs), dtype=np.intc)

            def step(dt: float) -> None:
                dem.advance_bound(dt, flags)

        comm.Barrier()
        t0, cpu0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            step(scene.time.dt)
        comm.Barrier()
        return time.perf_counter() - t0, time.process_time() - cpu0
    finally:
        dem.finalize()


def _structures_alone(
    assembly: Assembly, comm: Any, histories: dict
) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """Each structure alone under its recorded loads: wall and CPU times [s], final displacement norms [m].

    Only the advances are timed.
    """
    scene = assembly.scene
    out: dict[str, float] = {}
    cpu: dict[str, float] = {}
    final: dict[str, float] = {}
    for plan, st in zip(assembly.structures, scene.structures, strict=True):
        p = plan.build(comm, scene.time.dt)
        try:
            x0 = np.array(p.read(st.name, "surface_position"), copy=True)
            split = getattr(p, "split_advance", None)
            total = total_cpu = 0.0
            for _, fields in histories[st.name]:
                for field, values in fields.items():
                    p.write(st.name, field, values)
                comm.Barrier()
                if callable(split):  # the loads taken in untimed: only the engine's own solve
                    prepare, solve = split(scene.time.dt)
                    prepare()
                    t0, cpu0 = time.perf_counter(), time.process_time()
                    solve()
                else:
                    t0, cpu0 = time.perf_counter(), time.process_time()
                    p.advance(scene.time.dt)
                total += time.perf_counter() - t0
                total_cpu += time.process_time() - cpu0
            out[st.name] = total
            cpu[st.name] = total_cpu
            final[st.name] = float(np.linalg.norm(p.read(st.name, "surface_position") - x0))
        finally:
            p.finalize()
    return out, cpu, final


def run_bench(
    scene: Scene,
    raw: str,
    base: Path,
    out: Path,
    steps: int | None = None,
    files: bool = True,
    comm: Any = None,
) -> dict[str, Any]:
    """Run the four stages (collective); the figures as a dict (same on all ranks)."""
    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    n = scene.n_steps if steps is None else int(steps)
    if n < 1:
        raise ConfigError(f"given --steps {n}, expected at least 1", "--steps")
    out = Path(out)
    coupled = _coupled(scene, raw, out / "memory", base, comm, n, files=False)
    alone = Assembly(scene, base, out / "dem_alone")  # the same plans, a fresh set of engines
    dem, dem_cpu = _dem_alone(alone, comm, n, coupled.pop("references"))
    st, st_cpu, st_final = _structures_alone(alone, comm, coupled.pop("histories"))
    fig: dict[str, Any] = {
        "case": scene.name,
        "ranks": comm.size,
        "steps": n,
        "dt": scene.time.dt,
        "dem_dt": scene.dem_dt,
        "simulated": n * scene.time.dt,
        "coupled": coupled,
        "dem_alone": dem,
        "structures_alone": st,
        "structures_alone_displacement_norm": st_final,
    }
    s = coupled["stages"]
    engines = s.get("dem", 0.0) + s.get("structure", 0.0)
    manager = s.get("exchange", 0.0) + s.get("coupling", 0.0)
    fig["overhead_ratio"] = manager / engines if engines > 0 else None
    alone = (dem or 0.0) + sum(st.values())
    fig["engines_alone"] = alone
    fig["coupled_over_alone"] = coupled["wall"] / alone if alone > 0 else None
    # the same in process CPU time: less sensitive to other processes on a shared machine (serial)
    alone_cpu = (dem_cpu or 0.0) + sum(st_cpu.values())
    fig["cpu"] = {"coupled": coupled["cpu"], "dem_alone": dem_cpu, "structures_alone": st_cpu}
    fig["coupled_over_alone_cpu"] = coupled["cpu"] / alone_cpu if alone_cpu > 0 else None
    fig["per_step"] = {
        "coupled": coupled["wall"] / n,
        "dem_alone": None if dem is None else dem / n,
        "structures_alone": {k: v / n for k, v in st.items()},
    }
    fig["dem_split"] = _dem_split(s.get("dem", 0.0), coupled.pop("dem_split"))
    fig["beyond_engines"] = _beyond(coupled, dem, st)
    full = scene.n_steps
    fig["extrapolated_to_end"] = {"steps": full, "coupled": coupled["wall"] / n * full, "end": scene.time.end}
    if not scene.structures:  # nothing to couple: gipsy run against a plain LIGGGHTS script
        fig["dem_only"] = _dem_only(scene, raw, out, base, comm)
    if files:
        fx = _coupled(scene, raw, out / "files", base, comm, n, files=True)
        fx.pop("histories")
        fx.pop("references")
        fig["file_exchange"] = fx
        fig["file_over_memory"] = fx["wall"] / coupled["wall"]
        mem_x = s.get("exchange", 0.0)
        fig["file_over_memory_exchange"] = fx["stages"]["exchange"] / mem_x if mem_x > 0 else None
    return fig


def _dem_split(dem_stage: float, split: dict[str, float] | None) -> dict[str, float] | None:
    """The coupled DEM stage by part, from the helper's steady_clock sums (rank 0's) [s].

    ``liggghts_steps``: LIGGGHTS' own stepping (the ``run`` calls less the coupling fix's per-step
    hooks); ``fix_hooks``: the fix's per-step coupling work inside them (shell nodes and geometry,
    rebuild checks, load accumulation); ``surface_update`` / ``load_read``: taking the bound
    targets and writing back the loads, once per coupling step; ``python``: the rest of the stage
    (the adapter's Python around the helper call).
    """
    if split is None or split.get("steps", 0.0) <= 0.0:
        return None
    hooks = split["fix_hooks"]
    parts = {
        "liggghts_steps": split["steps"] - hooks,
        "fix_hooks": hooks,
        "surface_update": split["surface_update"],
        "load_read": split["load_read"],
    }
    parts["python"] = dem_stage - sum(parts.values())
    return parts


def _beyond(coupled: dict[str, Any], dem: float | None, st: dict[str, float]) -> dict[str, float]:
    """Where the coupled wall time beyond the engines alone goes [s]: stage less its engine alone."""
    s = coupled["stages"]
    out = {
        "structure": s.get("structure", 0.0) - sum(st.values()),
        "dem": s.get("dem", 0.0) - (dem or 0.0),
        "exchange": s.get("exchange", 0.0),
        "manager": s.get("coupling", 0.0),
        "other": coupled["wall"] - sum(s.values()),
    }
    out["total"] = sum(out.values())
    return out


def _dem_only(scene: Scene, raw: str, out: Path, base: Path, comm: Any) -> dict[str, Any]:
    """``gipsy run`` of the whole scene against ``liggghts -in`` of the same input (bench_plain)."""
    from gipsy_cosim.bench_plain import gipsy_run, plain_liggghts

    run, script = gipsy_run(scene, raw, out / "gipsy_run", base, comm)
    fig: dict[str, Any] = {"steps": scene.n_steps, "gipsy_run": run}
    plain: dict[str, Any] = {"skipped": "under MPI (serial only)"}
    if comm.size == 1:
        plain = plain_liggghts(script, out / "plain")
    fig["plain"] = plain
    if "loop" in plain:
        fig["run_over_plain"] = run["stepping"] / plain["loop"]
        fig["run_with_output_over_plain"] = run["wall"] / plain["loop"]
        # in CPU time (less sensitive to other processes): gipsy run with its output / plain run
        fig["run_over_plain_cpu"] = run["cpu"] / plain["loop_cpu"] if plain["loop_cpu"] > 0 else None
    return fig


def format_report(fig: dict[str, Any]) -> str:
    """The figures as a short text table."""
    c = fig["coupled"]
    lines = [
        f"gipsy bench: {fig['case']}, {fig['steps']} coupling steps of {fig['dt']:g} s "
        f"(DEM dt {fig['dem_dt']:g} s, {fig['simulated']:g} s simulated), {fig['ranks']} rank(s)",
        f"{'stage':<28}{'time [s]':>12}{'per step [ms]':>16}",
    ]

    def row(name: str, sec: float | None) -> None:
        if sec is not None:
            lines.append(f"{name:<28}{sec:>12.4f}{1e3 * sec / fig['steps']:>16.3f}")

    if fig["coupled_over_alone"] is not None:
        lines.insert(1, f"headline: coupled wall / engines alone = {fig['coupled_over_alone']:.3f}")
    row("coupled (wall)", c["wall"])
    for k, v in c["stages"].items():
        row(f"  {k}", v)
        if k == "dem" and fig.get("dem_split"):
            for part, sec in fig["dem_split"].items():
                row(f"    {part}", sec)
    row("DEM alone", fig["dem_alone"])
    for k, v in fig["structures_alone"].items():
        row(f"structure {k} alone", v)
    row("engines alone (sum)", fig["engines_alone"])
    if fig["overhead_ratio"] is not None:
        lines.append(
            f"coupling overhead (exchange + manager) / engines = {100 * fig['overhead_ratio']:.2f} %"
        )
    if fig["coupled_over_alone"] is not None:
        lines.append(f"coupled wall / engines alone = {fig['coupled_over_alone']:.3f}")
    if fig.get("coupled_over_alone_cpu") is not None:
        lines.append(f"coupled CPU / engines alone CPU = {fig['coupled_over_alone_cpu']:.3f}")
    b = fig.get("beyond_engines")
    if b and fig["coupled_over_alone"] is not None:
        parts = ", ".join(f"{k} {v:.3f}" for k, v in b.items() if k != "total")
        share = 100 * b["total"] / c["wall"]
        lines.append(f"beyond the engines alone: {b['total']:.3f} s ({share:.1f} % of coupled): {parts}")
    e = fig["extrapolated_to_end"]
    lines.append(
        f"extrapolated to time.end = {e['end']:g} s ({e['steps']} steps): {e['coupled']:.1f} s coupled"
    )
    d = fig.get("dem_only")
    if d:
        r = d["gipsy_run"]
        lines.append(f"nothing to couple: gipsy run of the whole scene ({d['steps']} steps, "
                     f"{r['long_runs']} long runs)")
        lines.append(f"{'  gipsy run (wall)':<28}{r['wall']:>12.4f}")
        lines.append(f"{'  gipsy run (less output)':<28}{r['stepping']:>12.4f}")
        lines.append(f"{'    of which fix hooks':<28}{r['fix_hooks']:>12.4f}")
        p = d["plain"]
        if "loop" in p:
            lines.append(f"{'  plain liggghts -in (loop)':<28}{p['loop']:>12.4f}")
            lines.append(
                f"gipsy run / plain LIGGGHTS = {d['run_over_plain']:.3f} "
                f"(with output frames {d['run_with_output_over_plain']:.3f})"
            )
            if d.get("run_over_plain_cpu") is not None:
                lines.append(f"gipsy run / plain LIGGGHTS, CPU (output in) = {d['run_over_plain_cpu']:.3f}")
        else:
            lines.append(f"  plain LIGGGHTS not run: {p['skipped']}")
    if "file_exchange" in fig:
        f = fig["file_exchange"]
        row("coupled, text-file exchange", f["wall"])
        row("  exchange (files)", f["stages"]["exchange"])
        lines.append(f"file / memory exchange: wall x{fig['file_over_memory']:.2f}")
        if fig.get("file_over_memory_exchange") is not None:
            lines.append(f"file / memory exchange: exchange stage x{fig['file_over_memory_exchange']:.1f}")
    return "\n".join(lines)


def main_bench(
    case: str, steps: int | None, json_path: str | None, sets: list[str], out: str | None, files: bool
) -> int:
    """Entry point of ``gipsy bench`` (collective)."""
    from mpi4py import MPI

    from gipsy_cosim.scene import load_scene, scene_to_yaml

    comm = MPI.COMM_WORLD
    scene, raw = load_scene(case, sets)
    base = Path(case).parent
    out_dir = Path(out) if out else base / scene.output.dir / "bench"
    Assembly(scene, base, out_dir)  # every error before any engine starts
    fig = run_bench(scene, scene_to_yaml(raw), base, out_dir, steps, files, comm)
    if comm.rank == 0:
        print(format_report(fig))
        if json_path:
            Path(json_path).write_text(json.dumps(fig, indent=2, default=float) + "\n")
            print(f"figures: {json_path}")
    return 0
