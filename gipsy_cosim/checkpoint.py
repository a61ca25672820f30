# SPDX-License-Identifier: GPL-3.0-or-later
"""Checkpoints of a coupled run, and restarts from them.

A checkpoint is a folder ``OUT/checkpoints/step_NNNNNNNN/`` holding:

- ``dem.pkl``: the DEM engine's snapshot (:meth:`LiggghtsEngine.save_state`: every particle's
  position, velocity, spin, force and torque, the pair and wall contact histories, the coupling
  surfaces' last states and loads; gathered, the same on every rank, written by rank 0);
- ``run.pkl``: the coupling manager's state (interface buffers, relaxation scale, step counter,
  sleep flags) and the driver's books (initial energy, load work, frames written, ParaView
  entries, the run monitor's scale), written by rank 0;
- ``structures_rank_RRRR.pkl``: each rank's part of every structure's snapshot (the integrator's
  unknowns, history, velocity and acceleration; for beams the nodal and quadrature-point
  rotations and curvatures), written by its rank;
- ``structures_global.pkl`` (beams and shells, not the auto ones): the same states keyed by
  original cell and local dof (a shell's contact loads by input node), independent of the
  partition, for a restart on another rank count (rank 0);
- ``manifest.json``, written last: step, time, rank count, frames, the scene, and the SHA-256 of
  every file.

Writing is collective and atomic: all files go into ``checkpoints/.tmp_step_NNNNNNNN``, every rank
fsyncs its files, rank 0 writes the manifest and renames the folder (an atomic ``rename``).
A folder without a manifest, or whose files do not match their hashes, is not a checkpoint.
Only the newest ``keep`` checkpoints are kept.

The structures' states are split by rank the way dolfinx partitions the mesh; a restart on the same
rank count reads each rank's file (bitwise), one on another rank count maps the beams' and
shells' partition-free form onto the new partition (auto beams and shells: refused). The DEM and
coupling states are global.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import shutil
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from gipsy_cosim.errors import ConfigError

__all__ = [
    "CHECKPOINT_DIR",
    "write_checkpoint",
    "newest_checkpoint",
    "restore_checkpoint",
    "output_folder",
    "prepare_output",
    "stop_on_signals",
]

CHECKPOINT_DIR = "checkpoints"
FORMAT = 1


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _dump(obj: Any, path: Path) -> str:
    """Pickle ``obj`` to ``path``, fsync it; return its SHA-256."""
    with open(path, "wb") as f:
        pickle.dump(obj, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    return _digest(path)


def _load(path: Path) -> Any:
    with open(path, "rb") as f:
        return pickle.load(f)  # noqa: S301 - our own files, checked against the manifest's hashes


def _scene_key(scene_yaml: str) -> Any:
    """The scene as data, without what a restart may change (``time.end``)."""
    data = yaml.safe_load(scene_yaml) or {}
    if isinstance(data.get("time"), dict):
        data["time"] = {k: v for k, v in data["time"].items() if k != "end"}
    return data


def _run_state(sim: Any) -> dict[str, Any]:
    mon = sim.monitor
    return {
        "coupling": sim.coupling.save_state(),
        "e0": sim.audit.e0,
        "load_work": sim.audit.load_work,
        "frames": sim.writer.n,
        "pvd": {k: list(p.entries) for k, p in sim.writer._pvd.items()},
        "monitor": None if mon is None else {"energy_scale": getattr(mon, "energy_scale", 0.0)},
    }


def write_checkpoint(sim: Any, keep: int = 2) -> Path:
    """Write a checkpoint of ``sim`` at its current step (collective); return its folder."""
    comm = sim.comm
    rank, size = comm.rank, comm.size
    step = sim.coupling.step_index
    root = Path(sim.out_dir) / CHECKPOINT_DIR
    name = f"step_{step:08d}"
    tmp = root / f".tmp_{name}"
    # every engine call is collective: all ranks take the snapshots in the same order
    dem_state = sim.dem.save_state() if sim.dem is not None else None
    st_states = {s.name: s.save_state() for s in sim.structures}
    st_global = _global_structures(sim, st_states)  # collective; None if a structure has no such form
    err = None
    if rank == 0:
        try:
            shutil.rmtree(tmp, ignore_errors=True)
            tmp.mkdir(parents=True)
        except OSError as exc:
            err = f"{type(exc).__name__}: {exc}"
    err = comm.bcast(err, root=0)
    files = {}
    try:
        if err is not None:
            raise OSError(err)
        fname = f"structures_rank_{rank:04d}.pkl"
        files[fname] = _dump(st_states, tmp / fname)
        if rank == 0:
            files["dem.pkl"] = _dump(dem_state, tmp / "dem.pkl")
            files["run.pkl"] = _dump(_run_state(sim), tmp / "run.pkl")
            if st_global is not None and sim.structures:
                files["structures_global.pkl"] = _dump(st_global, tmp / "structures_global.pkl")
    except OSError as exc:
        err = f"{type(exc).__name__}: {exc}"
    errors = [e for e in comm.allgather(err) if e]
    gathered = comm.gather(files, root=0)
    final = root / name
    if rank == 0 and not errors:
        allfiles: dict[str, str] = {}
        for d in gathered:
            allfiles.update(d)
        manifest = {
            "format": FORMAT,
            "step": step,
            "time": sim.coupling.time,
            "ranks": size,
            "frames": sim.writer.n,
            # frames on the output grid up to here; a run that ended off the grid also wrote its
            # last step, which a continued run must not keep (it would appear out of the series)
            "grid_frames": min(sim.writer.n, step // sim.scene.output_every + 1),
            "has_structures": bool(sim.structures),
            "structures_global": st_global is not None and bool(sim.structures),
            "scene_yaml": sim.raw_yaml,
            "files": allfiles,
        }
        with open(tmp / "manifest.json", "w") as f:
            json.dump(manifest, f, indent=1)
            f.flush()
            os.fsync(f.fileno())
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        _prune(root, keep)
    comm.Barrier()
    if errors:
        from gipsy_cosim.errors import EngineError

        raise EngineError(
            f"writing checkpoint {final}: given an I/O failure ({errors[0]}), expected it written"
        )
    return final


def _prune(root: Path, keep: int) -> None:
    steps = sorted(p for p in root.glob("step_*") if p.is_dir())
    for old in steps[: max(len(steps) - keep, 0)]:
        shutil.rmtree(old, ignore_errors=True)


def _valid(folder: Path) -> dict[str, Any] | None:
    """The manifest of a complete checkpoint folder, or None."""
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
        if manifest.get("format") != FORMAT:
            return None
        for fname, digest in manifest["files"].items():
            if _digest(folder / fname) != digest:
                return None
        return manifest
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _results_problem(path: Path, manifest: dict[str, Any]) -> str | None:
    """Why ``results.h5`` cannot be continued from this checkpoint, or None."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            have = int(f["time"].shape[0])
    except (OSError, KeyError) as exc:
        return f"given {path}, expected a readable results file to continue ({exc})"
    if have < int(manifest["grid_frames"]):
        return (
            f"given {path} with {have} frames, expected at least the {manifest['grid_frames']} frames "
            "written before the checkpoint; the results file does not belong to this checkpoint"
        )
    return None


def newest_checkpoint(out_dir: Path, comm: Any) -> tuple[Path, dict[str, Any]]:
    """The newest valid checkpoint of an output folder and its manifest (collective).

    Raises:
        ConfigError: the folder holds no valid checkpoint.
    """
    found = None
    if comm.rank == 0:
        root = Path(out_dir) / CHECKPOINT_DIR
        for folder in sorted((p for p in root.glob("step_*") if p.is_dir()), reverse=True):
            m = _valid(folder)
            if m is not None:
                found = (folder, m)
                break
        if found is not None:
            problem = _results_problem(Path(out_dir) / "results.h5", found[1])
            if problem:
                found = problem
    found = comm.bcast(found, root=0)
    if isinstance(found, str):
        raise ConfigError(found, "--restart")
    if found is None:
        raise ConfigError(
            f"given {out_dir}, expected an output folder with a valid checkpoint in "
            f"{CHECKPOINT_DIR}/ (written by gipsy run --checkpoint-every N)",
            "--restart",
        )
    return found


def _global_structures(sim: Any, states: dict[str, Any]) -> dict[str, Any] | None:
    """Partition-free forms of the structure states (collective), or None if one has none."""
    if not sim.structures:
        return None
    forms = {s.name: s.global_state(states[s.name]) for s in sorted(sim.structures, key=lambda s: s.name)}
    if any(f is None for f in forms.values()):  # the same answer on every rank
        return None
    return forms


def restore_checkpoint(sim: Any, folder: Path, manifest: dict[str, Any]) -> None:
    """Put a freshly built ``sim`` into the state of a checkpoint (collective).

    The engines must be built from the same scene (``time.end`` may differ). Afterwards
    :meth:`Simulation.run` continues from the checkpoint's step and appends to ``results.h5``.
    """
    comm = sim.comm
    if _scene_key(manifest["scene_yaml"]) != _scene_key(sim.raw_yaml):
        raise ConfigError(
            f"given a scene that differs from the one checkpoint {folder} was written with, expected "
            "the same scene (only time.end may change on a restart)",
            "--restart",
        )
    repartition = manifest["has_structures"] and manifest["ranks"] != comm.size
    if repartition and not manifest.get("structures_global"):
        raise ConfigError(
            f"given {comm.size} MPI rank(s), expected {manifest['ranks']}: checkpoint {folder} holds "
            "structure states partitioned over that many ranks; restart on the same rank count",
            "--restart",
        )
    if manifest["step"] > sim.scene.n_steps:
        raise ConfigError(
            f"given time.end = {sim.scene.time.end:g} s, expected at least the checkpoint's time "
            f"{manifest['time']:g} s",
            "--restart",
        )
    moving = [w.name for w in (sim.scene.dem.walls if sim.scene.dem is not None else []) if any(w.velocity)]
    if moving:
        raise ConfigError(
            f"given moving walls {moving}, expected none: LIGGGHTS moves walls from its own clock, "
            "which a restart does not carry over",
            "--restart",
        )
    run = _load(folder / "run.pkl")
    dem_state = _load(folder / "dem.pkl") if sim.dem is not None else None
    rank_file = folder / f"structures_rank_{comm.rank:04d}.pkl"
    if repartition:  # written on another rank count: the partition-free form, mapped below
        st_global = _load(folder / "structures_global.pkl")
    else:
        st_states = _load(rank_file) if manifest["has_structures"] else {}
    # the fresh engines' own t = 0 state first: buffers sized, reference positions and ids cached
    sim.coupling.initialize()
    sim.audit.init_load_work()
    sim.particle_frame()  # fixes the particle id order of the output
    if repartition:  # onto this partition (the shells' meshes exist only after initialize)
        st_states = {s.name: s.local_state(st_global[s.name]) for s in sim.structures}
    for s in sim.structures:
        s.restore_state(st_states[s.name])
    if sim.dem is not None:
        n_fresh = len(sim.particle_frame().raw.ids)
        if len(dem_state.particles.ids) != n_fresh:
            from gipsy_cosim.errors import EngineError

            raise EngineError(
                f"checkpoint {folder}: given {len(dem_state.particles.ids)} particles (some left the "
                f"domain), expected all {n_fresh}: a restart cannot remove lost particles from LIGGGHTS"
            )
        sim.dem.restore_state(dem_state)
        sim.snapshots.invalidate()
    sim.coupling.restore_state(run["coupling"])
    sim.audit.e0 = run["e0"]
    sim.audit.load_work = run["load_work"]
    if sim.monitor is not None and run["monitor"] is not None:
        sim.monitor.energy_scale = run["monitor"]["energy_scale"]
    sim.resume_frames = int(manifest["grid_frames"])
    sim.resume_pvd = run["pvd"]


# ============================================================================ the output folder
def output_folder(args: Any, default: Path) -> Path:
    """The output folder of ``gipsy run`` from ``--out``, ``--restart`` and the scene's default."""
    if args.checkpoint_every < 0:
        raise ConfigError(
            f"given {args.checkpoint_every}, expected N >= 0 (0: no checkpoints)", "--checkpoint-every"
        )
    if args.restart:
        if args.overwrite:
            raise ConfigError(
                "given both --restart and --overwrite, expected one: --restart continues the results "
                "in DIR, --overwrite replaces them",
                "--restart",
            )
        out = Path(args.restart)
        if args.out and Path(args.out).resolve() != out.resolve():
            raise ConfigError(
                f"given --out {args.out} and --restart {out}, expected the same folder", "--out"
            )
        if not (out / "results.h5").is_file():
            raise ConfigError(f"given {out}, expected an output folder holding results.h5", "--restart")
        return out
    return Path(args.out) if args.out else default


def prepare_output(out: Path, overwrite: bool, comm: Any, restart: bool = False) -> None:
    """Refuse to write a new run into a folder holding an earlier one, unless told (collective).

    An existing ``results.h5`` or ``checkpoints/`` means an earlier run: a new run would overwrite
    it or mix with it, so it is refused unless ``--overwrite`` (they are removed first) or
    ``--restart`` (the run continues them).
    """
    out = Path(out)
    earlier = [n for n in ("results.h5", CHECKPOINT_DIR) if (out / n).exists()]
    if restart or not earlier:
        return
    if not overwrite:
        raise ConfigError(
            f"given output folder {out}, which holds {' and '.join(earlier)} of an earlier run; expected "
            f"a new folder (--out DIR), --overwrite to replace that run, or --restart {out} to continue it",
            "--out",
        )
    if comm.rank == 0:
        (out / "results.h5").unlink(missing_ok=True)
        shutil.rmtree(out / CHECKPOINT_DIR, ignore_errors=True)
        shutil.rmtree(out / "paraview", ignore_errors=True)
    comm.Barrier()


@contextmanager
def stop_on_signals(sim: Any) -> Iterator[None]:
    """While inside: SIGINT and SIGTERM ask ``sim`` to stop after its current step.

    The run then writes a checkpoint (if on), closes ``results.h5`` and raises
    :class:`~gipsy_cosim.run.RunInterrupted`. A second signal interrupts at once
    (``KeyboardInterrupt``; ``results.h5`` is still closed by the run's ``finally``).
    """

    def handler(signum: int, frame: Any) -> None:
        if sim.stop:
            raise KeyboardInterrupt
        sim.stop = signum

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
