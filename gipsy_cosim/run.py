# SPDX-License-Identifier: GPL-3.0-or-later
"""The run driver: step the coupling, write frames, watch for blow-ups, checkpoint, stop on signals.

:class:`Simulation` is also the public Python API (``docs/python_api.md``): build one with
:func:`gipsy_cosim.simulate` (or :func:`build` from a validated scene), then :meth:`~Simulation.step`
it or :meth:`~Simulation.run` it, read :meth:`~Simulation.particles`, :meth:`~Simulation.nodes`,
:meth:`~Simulation.interface_force` and :meth:`~Simulation.energy` at any step, and
:meth:`~Simulation.close` it (or use it as a context manager). Every engine call is collective:
all ranks run the same sequence; only rank 0 writes files.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim import faults
from gipsy_cosim._version import __version__
from gipsy_cosim.assembly import Assembly, Engines
from gipsy_cosim.coupling import StaggeredCoupling, StepReport
from gipsy_cosim.energy import EnergyAudit
from gipsy_cosim.errors import ConfigError, DivergenceError, GipsyError
from gipsy_cosim.flow_books import write_flows
from gipsy_cosim.free_run import FreeRun
from gipsy_cosim.options import coupling_options
from gipsy_cosim.paraview import ParaviewOutput
from gipsy_cosim.probes import ProbeSet
from gipsy_cosim.progress import Figures, Progress, choose_mode
from gipsy_cosim.protocol import Structure, StructureNodes
from gipsy_cosim.provenance import run_attrs, structure_attrs
from gipsy_cosim.results import ResultsWriter, timing_attrs
from gipsy_cosim.scene import Scene
from gipsy_cosim.snapshot import ParticleFrame, ParticleSnapshots
from gipsy_cosim.stopflag import StopFlag
from gipsy_cosim.timing import StageTimers

__all__ = ["Simulation", "build", "RunInterrupted"]


@dataclass
class Simulation:
    """A ready-to-run coupled simulation of started engines (see the module docstring)."""

    scene: Scene
    raw_yaml: str
    out_dir: Path
    engines: Engines
    comm: Any = None
    timers: StageTimers = field(default_factory=StageTimers)
    dem_force_sign: float = 1.0
    # Called as monitor(sim, step, frame_written) after each step; may raise DivergenceError
    # (gipsy_cosim.stability.RunMonitor, set by build()).
    monitor: Any = None
    # Set to a signal number (SIGINT, SIGTERM, SIGHUP, SIGUSR1) to stop cleanly after the current step.
    stop: int = 0
    # The scene file's folder (mesh files are relative to it), and when building began
    # (time.perf_counter(); set by build()): timing_wall counts from there, set-up included.
    base_dir: Path | None = None
    t_origin: float | None = None

    def __post_init__(self) -> None:
        self.rank = 0 if self.comm is None else self.comm.rank
        self.out_dir = Path(self.out_dir)
        self.dem = self.engines.dem
        self.structures: list[Structure] = list(self.engines.structures)
        self.snapshots = None if self.dem is None else ParticleSnapshots(self.dem)
        from gipsy_cosim.structure_contact import from_scene

        self.coupling = StaggeredCoupling(
            self.dem,
            self.engines.links,
            self.scene.time.dt,
            coupling_options(self.scene, bool(self.dem is not None and self.dem.interpolates)),
            self.timers,
            particles=self._reach if self.dem is not None else None,
            dem_force_sign=self.dem_force_sign,
            structure_contact=from_scene(self.scene, self.engines.links),
        )
        self.audit = EnergyAudit(self.scene, self.dem, self.structures, self.coupling)
        pv = self.scene.output.paraview_format
        self.writer = ResultsWriter(self.out_dir, self.rank, paraview=pv == "vtu")
        self.paraview = ParaviewOutput(self.out_dir, self.rank, enabled=pv == "vtkhdf")
        self.last_energy: dict[str, float] | None = None
        self.probes: ProbeSet | None = None  # resolved at start()
        self.wall_seconds: float | None = None  # the wall written as timing_wall (set at the close)
        self.resume_frames: int | None = None  # set by a checkpoint restore: continue results.h5
        self.resume_pvd: dict | None = None
        self._started = False
        self._closed = False
        self._fault = faults.from_env()  # a test hook; None in every ordinary run
        self._stop_flag = StopFlag(self.comm)  # the ranks' agreed stop (gipsy_cosim.stopflag)
        self._free = FreeRun(self)  # long DEM runs when there is nothing to couple

    # ------------------------------------------------------------------ reading the state
    @property
    def time(self) -> float:
        """The current time [s]."""
        return self.coupling.time

    @property
    def step_index(self) -> int:
        """Coupling steps done."""
        return self.coupling.step_index

    def particle_frame(self) -> ParticleFrame | None:
        """The particle snapshot of this step (gathered at most once per step; collective), or None."""
        return None if self.snapshots is None else self.snapshots.at(self.coupling.step_index)

    def particles(self) -> dict[str, np.ndarray] | None:
        """All particles now, as numpy arrays in the first step's id order (collective).

        Keys: ``id``, ``radius`` [m], ``position`` [m], ``velocity`` [m/s], ``spin`` [rad/s],
        ``mass`` [kg]; a particle that left the domain is NaN (mass 0). None without a DEM.
        """
        f = self.particle_frame()
        return None if f is None else {k: v.copy() for k, v in f.arrays.items()}

    def structure(self, name: str) -> Structure:
        """The structure engine called ``name``."""
        for s in self.structures:
            if s.name == name:
                return s
        raise ConfigError(f"given {name!r}, expected one of {[s.name for s in self.structures]}", "structure")

    def nodes(self, name: str) -> StructureNodes:
        """Structure ``name``'s nodes now: reference, displacement, velocity, rotation (collective)."""
        return self.structure(name).nodes()

    def interface_force(self, name: str) -> np.ndarray:
        """The DEM's latest contact force on structure ``name`` at each coupling point, (n, 3) [N]."""
        self.structure(name)
        return self.coupling.buffers[name].force.copy()

    def energy(self) -> dict[str, float]:
        """The energy audit now [J] (:mod:`gipsy_cosim.energy`; collective)."""
        return self.audit(self.particle_frame())

    def progress_figures(self) -> Figures:
        """The progress line's figures from what this rank holds already (no engine call)."""
        f = None if self.snapshots is None else self.snapshots.last()
        particles = None if f is None else int(len(f.arrays["id"]) - int(f.arrays.get("lost", 0)))
        return Figures(particles, *self.coupling.contact_figures()) if self.structures else Figures(particles)

    def _reach(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        f = self.particle_frame()
        assert f is not None
        return f.reach()

    # ------------------------------------------------------------------ output
    def _open_output(self) -> None:
        f = self.particle_frame()
        structs = {}
        nodes = {}
        for s in self.structures:
            n = nodes[s.name] = s.nodes()
            structs[s.name] = {"reference_position": n.reference_position, "cells": n.cells,
                               "rotation": n.rotation_vector is not None,
                               "load_factor": n.load_factor is not None,
                               "attrs": structure_attrs(self.scene.structure(s.name), s.kind, self.base_dir)}
        self.probes = ProbeSet(self.scene, nodes)
        attrs = run_attrs(self.scene, self.raw_yaml, self.comm, self.base_dir) | {
            "gipsy_version": __version__,
            "liggghts_version": self.dem.version if self.dem is not None else "not used",
            "dolfinx_version": _dolfinx_version(),
        }
        ids = None if f is None else {"id": f.arrays["id"], "radius": f.arrays["radius"]}
        history = {f"history/{s.name}/contact_force": (3, "N") for s in self.structures}
        history |= self.probes.series()
        self.writer.open(attrs, ids, structs, history)
        for name, a in self.probes.attrs().items():
            self.writer.set_attrs(f"probes/{name}", a)
        self.paraview.open(self)
        self.writer.extra_room = self.paraview.frame_bytes  # checked with results.h5's room

    def _record_step(self) -> None:
        """One row of the per-step history: each structure's interface force and the probes (collective)."""
        c = self.coupling
        values = {f"history/{s.name}/contact_force": c.total_contact_force(s.name) for s in self.structures}
        if self.probes:
            values |= self.probes.sample({s.name: s for s in self.structures}, self.dem)
        self.writer.step(c.time, c.step_index, values)

    def _frame(self) -> None:
        f = self.particle_frame()
        structs = {}
        for s in self.structures:
            n = s.nodes()
            structs[s.name] = {
                "displacement": n.displacement,
                "velocity": n.velocity,
                "contact_force": self.coupling.total_contact_force(s.name),
                "rotation": n.rotation_vector,
                "load_factor": n.load_factor,
            }
        energy = self.audit(f)
        self.last_energy = energy  # for the run monitor
        self.writer.frame(self.coupling.time, None if f is None else f.arrays, structs, energy)
        if f is not None:  # the inlets' and outlets' books (gipsy_cosim.flow_books)
            write_flows(self.writer, self.dem, len(f.raw.ids))
        self.paraview.frame(self, structs)

    def _with_history(self, exc: DivergenceError) -> DivergenceError:
        """``exc`` with its iteration history written to ``DIR/newton_history.txt`` (rank 0).

        The message stays one line (the solver puts the last residuals in it) and names the file,
        which holds one line per iteration of every attempt (``key=value`` pairs).
        """
        if not exc.history:
            return exc
        path = self.writer.dir / "newton_history.txt"
        if self.writer.rank == 0:
            path.parent.mkdir(parents=True, exist_ok=True)
            rows = [f"# {exc}"]
            for h in exc.history:
                rows.append(" ".join(f"{k}={v:.9g}" if isinstance(v, float) else f"{k}={v}"
                                     for k, v in h.items()))
            path.write_text("\n".join(rows) + "\n")
        return DivergenceError(f"{exc} (every iteration: {path})", step=exc.step, history=exc.history)

    # ------------------------------------------------------------------ stepping
    def start(self) -> None:
        """Initialize the coupling and write the first frame (or continue a restored run's file)."""
        if self._started:
            return
        self._started = True
        self._t0 = time.perf_counter()
        if self.resume_frames is None:
            with self.timers("coupling"):
                self.coupling.initialize()
                self.audit.init_load_work()
            with self.timers("output"):
                self._open_output()
                self._frame()
                self._record_step()
        else:
            with self.timers("output"):
                nodes = {s.name: s.nodes() for s in self.structures}
                cells = {name: n.cells for name, n in nodes.items()}
                self.probes = ProbeSet(self.scene, nodes)
                self.writer.reopen(self.resume_frames, self.resume_pvd, cells, t=self.coupling.time)
                self.paraview.reopen(self, self.resume_frames)
                self.writer.extra_room = self.paraview.frame_bytes

    def step(self, checkpoint_every: int = 0, long_runs: bool = False) -> StepReport:
        """One coupling step (or one multirate macro-step), with its frame, checks and checkpoint.

        ``long_runs`` (what :meth:`run` passes): with nothing to couple, advance up to the next
        frame or event in one long DEM run (:mod:`gipsy_cosim.free_run`); a caller stepping by
        hand (the Python API) gets one coupling step per call.
        Raises :class:`RunInterrupted` when :attr:`stop` is set (a signal), after the step.
        """
        self.start()
        n, every = self.scene.n_steps, self.scene.output_every
        if self.coupling.step_index >= n:
            raise ConfigError(
                f"given a step after time.end = {self.scene.time.end:g} s (step {n}), expected at most "
                f"{n} steps: results.h5 holds the frames up to time.end; load the scene with a later "
                "time.end to run further",
                "time.end",
            )
        i = self.coupling.step_index + 1
        fault = self._fault
        if fault is not None and i == fault[1]:
            faults.inject(self, fault[0])
        ratio = self.coupling.opt.multirate
        rows = 0
        try:
            free = 1
            if long_runs and self._free.possible():
                free = self._free.limit(i, n, every, checkpoint_every, fault)
            chunk = self._chunk_limit(i, n, every, checkpoint_every) if long_runs and free == 1 else 1
            if free > 1:  # nothing to couple: one long DEM run (gipsy_cosim.free_run)
                self._free.advance(free)
                report = self.coupling.last
                i += free - 1
            elif chunk > 1:  # the plain step, k at a time in compiled code (gipsy_cosim.fused)
                try:
                    i += self.coupling.steps(chunk) - 1
                finally:
                    with self.timers("output"):
                        rows = self._record_chunk()
                report = self.coupling.last
            elif ratio > 1 and not self.audit.load_work:
                k = self._macro_limit(i, ratio, every, n, checkpoint_every, fault)
                report = self.coupling.step(k)
                i += report.steps - 1
            else:
                report = self.coupling.step()
        except DivergenceError as exc:
            raise self._with_history(exc) from None
        if self.audit.load_work:
            with self.timers("coupling"):
                self.audit.step_load_work(self.coupling.time)
        frame = i % every == 0 or i == n
        with self.timers("output"):
            if not rows:
                self._record_step()
            if frame:
                self._frame()
        if self.monitor is not None:
            with self.timers("coupling"):
                self.monitor(self, i, frame)
        stop = self._stop_requested(frame)
        if checkpoint_every > 0 and (i % checkpoint_every == 0 or i == n or stop):
            from gipsy_cosim.checkpoint import write_checkpoint

            with self.timers("output"):
                self.writer.flush_history()
                write_checkpoint(self)
        if stop:
            raise RunInterrupted(stop, i, self.coupling.time, checkpoint_every > 0)
        return report

    def run(
        self,
        progress: bool | str = False,
        checkpoint_every: int = 0,
        callback: Callable[[Simulation], bool | None] | None = None,
        progress_every: float = 10.0,
    ) -> dict[str, float]:
        """Run to ``time.end`` (or until ``callback(sim)`` returns True); the stage timings [s].

        Args:
            progress: show the progress on stdout (rank 0; :mod:`gipsy_cosim.progress`): True
                for a redrawn line in a terminal and a log line every ``progress_every`` seconds
                otherwise, or a mode ("off", "terminal", "log").
            progress_every: seconds of wall time between two log lines.
            checkpoint_every: write a checkpoint (:mod:`gipsy_cosim.checkpoint`) every this many
                coupling steps and at the last step; 0: none.
            callback: called after every step on every rank; True stops the run there (the
                decision must be the same on every rank).

        After :func:`gipsy_cosim.checkpoint.restore_checkpoint` the run continues from the
        checkpoint's step and appends to the existing ``results.h5``. When :attr:`stop` is set
        (a signal handler does so; see :mod:`gipsy_cosim.cli`), the run stops after the current
        step, writes a checkpoint if checkpoints are on, and raises :class:`RunInterrupted`.
        The results file is closed (with the timings) when the run ends, however it ends.
        """
        t0 = time.perf_counter() if self.t_origin is None else self.t_origin
        n = self.scene.n_steps
        secs: dict[str, float] = {}
        try:
            self.start()
            mode = choose_mode(False) if progress is True else (progress or "off")
            bar = Progress(n, mode if self.rank == 0 else "off", progress_every, self.progress_figures,
                           first_step=self.coupling.step_index)
            self._chunks = callback is None
            try:
                while self.coupling.step_index < n:
                    self.step(checkpoint_every, long_runs=True)
                    bar.update(self.coupling.step_index, self.coupling.time)
                    if callback is not None and callback(self):
                        break
            finally:
                self._chunks = False
                bar.close()
        finally:
            secs = self._close_output(time.perf_counter() - t0)
        return secs

    def _close_output(self, wall: float) -> dict[str, float]:
        """Close ``results.h5`` with the timings and counters; the timings [s] as they were before."""
        secs = self.timers.as_dict() | {"wall": wall}
        self.wall_seconds = wall
        with self.timers("output"):
            self.paraview.close()
            self.writer.close(
                timing_attrs(secs)
                | {
                    "iterations_total": self.coupling.iterations_total,
                    "unconverged_steps": self.coupling.unconverged_steps,
                    "structure_solves": json.dumps({lk.name: lk.solves for lk in self.coupling.links}),
                    "qn_resets": self.coupling.qn_resets,
                }
                | self._model_switches()
                | self._multirate_attrs()
            )
        return secs

    def _multirate_attrs(self) -> dict[str, int]:
        """``multirate_steps`` / ``multirate_contacts`` when multirate is on (nothing otherwise)."""
        if self.coupling.opt.multirate <= 1:
            return {}
        c = self.coupling
        return {"multirate_steps": c.macro_steps, "multirate_contacts": c.macro_contacts}

    @staticmethod
    def _macro_limit(i: int, ratio: int, every: int, n: int, checkpoint_every: int, fault: Any) -> int:
        """Most steps a multirate macro-step from step i may take: it ends on frames, checkpoints, n."""
        last = min(i + ratio - 1, n, -(-i // every) * every)
        if checkpoint_every > 0:
            last = min(last, -(-i // checkpoint_every) * checkpoint_every)
        if fault is not None and i < fault[1] <= last:
            last = fault[1] - 1
        return last - i + 1

    #: run() sets it while no per-step callback is given: steps may then go in compiled chunks
    _chunks = False

    def _chunk_limit(self, i: int, n: int, every: int, checkpoint_every: int) -> int:
        """Most steps a chunk from step i may take (1: none): to a frame, monitor check, checkpoint or n."""
        c = self.coupling
        if (not self._chunks or c.chunk is False or self._fault is not None or self.audit.load_work
                or self.probes or c.opt.multirate > 1):
            return 1
        last = min(n, -(-i // every) * every)
        for k in (checkpoint_every, getattr(self.monitor, "every", 0) if self.monitor is not None else 0):
            if k > 0:
                last = min(last, -(-i // k) * k)
        return last - i + 1

    def _record_chunk(self) -> int:
        """The per-step history rows of the last chunk's steps (gipsy_cosim.fused); how many."""
        f = self.coupling.chunk
        m = f.rows if f else 0
        if f:
            f.rows = 0  # taken: written once, whatever raises before the next chunk sets it
        if m:
            steps = np.arange(f.first + 1, f.first + m + 1)
            pairs = zip(f.links, f.totals, strict=True)
            values = {f"history/{lk.name}/contact_force": t[:m] for lk, t in pairs}
            self.writer.steps(steps * self.coupling.dt, steps, values)
        return m

    def _model_switches(self) -> dict[str, str]:
        """``model_switch_time``: per ``model: auto`` structure, its switch time [s] (null: none)."""
        out = {s.name: s.switch_time for s in self.structures if self.scene.structure(s.name).model == "auto"}
        return {"model_switch_time": json.dumps(out)} if out else {}

    def _stop_requested(self, frame: bool = False) -> int:
        """The signal number that asked to stop (0: none), agreed by all ranks (collective)."""
        return self._stop_flag.agreed(int(self.stop), meet=frame)

    # ------------------------------------------------------------------ the end
    def finalize(self) -> None:
        """Finalize every engine (collective)."""
        for s in self.structures:
            s.finalize()
        if self.dem is not None:
            self.dem.finalize()

    def close(self) -> None:
        """Close the results file (if stepping began) and finalize the engines (collective); idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._started and self.writer.h5 is not None:
                t0 = self._t0 if self.t_origin is None else self.t_origin
                self._close_output(time.perf_counter() - t0)
        finally:
            self.finalize()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class RunInterrupted(GipsyError):
    """A run stopped on a signal; ``results.h5`` holds every frame written, and a checkpoint if on."""

    collective = True  # every rank stops after the same step (said once, by rank 0)

    def __init__(self, signum: int, step: int, t: float, checkpoint: bool) -> None:
        self.exit_code = 128 + signum
        name = signal.Signals(signum).name
        keep = "a checkpoint to restart from (gipsy run --restart DIR)" if checkpoint else "no checkpoint"
        super().__init__(
            f"stopped by {name} after step {step} (t = {t:.6g} s); results.h5 keeps the frames written "
            f"so far, and there is {keep}"
        )


def _dolfinx_version() -> str:
    """Dolfinx's version from its package metadata (no import: a scene without structures never loads it)."""
    import importlib.metadata

    mod = sys.modules.get("dolfinx")
    if mod is not None:
        return str(mod.__version__)
    try:
        return importlib.metadata.version("fenics-dolfinx")
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


# ============================================================================ building engines
def build(
    scene: Scene,
    raw_yaml: str,
    out_dir: Path,
    base_dir: Path,
    comm: Any = None,
    assembly: Assembly | None = None,
) -> Simulation:
    """Validate ``scene`` (unless its ``assembly`` is given), start its engines, return the simulation.

    Collective. Only the engines the scene needs are started; each plan is made once
    (:mod:`gipsy_cosim.assembly`).
    """
    from gipsy_cosim import stability

    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    t_origin = time.perf_counter()
    timers = StageTimers()
    out_dir = Path(out_dir)
    if assembly is None:
        assembly = Assembly(scene, base_dir, out_dir)
    if comm.rank == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    with timers("setup"):
        engines = assembly.build(comm)
    sim = Simulation(scene, raw_yaml, out_dir, engines, comm=comm, timers=timers, base_dir=Path(base_dir),
                     t_origin=t_origin)
    mon = scene.coupling.monitor
    sim.monitor = stability.RunMonitor(
        stability.Limits(warn_growth=mon.warn_growth, max_growth=mon.max_growth)
    )
    return sim
