# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``gipsy`` command line.

Each subcommand is a function ``cmd_<name>(args) -> int`` registered in :func:`build_parser`.
A :class:`~gipsy_cosim.errors.GipsyError` is printed as one line (no traceback) and turned into
its exit code; any other exception is a defect of gipsy, said as one line too (exit code 1) with
the advice to run with ``--debug`` (or ``GIPSY_DEBUG=1``), which shows the traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable

from gipsy_cosim._version import __version__
from gipsy_cosim.errors import ConfigError, GipsyError, safe_text

__all__ = ["build_parser", "main"]


def cmd_doctor(args: argparse.Namespace) -> int:
    """Report the engine stack (see :mod:`gipsy_cosim.doctor`)."""
    from gipsy_cosim import doctor

    return doctor.main()


def cmd_validate(args: argparse.Namespace) -> int:
    """Validate a scene without starting any engine."""
    from pathlib import Path

    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.scene import load_scene

    scene, _ = load_scene(args.case, args.set)
    case_dir = Path(args.case).parent
    # every check `gipsy run` makes before it starts an engine, and no engine
    for w in Assembly(scene, case_dir, case_dir / scene.output.dir).warnings:
        print(f"warning: {safe_text(w)}", file=sys.stderr)
    parts = []
    if scene.dem is not None:
        n = len(scene.dem.particles)
        parts.append(f"{n} particle entr{'y' if n == 1 else 'ies'}")
    parts.append(f"{len(scene.structures)} structure(s)")
    dem_dt = f", DEM dt {scene.dem_dt:g} s" if scene.dem is not None else ""
    steps = f"{scene.n_steps} steps of {scene.time.dt:g} s{dem_dt}"
    print(f"{safe_text(args.case, 500)}: valid scene {scene.name!r} ({', '.join(parts)}; {steps})")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    """Run a scene: validate everything, build the engines, step, write results."""
    from pathlib import Path

    from gipsy_cosim import checkpoint, mpi_defaults, outdir
    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.progress import choose_mode
    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    if args.ranks is not None:
        return _launch(args)
    if not 0.0 < args.progress_every < 1e9:  # NaN fails too
        raise ConfigError(f"given {args.progress_every!r}, expected seconds > 0", "--progress-every")
    if args.restart is not None and not args.restart.strip():
        raise ConfigError("given an empty name, expected the folder of the run to continue", "--restart")
    # the run handles SIGINT, SIGTERM and SIGHUP itself (checkpoint, close, exit 128 + n): PETSc,
    # when dolfinx starts it, must not install its own handler (which exits 59 with a PETSc trace)
    os.environ["PETSC_OPTIONS"] = f"{os.environ.get('PETSC_OPTIONS', '')} -no_signal_handler".strip()
    scene, raw = load_scene(args.case, args.set)  # everything is validated before any engine starts
    out = checkpoint.output_folder(args, Path(args.case).parent / scene.output.dir)
    assembly = Assembly(scene, Path(args.case).parent, out)  # the adapters' own checks, still no engine
    for w in assembly.warnings:
        print(f"warning: {w}", file=sys.stderr)
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    crowded = mpi_defaults.crowded(comm.size) if comm.rank == 0 else None
    if crowded:
        print(f"warning: {crowded}", file=sys.stderr)
    # locked for the whole run; an earlier run's files replaced only on --overwrite
    outdir.claim(
        out, comm, restart=bool(args.restart), overwrite=args.overwrite, allow_nonempty=args.allow_nonempty
    )
    found = checkpoint.newest_checkpoint(out, comm) if args.restart else None
    t0 = time.perf_counter()
    sim = build(scene, scene_to_yaml(raw), out, Path(args.case).parent, comm=comm, assembly=assembly)
    try:
        if found is not None:
            checkpoint.restore_checkpoint(sim, *found)
            if sim.rank == 0:
                print(f"restart: from {found[0]} (step {found[1]['step']}, t = {found[1]['time']:.6g} s)")
        with checkpoint.stop_on_signals(sim):
            sim.run(progress=choose_mode(args.quiet), checkpoint_every=args.checkpoint_every,
                    progress_every=args.progress_every)
    finally:
        sim.finalize()
    if sim.rank == 0:
        print(f"results: {out / 'results.h5'}")
        wall = sim.wall_seconds if sim.wall_seconds is not None else time.perf_counter() - t0
        print(sim.timers.summary(wall))  # the wall written as timing_wall (set-up included)
        if args.plot:
            from gipsy_cosim.plot import plot_results

            for f in plot_results(out):
                print(f"plot: {f}")
    return 0


def _launch(args: argparse.Namespace) -> int:
    """``gipsy run --ranks N``: the run under mpirun, stopped cleanly by signals (see gipsy_cosim.launch)."""
    from gipsy_cosim import launch

    if args.ranks < 1:
        raise ConfigError(f"given {args.ranks}, expected a rank count of at least 1", "--ranks")
    if any(k in os.environ for k in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK")):
        raise ConfigError(
            "given --ranks inside an MPI job, expected either `gipsy run --ranks N` or "
            "`mpirun -n N gipsy run`",
            "--ranks",
        )
    return launch.relaunch(args.ranks, args.argv)


def cmd_plot(args: argparse.Namespace) -> int:
    """Write PNG time-series plots of a results folder."""
    from pathlib import Path

    from gipsy_cosim.plot import plot_results

    out = None if args.out is None else Path(args.out)
    for f in plot_results(Path(args.dir), args.times, args.magnify, args.view, out):
        print(f)
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Write a results folder's probes, per-step history and energy as CSV."""
    from pathlib import Path

    from gipsy_cosim.export import export_csv

    if not args.csv:
        raise ConfigError("given no format, expected --csv (the only export format)", "export")
    for f in export_csv(Path(args.dir), None if args.out is None else Path(args.out)):
        print(f)
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """Run a case at several fidelity settings; table and plot of error against cost."""
    from gipsy_cosim.study import main_study

    if args.map:
        from gipsy_cosim.stability_map import main_map_cli

        return main_map_cli(args.case, args.vary, args.set, args.out, args.map, args.jobs, args.ranks)
    return main_study(args.case, args.vary, args.set, args.out, args.design, args.samples, args.jobs,
                      args.ranks)


def cmd_tune(args: argparse.Namespace) -> int:
    """Find the cheapest setting that meets error targets: search short runs, verify in full."""
    from gipsy_cosim.tune import main_tune

    return main_tune(args.case, args.target, args.vary, args.set, args.search_set, args.out, args.jobs,
                     args.ranks)


def cmd_bench(args: argparse.Namespace) -> int:
    """Time a coupled run against its engines alone, and the text-file exchange against memory."""
    from gipsy_cosim.bench import main_bench

    return main_bench(args.case, args.steps, args.json, args.set, args.out, not args.no_files)


def cmd_init(args: argparse.Namespace) -> int:
    """Write a commented starting scene and a README into a new folder."""
    from gipsy_cosim.templates import write_template

    for f in write_template(args.name, args.template):
        print(f)
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    """Print (or write) the JSON schema of the scene format."""
    import json

    from gipsy_cosim.scene import Scene

    text = json.dumps(Scene.model_json_schema(), indent=1, sort_keys=True) + "\n"
    if args.out:
        from pathlib import Path

        Path(args.out).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


def _jobs(p: argparse.ArgumentParser) -> None:
    p.add_argument("--jobs", metavar="J", type=int, help="runs at once (default: cores / ranks)")
    p.add_argument("--ranks", metavar="R", type=int, default=1, help="MPI ranks per run (default 1)")


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="gipsy", description="Co-simulation of DEM particles (LIGGGHTS) and thin structures (dolfinx)."
    )
    parser.add_argument("--version", action="version", version=f"gipsy-cosim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("doctor", help="report Python, dolfinx, PETSc, LIGGGHTS and MPI; refuse a mixed MPI")
    p.set_defaults(func=cmd_doctor)
    p = sub.add_parser("run", help="run a scene (CASE.yaml) and write DIR/results.h5 and ParaView files")
    p.add_argument("case", metavar="CASE.yaml")
    p.add_argument("--out", metavar="DIR", help="output folder (default: the scene's output.dir)")
    p.add_argument(
        "--set",
        metavar="key.path=value",
        action="append",
        default=[],
        help="override a scene value, e.g. --set coupling.substeps=4 (repeatable)",
    )
    p.add_argument(
        "--quiet", action="store_true", help="no progress (a redrawn line in a terminal, log lines otherwise)"
    )
    p.add_argument(
        "--progress-every",
        metavar="SECONDS",
        type=float,
        default=10.0,
        help="without a terminal (a pipe, a file, mpirun): one progress line every SECONDS of wall time "
        "(default 10)",
    )
    p.add_argument(
        "--ranks",
        metavar="N",
        type=int,
        help="run on N MPI ranks under mpirun (GIPSY_MPIRUN); SIGINT/SIGTERM/SIGHUP then stop it cleanly",
    )
    p.add_argument(
        "--plot", action="store_true", help="also write the PNG plots of `gipsy plot DIR` at the end"
    )
    p.add_argument(
        "--checkpoint-every",
        metavar="N",
        type=int,
        default=0,
        help="write a checkpoint every N coupling steps, at the end and on SIGINT/SIGTERM (DIR/checkpoints)",
    )
    p.add_argument(
        "--restart", metavar="DIR", help="continue the run in folder DIR from its newest valid checkpoint"
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an earlier run in the output folder (only its own files; refused beside others)",
    )
    p.add_argument(
        "--allow-nonempty",
        action="store_true",
        help="write into a folder that holds other files (kept; entries of the run's own names replaced)",
    )
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("validate", help="check a scene without running any engine")
    p.add_argument("case", metavar="CASE.yaml")
    p.add_argument("--set", metavar="key.path=value", action="append", default=[])
    p.set_defaults(func=cmd_validate)
    p = sub.add_parser("study", help="run a case at several settings; error against cost (table, PNG)")
    p.add_argument("case", metavar="CASE.yaml")
    p.add_argument(
        "--vary", metavar="key.path=v1,v2,...", action="append", default=[], help="values, finest first"
    )
    p.add_argument("--set", metavar="key.path=value", action="append", default=[], help="for every run")
    p.add_argument("--out", metavar="DIR", help="study folder (default: output.dir/study)")
    p.add_argument("--design", choices=["one_at_a_time", "full", "lhs"], help="default: study.design")
    p.add_argument("--samples", metavar="N", type=int, help="points of an lhs design")
    _jobs(p)
    p.add_argument("--map", metavar="KEY", nargs=2, help="a stability map over two of the varied keys")
    p.set_defaults(func=cmd_study)
    p = sub.add_parser("tune", help="the cheapest setting meeting error targets (search, then verify)")
    p.add_argument("case", metavar="CASE.yaml")
    p.add_argument("--target", metavar="MEASURE<=BOUND", action="append", default=[],
                   help="e.g. 'tip<=1%%' (repeatable; measures: study.measures or tip, peak_force, rebound)")
    p.add_argument("--vary", metavar="key.path=v1,v2,...", action="append", default=[], help="finest first")
    p.add_argument("--set", metavar="key.path=value", action="append", default=[], help="for every run")
    p.add_argument("--search-set", metavar="key.path=value", action="append", default=[],
                   help="for the search runs only (e.g. a shorter time.end)")
    p.add_argument("--out", metavar="DIR", help="tune folder (default: output.dir/tune)")
    _jobs(p)
    p.set_defaults(func=cmd_tune)
    p = sub.add_parser("plot", help="write PNG time-series plots of a results folder")
    p.add_argument("dir", metavar="DIR")
    p.add_argument("--times", metavar="T", type=float, nargs="+", help="snapshot times [s]")
    p.add_argument("--magnify", metavar="F", type=float, default=1.0, help="scale structure displacements")
    p.add_argument("--view", choices=("auto", "xz", "yz", "xy", "3d"), default="auto",
                   help="snapshot view: two axes (auto: the two of largest extent) or 3d")
    p.add_argument("--out", metavar="DIR", help="folder for the PNG files (default: DIR)")
    p.set_defaults(func=cmd_plot)
    p = sub.add_parser("export", help="write probes, the per-step history and the energy of a run as CSV")
    p.add_argument("dir", metavar="DIR")
    p.add_argument("--csv", action="store_true", help="CSV files (probes.csv, history.csv, energy.csv)")
    p.add_argument("--out", metavar="DIR2", help="folder for the files (default: DIR)")
    p.set_defaults(func=cmd_export)
    p = sub.add_parser(
        "bench", help="time a run against its engines alone; text-file against in-memory exchange"
    )
    p.add_argument("case", metavar="CASE.yaml")
    p.add_argument("--steps", metavar="N", type=int, help="coupling steps to run (default: the whole case)")
    p.add_argument("--json", metavar="FILE", help="write the figures to this JSON file")
    p.add_argument("--set", metavar="key.path=value", action="append", default=[])
    p.add_argument("--out", metavar="DIR", help="work folder (default: output.dir/bench)")
    p.add_argument("--no-files", action="store_true", help="skip the text-file exchange run")
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("init", help="write a commented starting scene and README into a new folder NAME")
    p.add_argument("name", metavar="NAME", help="the new folder; its name is the scene's name")
    p.add_argument("--template", choices=["rod", "plate", "grains-on-shell"], default="rod")
    p.set_defaults(func=cmd_init)
    p = sub.add_parser("schema", help="print the JSON schema of the scene format (for editor completion)")
    p.add_argument("--out", metavar="FILE", help="write it to FILE instead")
    p.set_defaults(func=cmd_schema)
    debug = "on an error, show the Python traceback (as GIPSY_DEBUG=1 does)"
    parser.add_argument("--debug", action="store_true", help=debug)
    for p in sub.choices.values():  # also after the command: gipsy run CASE --debug
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    return parser


def _launcher_rank() -> int:
    """The rank the MPI launcher gave this process (0 when not launched by mpirun)."""
    for key in ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"):
        value = os.environ.get(key, "")
        if value.isdigit():
            return int(value)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gipsy`` console command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] | None = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    args.argv = list(sys.argv[1:] if argv is None else argv)
    debug = args.debug or bool(os.environ.get("GIPSY_DEBUG"))
    try:
        return func(args)
    except GipsyError as exc:
        if debug:
            raise
        rank = _launcher_rank()
        if rank == 0:
            print(f"gipsy {args.command}: error: {exc}", file=sys.stderr)
        elif not (isinstance(exc, ConfigError) or getattr(exc, "collective", False)):
            # every rank validates the same input, so a ConfigError is said once, by rank 0 (and
            # so is a stop on a signal, which all ranks agree on); other errors may be one rank's own
            print(f"gipsy {args.command}: error (rank {rank}): {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"gipsy {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a defect of gipsy: one line, the traceback only when asked for
        if debug:
            raise
        rank = _launcher_rank()
        who = f" (rank {rank})" if rank else ""
        print(
            f"gipsy {args.command}: internal error{who}: {type(exc).__name__}: {safe_text(str(exc), 500)} "
            "(a defect of gipsy: run with --debug for the traceback, and please report it)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
