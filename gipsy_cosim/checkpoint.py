# SPDX-License-Identifier: GPL-3.0-or-later
"""Checkpoints of a coupled run, and restarts from them.

A checkpoint is a folder ``OUT/checkpoints/step_NNNNNNNN/`` holding data-only snapshot files
(:mod:`gipsy_cosim.statefile`: numpy arrays and a JSON tree in an uncompressed ``.npz``, read
with ``allow_pickle=False``, so that restarting from a folder received from someone else cannot
run code):

- ``dem.npz``: the DEM engine's snapshot (:meth:`LiggghtsEngine.save_state`: every particle's
  position, velocity, spin, force and torque, the pair and wall contact histories, the coupling
  surfaces' last states and loads; gathered, the same on every rank, written by rank 0);
- ``run.npz``: the coupling manager's state (interface buffers, relaxation's attributes, step
  counter, sleep flags) and the driver's books (initial energy, load work, frames written,
  ParaView entries, the run monitor's scale), written by rank 0;
- ``structures_rank_RRRR.npz``: each rank's part of every structure's snapshot (the integrator's
  unknowns, history, velocity and acceleration; for beams the nodal and quadrature-point
  rotations and curvatures), written by its rank;
- ``structures_global.npz`` (beams and shells, not the auto ones): the same states keyed by
  original cell and local dof (a shell's contact loads by input node), independent of the
  partition, for a restart on another rank count (rank 0);
- ``manifest.json``, written last: step, time, rank count, frames, the scene, and the size and
  SHA-256 of every file.

A manifest may name only those files, as plain names of regular files in its own folder (no
path, no link, no special file), and each is read for exactly the size the manifest gives: a
crafted manifest cannot make the check read ``/dev/zero`` or a file elsewhere. LIGGGHTS' own
binary restart files are not used (the DEM state is gathered through the library into arrays).

Writing is collective and atomic: all files go into ``checkpoints/.tmp_step_NNNNNNNN``, every rank
fsyncs its files, rank 0 writes the manifest and renames the folder (an atomic ``rename``).
A folder without a manifest, or whose files do not match their hashes, is not a checkpoint.
Only the newest ``keep`` checkpoints are kept.

The structures' states are split by rank the way dolfinx partitions the mesh; a restart on the same
rank count reads each rank's file (bitwise) when every rank holds the parts it held then (the
manifest keeps each rank's fingerprint of them, ``partition_keys``: the partitioner may split the
same mesh otherwise on the same rank count), and one on another rank count, or on other parts,
maps the beams', membranes' and shells' partition-free form onto the new partition (auto beams
and shells: refused). The DEM and coupling states are global.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from gipsy_cosim import statefile
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.outdir import check_target, fresh_dir, register

__all__ = [
    "CHECKPOINT_DIR",
    "write_checkpoint",
    "newest_checkpoint",
    "restore_checkpoint",
    "output_folder",
    "stop_on_signals",
]

CHECKPOINT_DIR = "checkpoints"
# each: checkpoint, close, exit 128 + n. SIGUSR1 is the one Open MPI's mpirun forwards to the ranks
# and then waits for (on SIGINT/SIGTERM it ends the ranks itself a second later, exit 1)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGUSR1)
FORMAT = 2  # 1: pickles (no longer read: loading a pickle can run code)
MANIFEST_LIMIT = 64 << 20  # bytes; a manifest holds the scene text and the file list
_NAME = re.compile(r"(dem|run|structures_global|structures_rank_[0-9]{4})\.npz")
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


def _open_regular(path: Path, size: int | None, limit: int) -> tuple[Any, int]:
    """An open regular file (no link, no special file) and its size: exactly ``size``, else <= ``limit``."""
    fd = os.open(path, os.O_RDONLY | _NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    f = os.fdopen(fd, "rb")
    st = os.fstat(fd)
    why = None
    if not stat.S_ISREG(st.st_mode):
        why = f"{path.name} is not a regular file"
    elif size is None and st.st_size > limit:
        why = f"{path.name} holds {st.st_size} bytes, expected at most {limit}"
    elif size is not None and st.st_size != size:
        why = f"{path.name} holds {st.st_size} bytes, expected {size}"
    if why:
        f.close()
        raise ValueError(why)
    return f, st.st_size


def _read_regular(path: Path, limit: int = MANIFEST_LIMIT) -> bytes:
    """The bytes of a regular file (no link) of at most ``limit`` bytes."""
    f, size = _open_regular(path, None, limit)
    with f:
        data = f.read(size + 1)
    if len(data) != size:
        raise ValueError(f"{path.name} changed size while read")
    return data


def _digest(path: Path, size: int) -> str:
    """The SHA-256 of a regular file (no link) of exactly ``size`` bytes, read in blocks."""
    f, _ = _open_regular(path, size, size)
    h, left = hashlib.sha256(), size
    with f:
        while left > 0:
            block = f.read(min(left, 1 << 20))
            if not block:
                raise ValueError(f"{path.name} changed size while read")
            h.update(block)
            left -= len(block)
        if f.read(1):
            raise ValueError(f"{path.name} changed size while read")
    return h.hexdigest()


def _dump(obj: Any, path: Path) -> dict[str, Any]:
    """Write ``obj`` as a data-only snapshot to ``path`` (fsynced); its size and SHA-256."""
    statefile.dump(obj, path)
    size = path.stat().st_size
    return {"bytes": size, "sha256": _digest(path, size)}


def _load(path: Path) -> Any:
    return statefile.load(path)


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
            fresh_dir(root)  # a real folder, not a planted link
            tmp.mkdir()
        except OSError as exc:
            err = f"{type(exc).__name__}: {exc}"
    err = comm.bcast(err, root=0)
    files = {}
    try:
        if err is not None:
            raise OSError(err)
        fname = f"structures_rank_{rank:04d}.npz"
        files[fname] = _dump(st_states, tmp / fname)
        if rank == 0:
            files["dem.npz"] = _dump(dem_state, tmp / "dem.npz")
            files["run.npz"] = _dump(_run_state(sim), tmp / "run.npz")
            if st_global is not None and sim.structures:
                files["structures_global.npz"] = _dump(st_global, tmp / "structures_global.npz")
    except (OSError, TypeError) as exc:
        err = f"{type(exc).__name__}: {exc}"
    errors = [e for e in comm.allgather(err) if e]
    gathered = comm.gather(files, root=0)
    keys = comm.gather(_partition_keys(sim), root=0)
    final = root / name
    if rank == 0 and not errors:
        allfiles: dict[str, dict[str, Any]] = {}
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
            "partition_keys": keys,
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
        for fname in [*allfiles, "manifest.json"]:
            register(final / fname)
        _prune(root, keep)
    comm.Barrier()
    if errors:
        from gipsy_cosim.errors import OutputError

        raise OutputError(
            f"writing checkpoint {final}: given an I/O failure ({errors[0]}), expected it written; the "
            "run stops here"
        )
    return final


def _prune(root: Path, keep: int) -> None:
    steps = sorted(p for p in root.glob("step_*") if p.is_dir())
    for old in steps[: max(len(steps) - keep, 0)]:
        shutil.rmtree(old, ignore_errors=True)


_FIELDS = {
    "step": int,
    "time": float,
    "ranks": int,
    "frames": int,
    "grid_frames": int,
    "has_structures": bool,
    "structures_global": bool,
    "scene_yaml": str,
    "files": dict,
}


def _valid(folder: Path) -> dict[str, Any] | str:
    """The manifest of a complete checkpoint folder, or why it is not one."""
    try:
        if not stat.S_ISDIR(os.lstat(folder).st_mode):
            return "not a folder (a link or a file)"
        manifest = json.loads(_read_regular(folder / "manifest.json"))
        if not isinstance(manifest, dict):
            return "its manifest.json is not a JSON object"
        if manifest.get("format") == 1:
            return (
                "written by an older gipsy as pickles, which restarts no longer read (loading a pickle "
                "can run code); rerun that run to make a data-only checkpoint"
            )
        if manifest.get("format") != FORMAT:
            return f"its manifest.json has format {manifest.get('format')!r}, expected {FORMAT}"
        for key, kind in _FIELDS.items():
            val = manifest.get(key)
            ok = isinstance(val, (int, float) if kind is float else kind)
            ok = ok and (kind is bool or not isinstance(val, bool))
            if not ok or (kind is int and val < 0):
                return f"its manifest.json has {key} = {str(val)[:40]!r}, expected a {kind.__name__}"
        keys = manifest.get("partition_keys")  # absent in checkpoints written before it was kept
        if keys is not None and not (
            isinstance(keys, list) and len(keys) == manifest["ranks"]
            and all(isinstance(d, dict) and all(isinstance(v, str) for v in d.values()) for d in keys)
        ):
            return f"its manifest.json has partition_keys = {str(keys)[:40]!r}, expected one mapping per rank"
        files = manifest["files"]
        if "run.npz" not in files:
            return "its manifest.json lists no run.npz"
        for fname, entry in files.items():
            if not isinstance(fname, str) or not _NAME.fullmatch(fname):
                return f"its manifest.json lists {str(fname)[:80]!r}, expected only its own snapshot files"
            size = entry.get("bytes") if isinstance(entry, dict) else None
            if type(size) is not int or size < 0 or not isinstance(entry.get("sha256"), str):
                return f"its manifest.json gives {fname} no size and SHA-256"
            if _digest(folder / fname, size) != entry["sha256"]:
                return f"{fname} does not match its SHA-256"
        return manifest
    except (OSError, ValueError) as exc:
        return f"{type(exc).__name__}: {exc}"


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
        newest = None
        for folder in sorted(root.glob("step_*"), reverse=True):
            m = _valid(folder)
            if isinstance(m, dict):
                found = (folder, m)
                break
            newest = newest or f"; the newest, {folder.name}, is not one: {m}"
        if found is None and newest:
            found = ("newest", newest)
        if isinstance(found, tuple) and found[0] != "newest":
            problem = _results_problem(Path(out_dir) / "results.h5", found[1])
            if problem:
                found = problem
    found = comm.bcast(found, root=0)
    if isinstance(found, str):
        raise ConfigError(found, "--restart")
    if found is None or found[0] == "newest":
        why = "" if found is None else found[1]
        raise ConfigError(
            f"given {out_dir}, expected an output folder with a valid checkpoint in "
            f"{CHECKPOINT_DIR}/ (written by gipsy run --checkpoint-every N){why}",
            "--restart",
        )
    return found


def _partition_keys(sim: Any) -> dict[str, str]:
    """The fingerprint, on this rank, of each structure's partition (those that can tell; not collective)."""
    return {s.name: s.partition_key() for s in sim.structures if hasattr(s, "partition_key")}


def _same_partition(sim: Any, manifest: dict[str, Any]) -> bool:
    """Whether every rank holds the parts it held when the checkpoint was written (collective).

    A checkpoint written before the keys were stored is taken to fit, as it was before.
    """
    saved = manifest.get("partition_keys")
    ok = True
    if saved is not None:
        mine = _partition_keys(sim)
        written = saved[sim.comm.rank] if sim.comm.rank < len(saved) else {}
        ok = all(written.get(name) == key for name, key in mine.items())
    return all(sim.comm.allgather(ok))


def _global_structures(sim: Any, states: dict[str, Any]) -> dict[str, Any] | None:
    """Partition-free forms of the structure states (collective), or None if one has none."""
    if not sim.structures:
        return None
    forms = {s.name: s.global_state(states[s.name]) for s in sorted(sim.structures, key=lambda s: s.name)}
    if any(f is None for f in forms.values()):  # the same answer on every rank
        return None
    return forms


def _read_states(folder: Path, manifest: dict[str, Any], comm: Any, dem: bool, repartition: bool) -> tuple:
    """(run, dem, this rank's structures, partition-free structures) of a checkpoint (collective).

    Every rank reads what it needs; a file that is not a data-only snapshot of the expected form
    is refused on every rank at once (ConfigError under ``--restart``).
    """
    err = None
    run = dem_state = st_global = None
    st_states: dict[str, Any] = {}
    name = "run.npz"
    try:
        run = _load(folder / name)
        if not isinstance(run, dict) or not {"coupling", "e0", "load_work", "pvd"} <= run.keys():
            raise statefile.StateFileError("not the coupling manager's state")
        if dem:
            name = "dem.npz"
            dem_state = _load(folder / name)
            if not isinstance(dem_state, dict) or "particles" not in dem_state:
                raise statefile.StateFileError("not a DEM engine's state")
        if repartition:  # written on another rank count: the partition-free form, mapped later
            name = "structures_global.npz"
            st_global = _load(folder / name)
        elif manifest["has_structures"]:
            name = f"structures_rank_{comm.rank:04d}.npz"
            st_states = _load(folder / name)
        for what in (st_global, st_states):
            if what is not None and not isinstance(what, dict):
                raise statefile.StateFileError("not the structures' states by name")
    except (OSError, statefile.StateFileError) as exc:
        err = f"given {folder / name}, expected a gipsy data-only checkpoint file ({exc})"
    errors = [e for e in comm.allgather(err) if e]
    if errors:
        raise ConfigError(errors[0], "--restart")
    return run, dem_state, st_states, st_global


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
    has_dem = sim.dem is not None
    run, dem_state, st_states, st_global = _read_states(folder, manifest, comm, has_dem, repartition)
    # the fresh engines' own t = 0 state first: buffers sized, reference positions and ids cached
    sim.coupling.initialize()
    sim.audit.init_load_work()
    sim.particle_frame()  # fixes the particle id order of the output
    if not repartition and manifest["has_structures"] and not _same_partition(sim, manifest):
        # the same rank count, other parts (the partitioner placed cells otherwise): the per-rank
        # states do not fit; the partition-free form does
        if not manifest.get("structures_global"):
            raise ConfigError(
                f"checkpoint {folder}: given ranks that hold other parts of the structures' meshes "
                "than when it was written, expected the same parts (this checkpoint has no "
                "partition-free form to map)",
                "--restart",
            )
        st_global = _read_states(folder, manifest, comm, False, True)[3]
        repartition = True
    if repartition:  # onto this partition (the shells' meshes exist only after initialize)
        st_states = {s.name: s.local_state(st_global[s.name]) for s in sim.structures}
    for s in sim.structures:
        s.restore_state(st_states[s.name])
    if sim.dem is not None:
        n_fresh = len(sim.particle_frame().raw.ids)
        # an engine with id_universe (LIGGGHTS) makes the particle set the checkpoint's itself
        if len(dem_state.particles.ids) != n_fresh and not hasattr(sim.dem, "id_universe"):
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
        out = check_target(Path(args.restart), "--restart")
        if args.out and Path(args.out).resolve() != out.resolve():
            raise ConfigError(
                f"given --out {args.out} and --restart {out}, expected the same folder", "--out"
            )
        if not (out / "results.h5").is_file() or (out / "results.h5").is_symlink():
            raise ConfigError(
                f"given {out}, expected an output folder holding results.h5 (a file, not a link)", "--restart"
            )
        return out
    return check_target(Path(args.out) if args.out else default, "--out")


@contextmanager
def stop_on_signals(sim: Any) -> Iterator[None]:
    """While inside: SIGINT, SIGTERM, SIGHUP and SIGUSR1 ask ``sim`` to stop after its current step.

    The run then writes a checkpoint (if on), closes ``results.h5`` and raises
    :class:`~gipsy_cosim.run.RunInterrupted`. A second signal interrupts at once
    (``KeyboardInterrupt``; ``results.h5`` is still closed by the run's ``finally``).
    """
    from gipsy_cosim.launch import stop_signal_from_file

    def handler(signum: int, frame: Any) -> None:
        if sim.stop:
            raise KeyboardInterrupt
        # under `gipsy run --ranks N`, SIGUSR1 carries the launcher's SIGINT/SIGTERM/SIGHUP
        sim.stop = (signum == signal.SIGUSR1 and stop_signal_from_file()) or signum

    old = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
