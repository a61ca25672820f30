# SPDX-License-Identifier: GPL-3.0-or-later
"""A coupled run from a validated scene: build the engines, step the coupling, write results.

:func:`build` turns a :class:`~gipsy_cosim.scene.Scene` into engine specs (the adapters' own
validated dataclasses) and participants; :class:`Simulation` drives
:class:`~gipsy_cosim.coupling.StaggeredCoupling` and writes frames with
:class:`~gipsy_cosim.results.ResultsWriter`. Every engine call is collective: all ranks run the
same sequence; only rank 0 writes files.

What a participant may offer beyond :class:`~gipsy_cosim.protocol.Participant` (all optional):

- DEM: ``particles()`` (ids, radius, position, velocity, spin, mass in id order), ``energy()``.
- structure: ``energy()`` -> {kinetic, strain, external_work, dissipated} and ``nodes()`` ->
  {reference_position, displacement, velocity, cells}; :class:`BeamParticipant` gives these
  for the dolfinx beam.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim import __version__
from gipsy_cosim.coupling import CouplingOptions, StaggeredCoupling, StructureLink
from gipsy_cosim.errors import ConfigError, EngineError, GipsyError
from gipsy_cosim.results import ResultsWriter, timing_attrs
from gipsy_cosim.scene import Beam, Scene, Shell
from gipsy_cosim.timing import StageTimers

__all__ = ["Simulation", "build", "coupling_options", "StructureInfo", "RunInterrupted"]


def coupling_options(scene: Scene, dem_interpolates: bool = False) -> CouplingOptions:
    """The manager's options from the ``coupling`` section."""
    c = scene.coupling
    mr = c.multirate
    g = float(np.linalg.norm(scene.dem.gravity)) if scene.dem is not None else 0.0
    return CouplingOptions(
        multirate=1 if mr is None else mr.max_ratio,
        multirate_safety=2.0 if mr is None else mr.safety,
        gravity=g,
        dem_interpolates=dem_interpolates,
        substeps=c.substeps,
        iterations=c.iterations,
        tolerance=c.tolerance,
        relaxation=c.relaxation.method,
        factor=c.relaxation.factor,
        max_factor=c.relaxation.max_factor,
        sleep=c.sleep,
    )


@dataclass
class StructureInfo:
    """What the driver knows about a structure besides its participant."""

    link: StructureLink
    scene: Beam | Shell
    penalty: float | None = None  # penalty stiffness of its contact (for the contact energy)
    has_damping: bool = False
    has_loads: bool = False


@dataclass
class Simulation:
    """A ready-to-run coupled simulation."""

    scene: Scene
    raw_yaml: str
    out_dir: Path
    dem: Any
    structures: list[StructureInfo]
    comm: Any = None
    timers: StageTimers = field(default_factory=StageTimers)
    dem_force_sign: float = 1.0
    # Called as monitor(sim, step, frame_written) after each step; may raise DivergenceError
    # (gipsy_cosim.stability.RunMonitor, set by build()).
    monitor: Any = None
    # Set to a signal number (SIGINT, SIGTERM) to stop cleanly after the current step.
    stop: int = 0

    def __post_init__(self) -> None:
        self.rank = 0 if self.comm is None else self.comm.rank
        parts = getattr(self.dem, "particles", None) if self.dem is not None else None
        self.coupling = StaggeredCoupling(
            self.dem,
            [s.link for s in self.structures],
            self.scene.time.dt,
            coupling_options(
                self.scene, bool(getattr(getattr(self.dem, "spec", None), "interpolate", False))
            ),
            self.timers,
            particles=self._particles_for_reach if parts is not None else None,
            dem_force_sign=self.dem_force_sign,
        )
        self.writer = ResultsWriter(self.out_dir, self.rank, paraview=self.scene.output.paraview)
        self._e0: float | None = None
        self._load_work: dict[str, list] = {}

    # ------------------------------------------------------------------ data from engines
    def _particle_state(self) -> dict[str, np.ndarray] | None:
        """Global particle arrays in the order of the first call's ids (lost particles: NaN)."""
        if self.dem is None or not hasattr(self.dem, "particles"):
            return None
        p = self.dem.particles()
        if isinstance(p, tuple):  # (position, radius, velocity): analytic test engines
            pos, rad, vel = p
            d = {"id": np.arange(1, len(rad) + 1), "radius": rad, "position": pos, "velocity": vel}
        else:
            d = {k: np.asarray(getattr(p, k)) for k in ("radius", "position", "velocity", "spin", "mass")}
            d["id"] = np.asarray(p.ids)
        if not hasattr(self, "_ids"):
            self._ids = d["id"].copy()
            self._radius = np.asarray(d["radius"], dtype=float).copy()
        if d["id"].shape != self._ids.shape or np.any(d["id"] != self._ids):
            idx = np.searchsorted(self._ids, d["id"])
            full = {"id": self._ids, "radius": self._radius, "lost": len(self._ids) - len(d["id"])}
            for k in ("position", "velocity", "spin"):
                if k in d:
                    a = np.full((len(self._ids), 3), np.nan)
                    a[idx] = d[k]
                    full[k] = a
            if "mass" in d:
                m = np.zeros(len(self._ids))
                m[idx] = d["mass"]
                full["mass"] = m
            d = full
        return d

    def _reach_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = self._particle_state()
        assert p is not None
        ok = np.all(np.isfinite(p["position"]), axis=1)
        return p["position"][ok], p["radius"][ok], p["velocity"][ok]

    def _particles_for_reach(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._reach_arrays()

    def _structure_nodes(self, info: StructureInfo) -> dict[str, Any]:
        p = info.link.participant
        if hasattr(p, "nodes"):
            return p.nodes()
        x = p.read(info.link.name, "surface_position")
        return {
            "reference_position": x,
            "displacement": np.zeros_like(x),
            "velocity": p.read(info.link.name, "surface_velocity"),
        }

    def _energy(self, parts: dict[str, np.ndarray] | None) -> dict[str, float]:
        e: dict[str, float] = dict.fromkeys(
            ("kinetic_particles", "kinetic_structures", "strain", "contact", "external_work", "dissipated"),
            0.0,
        )
        if self.dem is not None:
            de = self.dem.energy() if hasattr(self.dem, "energy") else {}
            if "kinetic" in de:
                e["kinetic_particles"] = float(de["kinetic"])
            elif "kinetic_translational" in de:
                e["kinetic_particles"] = float(
                    de["kinetic_translational"] + de.get("kinetic_rotational", 0.0)
                )
            elif parts is not None and "mass" in parts:
                m = parts["mass"]
                ke = 0.5 * np.nansum(m * np.sum(parts["velocity"] ** 2, axis=1))
                if "spin" in parts:
                    ke += 0.5 * np.nansum(0.4 * m * parts["radius"] ** 2 * np.sum(parts["spin"] ** 2, axis=1))
                e["kinetic_particles"] = float(ke)
            else:
                e["kinetic_particles"] = math.nan
            walls = [v for k, v in de.items() if k.startswith("work_")]
            if "wall_work" in de:
                walls.append(de["wall_work"])
            e["interface_work_dem"] = float(sum(walls)) if walls else math.nan
            if "contact" in de:
                e["contact"] = float(de["contact"])
            else:
                e["contact"] = self._contact_energy(parts)
            e["dissipated"] += float(de.get("dissipated", 0.0 if self._dem_elastic() else math.nan))
            e["external_work"] += float(de.get("external_work", 0.0 if self._dem_unloaded() else math.nan))
        for s in self.structures:
            p = s.link.participant
            se = p.energy() if hasattr(p, "energy") else {}
            e["kinetic_structures"] += float(se.get("kinetic", math.nan))
            e["strain"] += float(se.get("strain", math.nan))
            if "external_work" in se:
                e["external_work"] += float(se["external_work"])
            elif s.link.name in self._load_work:
                e["external_work"] += self._load_work[s.link.name][0]
            elif s.has_loads:
                e["external_work"] = math.nan
            e["dissipated"] += float(se.get("dissipated", math.nan if s.has_damping else 0.0))
        e["interface_work"] = float(sum(self.coupling.interface_work().values()))
        total = (
            e["kinetic_particles"]
            + e["kinetic_structures"]
            + e["strain"]
            + e["contact"]
            + e["dissipated"]
            - e["external_work"]
        )
        if self._e0 is None:
            self._e0 = total
        e["injected"] = total - self._e0
        return e

    def _dem_elastic(self) -> bool:
        d = self.scene.dem
        return (
            d is not None
            and all(m.restitution == 1.0 for m in d.materials.values())
            and all(c.damping == 0.0 for c in self.scene.contact)
            and d.drag is None
        )

    def _dem_unloaded(self) -> bool:
        d = self.scene.dem
        return d is not None and not any(d.gravity) and all(not any(w.velocity) for w in d.walls)

    def _contact_energy(self, parts: dict[str, np.ndarray] | None) -> float:
        """Energy stored in particle-structure contacts [J] (NaN where not computable here).

        Zero for a structure without interface force; 1/2 k overlap^2 for penalty contacts with
        a beam's spheres. Particle-particle contacts are the engine's business: NaN with more than
        one particle.
        """
        if parts is None:
            return math.nan
        if len(parts["radius"]) > 1:
            return math.nan
        total = 0.0
        for s in self.structures:
            buf = self.coupling.buffers[s.link.name]
            if not np.any(buf.force):
                continue
            if not isinstance(s.scene, Beam) or s.penalty is None:
                return math.nan
            d = np.linalg.norm(parts["position"][:, None, :] - buf.x0[None, :, :], axis=2)
            delta = np.maximum(
                np.nan_to_num(parts["radius"][:, None] + s.link.contact_radius - d, nan=0.0), 0.0
            )
            total += 0.5 * s.penalty * float(np.sum(delta * delta))
        return total

    # ------------------------------------------------------------------ work of the loads
    def _load_work_init(self) -> None:
        """Book the work of beam end forces (the only loads whose work is computed here).

        For each beam whose loads are all end forces (no moments; no gravity), the work is summed
        every step with the trapezoidal rule of the implicit integrators:
        ``(F(t_n) + F(t_n+1)) / 2 . (u_n+1 - u_n)`` at the loaded node. Other loads leave the
        external work NaN (the audit then reports NaN instead of a wrong number).
        """
        self._load_work: dict[str, list] = {}
        for s in self.structures:
            st = s.scene
            if not isinstance(st, Beam) or not st.loads:
                continue
            gravity = st.gravity and self.scene.dem is not None and any(self.scene.dem.gravity)
            if gravity or any(ld.moment is not None or ld.force is None for ld in st.loads):
                continue
            x = s.link.participant.read(s.link.name, "surface_position")
            self._load_work[s.link.name] = [0.0, x.copy(), self._end_forces(st, 0.0)]

    def _end_forces(self, st: Beam, t: float) -> np.ndarray:
        f = np.zeros((2, 3))
        for ld in st.loads:
            r = 1.0 if ld.ramp is None else min(max(t, 0.0) / ld.ramp.until, 1.0)
            f[0 if ld.at == "start" else 1] += r * np.asarray(ld.force)
        return f

    def _load_work_step(self) -> None:
        t = self.coupling.time
        for s in self.structures:
            book = self._load_work.get(s.link.name)
            if book is None:
                continue
            x = s.link.participant.read(s.link.name, "surface_position")
            f = self._end_forces(s.scene, t)
            du = x[[0, -1]] - book[1][[0, -1]]
            book[0] += float(np.sum(0.5 * (book[2] + f) * du))
            book[1], book[2] = x.copy(), f

    # ------------------------------------------------------------------ output
    def _open_output(self) -> None:
        parts = self._particle_state()
        structs = {}
        for s in self.structures:
            n = self._structure_nodes(s)
            structs[s.link.name] = {"reference_position": n["reference_position"], "cells": n.get("cells")}
        attrs = {
            "gipsy_version": __version__,
            "liggghts_version": _liggghts_version(),
            "dolfinx_version": _dolfinx_version(),
            "scene_yaml": self.raw_yaml,
            "scene_name": self.scene.name,
            "dt": self.scene.time.dt,
            "steps": self.scene.n_steps,
        }
        self.writer.open(
            attrs, None if parts is None else {"id": parts["id"], "radius": parts["radius"]}, structs
        )

    def _frame(self) -> None:
        parts = self._particle_state()
        structs = {}
        for s in self.structures:
            n = self._structure_nodes(s)
            structs[s.link.name] = {
                "displacement": n["displacement"],
                "velocity": n["velocity"],
                "contact_force": self.coupling.total_contact_force(s.link.name),
            }
        energy = self._energy(parts)
        self.last_energy = energy  # for the run monitor
        self.writer.frame(self.coupling.time, parts, structs, energy)

    # ------------------------------------------------------------------ the run
    def run(self, progress: bool = False, checkpoint_every: int = 0) -> dict[str, float]:
        """Run to ``time.end``; returns the stage timings [s] (incl. ``wall``).

        Args:
            progress: show a progress bar (rank 0).
            checkpoint_every: write a checkpoint (:mod:`gipsy_cosim.checkpoint`) every this many
                coupling steps and at the last step; 0: none.

        After :func:`gipsy_cosim.checkpoint.restore_checkpoint` the run continues from the
        checkpoint's step and appends to the existing ``results.h5``. When :attr:`stop` is set
        (a signal handler does so; see :mod:`gipsy_cosim.cli`), the run stops after the current
        step, writes a checkpoint if checkpoints are on, and raises :class:`RunInterrupted`.
        """
        t0 = time.perf_counter()
        n = self.scene.n_steps
        every = self.scene.output_every
        resume = getattr(self, "resume_frames", None)
        try:
            if resume is None:
                with self.timers("coupling"):
                    self.coupling.initialize()
                    self._load_work_init()
                with self.timers("output"):
                    self._open_output()
                    self._frame()
            else:
                with self.timers("output"):
                    cells = {s.link.name: self._structure_nodes(s).get("cells") for s in self.structures}
                    self.writer.reopen(resume, getattr(self, "resume_pvd", None), cells)
            first = self.coupling.step_index + 1
            bar = _Progress(n, enabled=progress and self.rank == 0)
            from gipsy_cosim import faults

            fault = faults.from_env()  # a test hook; None in every ordinary run
            ratio = self.coupling.opt.multirate
            i = first
            while i <= n:
                if fault is not None and i == fault[1]:
                    faults.inject(self, fault[0])
                if ratio > 1 and not self._load_work:
                    k = self._macro_limit(i, ratio, every, n, checkpoint_every, fault)
                    i += self.coupling.step(k).steps - 1
                else:
                    self.coupling.step()
                if self._load_work:
                    with self.timers("coupling"):
                        self._load_work_step()
                if i % every == 0 or i == n:
                    with self.timers("output"):
                        self._frame()
                if self.monitor is not None:
                    with self.timers("coupling"):
                        self.monitor(self, i, i % every == 0 or i == n)
                stop = self._stop_requested()
                if checkpoint_every > 0 and (i % checkpoint_every == 0 or i == n or stop):
                    from gipsy_cosim.checkpoint import write_checkpoint

                    with self.timers("output"):
                        write_checkpoint(self)
                if stop:
                    bar.close()
                    raise RunInterrupted(stop, i, self.coupling.time, checkpoint_every > 0)
                bar.update(i, self.coupling.time)
                i += 1
            bar.close()
        finally:
            wall = time.perf_counter() - t0
            secs = self.timers.as_dict() | {"wall": wall}
            with self.timers("output"):
                self.writer.close(
                    timing_attrs(secs)
                    | {
                        "iterations_total": self.coupling.iterations_total,
                        "unconverged_steps": self.coupling.unconverged_steps,
                        "structure_solves": json.dumps({s.link.name: s.link.solves for s in self.structures}),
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

    def _model_switches(self) -> dict[str, str]:
        """``model_switch_time``: per ``model: auto`` structure, its switch time [s] (null: none)."""
        out = {}
        for s in self.structures:
            p = getattr(s.link.participant, "p", None)
            if hasattr(p, "switch_time"):
                out[s.link.name] = p.switch_time
        return {"model_switch_time": json.dumps(out)} if out else {}

    def _stop_requested(self) -> int:
        """The signal number that asked to stop (0: none), agreed by all ranks (collective)."""
        stop = int(self.stop)
        if self.comm is not None and self.comm.size > 1:
            from mpi4py import MPI

            stop = int(self.comm.allreduce(stop, op=MPI.MAX))
        return stop

    def finalize(self) -> None:
        """Finalize every engine (collective)."""
        for s in self.structures:
            s.link.participant.finalize()
        if self.dem is not None:
            self.dem.finalize()


class RunInterrupted(GipsyError):
    """A run stopped on a signal; ``results.h5`` holds every frame written, and a checkpoint if on."""

    def __init__(self, signum: int, step: int, t: float, checkpoint: bool) -> None:
        import signal

        self.exit_code = 128 + signum
        name = signal.Signals(signum).name
        keep = "a checkpoint to restart from (gipsy run --restart DIR)" if checkpoint else "no checkpoint"
        super().__init__(
            f"stopped by {name} after step {step} (t = {t:.6g} s); results.h5 keeps the frames written "
            f"so far, and there is {keep}"
        )


class _Progress:
    """A one-line text progress bar on stderr."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.enabled = total, enabled
        self.t0 = time.perf_counter()
        self.last = -1.0

    def update(self, i: int, t: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < 0.2 and i < self.total:
            return
        self.last = now
        frac = i / self.total
        width = 30
        done = int(width * frac)
        eta = (now - self.t0) * (1 - frac) / frac if frac > 0 else 0.0
        sys.stderr.write(
            f"\r[{'#' * done}{'.' * (width - done)}] {100 * frac:5.1f}%  t = {t:.4g} s  "
            f"step {i}/{self.total}  eta {eta:6.1f} s"
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _liggghts_version() -> str:
    try:
        from gipsy_cosim.adapters.liggghts import engine

        return str(getattr(engine, "LIGGGHTS_VERSION", "3.8.0"))
    except Exception:  # noqa: BLE001 - a version string only
        return "unknown"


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
def build(scene: Scene, raw_yaml: str, out_dir: Path, base_dir: Path, comm: Any = None) -> Simulation:
    """Build the engines a scene needs (only those) and return the simulation (collective)."""
    if comm is None:
        from mpi4py import MPI

        comm = MPI.COMM_WORLD
    timers = StageTimers()
    out_dir = Path(out_dir)
    if comm.rank == 0:
        out_dir.mkdir(parents=True, exist_ok=True)
    comm.Barrier()
    from gipsy_cosim import stability

    stability.check_scene(scene)  # impact overlap and travel per step, before any engine
    from gipsy_cosim.shell_starts import check_shell_starts

    check_shell_starts(scene, base_dir, out_dir)  # no particle starts inside a shell
    with timers("setup"):
        sim = _build(scene, raw_yaml, out_dir, base_dir, comm, timers)
    sim.monitor = stability.RunMonitor()
    return sim


def _build(
    scene: Scene, raw_yaml: str, out_dir: Path, base_dir: Path, comm: Any, timers: StageTimers
) -> Simulation:
    from gipsy_cosim import bridge

    structures = [
        bridge.structure(scene, i, base_dir, comm) for i in range(len(scene.structures))
    ]  # initialized
    dem = None
    if scene.dem is not None:
        dem = bridge.dem(scene, [s.link for s in structures], out_dir, base_dir, comm)
    if dem is not None:
        try:
            dem.initialize()
        except NotImplementedError as exc:
            raise EngineError("the LIGGGHTS adapter is not implemented yet in this build") from exc
    if not structures and dem is None:
        raise ConfigError("given a scene with nothing to simulate, expected dem or structures", "scene")
    return Simulation(scene, raw_yaml, out_dir, dem, structures, comm=comm, timers=timers)
