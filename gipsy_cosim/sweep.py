# SPDX-License-Identifier: GPL-3.0-or-later
"""The points of a study and their runs: designs, resumable folders, parallel processes.

Designs over the knobs of ``vary`` (key path -> values, the finest first):

- ``one_at_a_time``: the reference (every knob at its first value), then each other value of each
  knob with the others at the reference's;
- ``full``: every combination (the reference among them);
- ``lhs``: the reference plus a Latin hypercube of ``samples`` combinations: along each knob the
  samples fall into ``samples`` equal strata of its value list, once each, in an order drawn with
  ``seed`` (so every value is used about equally, and no two samples share a stratum).

Every design also runs the ``case`` (the scene as written) and each ``marked`` setting.

Each point runs as ``gipsy run CASE --out FOLDER --set ...`` (the one run path of gipsy, in a child
process, so that an engine that ends its process ends only that point) into a folder named by a
hash of its overrides (the run's own folder is ``FOLDER/run``); ``point.json`` records the
overrides, the exit code and the last line of the error. A study run again skips every point
whose folder says it finished (its results or its refusal would be the same), so an interrupted
study resumes where it stopped. ``jobs`` points run
at once (default: the number of cores / the ranks per point). Under ``mpirun`` with more than one
rank the points run in-process, one after the other, collectively.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
import subprocess
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError

__all__ = [
    "Point", "Outcome", "design", "yaml_value", "point_folder", "run_points", "run_one", "study_overrides",
    "STATUS",
]

#: exit code of ``gipsy run`` -> a point's status (others: ``failed``)
STATUS = {0: "ok", 2: "refused", 4: "stopped", 3: "engine error"}
#: statuses a resumed study keeps (an interrupted or failed point runs again)
FINISHED = ("ok", "refused", "stopped", "engine error")


def yaml_value(v: Any) -> str:
    """``v`` as a YAML flow value for ``--set``."""
    import yaml

    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()


@dataclass
class Point:
    """One setting of a study: its label, kind (case, reference, point, marked) and overrides."""

    label: str
    overrides: list[str]
    kind: str = "point"
    values: dict[str, Any] = field(default_factory=dict)  # knob -> value (the reference's for the rest)


@dataclass
class Outcome:
    """What one run of a point gave: status, exit code, the error's last line, its folder."""

    status: str
    code: int
    message: str
    folder: Path

    @property
    def results(self) -> Path:
        """The run's results.h5."""
        return self.folder / "run" / "results.h5"


def _label(values: dict[str, Any], ref: dict[str, Any]) -> str:
    changed = [f"{k}={yaml_value(v)}" for k, v in values.items() if v != ref[k]]
    return ", ".join(changed) if changed else "reference"


def design(
    vary: dict[str, list[Any]],
    kind: str = "one_at_a_time",
    common: Sequence[str] = (),
    samples: int = 10,
    seed: int = 0,
    marked: dict[str, list[str]] | None = None,
) -> list[Point]:
    """The points of a study: the case, the reference, the design's points, the marked settings."""
    common = list(common)
    ref = {k: v[0] for k, v in vary.items()}
    combos: list[dict[str, Any]]
    if kind == "one_at_a_time":
        combos = [ref] + [{**ref, k: v} for k, vals in vary.items() for v in vals[1:]]
    elif kind == "full":
        combos = [dict(zip(vary, c, strict=True)) for c in itertools.product(*vary.values())]
    elif kind == "lhs":
        rng = np.random.default_rng(seed)
        cols = {}
        for k, vals in vary.items():
            strata = (rng.permutation(samples) + rng.random(samples)) / samples  # one per stratum
            cols[k] = [vals[min(int(s * len(vals)), len(vals) - 1)] for s in strata]
        combos = [ref] + [{k: cols[k][i] for k in vary} for i in range(samples)]
    else:
        raise ValueError(f"given design {kind!r}, expected one_at_a_time, full or lhs")
    points = [Point("case", common, "case")]
    seen: set[str] = set()
    for c in combos:
        label = _label(c, ref)
        if label in seen:
            continue  # lhs and full may draw a combination twice (the reference, too)
        seen.add(label)
        ov = common + [f"{k}={yaml_value(v)}" for k, v in c.items()]
        points.append(Point(label, ov, "reference" if label == "reference" else "point", dict(c)))
    points.sort(key=lambda p: {"case": 0, "reference": 1}.get(p.kind, 2))
    for name, ov in (marked or {}).items():
        points.append(Point(name, common + list(ov), "marked"))
    return points


def study_overrides(case: Path, overrides: list[str]) -> list[str]:
    """Overrides of one study run: its settings, one frame per coupling step, no ParaView files."""
    from gipsy_cosim.scene import load_scene

    try:
        scene, _ = load_scene(case, overrides + ["output.every=null"])
    except ConfigError:  # a refused setting is a result: its run says why, as gipsy run does
        return overrides + ["output.paraview=false"]
    return overrides + [f"output.every={scene.time.dt!r}", "output.paraview=false"]


def run_one(case: Path, overrides: list[str], out: Path, comm: Any = None, dense: bool = True) -> Path:
    """Run ``case`` with ``overrides`` into ``out`` in this process (collective); the results.h5 path.

    The same path as ``gipsy run`` (:func:`gipsy_cosim.run.build`, then ``run``); ``dense``: with
    a study run's output (:func:`study_overrides`).
    """
    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(case, study_overrides(case, overrides) if dense else overrides)
    assembly = Assembly(scene, case.parent, out)
    for w in assembly.warnings:
        print(f"warning: {w}", file=sys.stderr)
    sim = build(scene, scene_to_yaml(raw), out, case.parent, comm=comm, assembly=assembly)
    try:
        sim.run()
    finally:
        sim.finalize()
    return out / "results.h5"


def point_folder(root: Path, overrides: Sequence[str]) -> Path:
    """The folder of a point: a hash of its overrides (the same point, the same folder)."""
    h = hashlib.sha256("\n".join(overrides).encode()).hexdigest()[:12]
    return root / f"p-{h}"


def _read_done(folder: Path, overrides: list[str]) -> Outcome | None:
    try:
        rec = json.loads((folder / "point.json").read_text())
    except (OSError, ValueError):
        return None
    if rec.get("overrides") != overrides or rec.get("status") not in FINISHED:
        return None
    if rec["status"] == "ok" and not (folder / "run" / "results.h5").is_file():
        return None
    return Outcome(rec["status"], int(rec["code"]), rec.get("message", ""), folder)


_KEEP = ("OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "OMPI_MCA_btl",
         "OMPI_MCA_rmaps_base_oversubscribe", "OMPI_MCA_mpi_yield_when_idle")


def _child_env() -> dict[str, str]:
    """The environment without an MPI job's variables (each point starts a job of its own).

    Open MPI's settings that are not about the job (running as root, transports) are kept.
    """
    return {k: v for k, v in os.environ.items()
            if k in _KEEP or not k.startswith(("OMPI_", "PMIX", "PRTE", "OPAL_", "PMI_"))}


def _run_child(case: Path, overrides: list[str], folder: Path, ranks: int) -> Outcome:
    sets = [a for s in overrides for a in ("--set", s)]
    run = folder / "run"
    cmd = [sys.executable, "-m", "gipsy_cosim.cli", "run", str(case), "--out", str(run), "--quiet",
           *(["--overwrite"] if run.exists() else []), *sets]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), "--oversubscribe", *cmd]
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "run.log", "w") as log:
        proc = subprocess.run(cmd, stdout=log, stderr=subprocess.PIPE, text=True, errors="replace",
                              env=_child_env())
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and not ln.startswith("warning:")]
    message = lines[-1] if (lines and proc.returncode) else ""
    message = re.sub(r"^gipsy run: (error|internal error)[^:]*: ", "", message)
    (folder / "stderr.txt").write_text(proc.stderr)
    return Outcome(STATUS.get(proc.returncode, "failed"), proc.returncode, message, folder)


def _run_inprocess(case: Path, overrides: list[str], folder: Path, comm: Any) -> Outcome:
    from gipsy_cosim.errors import GipsyError

    try:
        run_one(case, overrides, folder / "run", comm=comm, dense=False)
    except GipsyError as exc:
        return Outcome(STATUS.get(exc.exit_code, "failed"), exc.exit_code, str(exc), folder)
    return Outcome("ok", 0, "", folder)


def run_points(
    case: Path,
    points: Sequence[tuple[str, list[str]]],
    root: Path,
    jobs: int | None = None,
    ranks: int = 1,
    comm: Any = None,
    log: Callable[[str], None] | None = None,
    runner: Callable[[Path, list[str], Path], Outcome] | None = None,
) -> dict[str, Outcome]:
    """Run (or resume) each ``(label, overrides)`` point; the outcomes by label.

    ``runner`` replaces the child process (tests); with ``comm`` of more than one rank the points
    run in-process, collectively, one after the other.
    """
    root.mkdir(parents=True, exist_ok=True)
    collective = comm is not None and comm.size > 1
    if runner is None:
        runner = (
            (lambda c, o, f: _run_inprocess(c, o, f, comm)) if collective
            else (lambda c, o, f: _run_child(c, o, f, ranks))
        )
    todo: list[tuple[str, list[str], Path]] = []
    out: dict[str, Outcome] = {}
    same: dict[str, list[str]] = {}  # a label run once for each other label with its overrides
    first: dict[tuple[str, ...], str] = {}
    for label, ov in points:
        if tuple(ov) in first:
            same.setdefault(first[tuple(ov)], []).append(label)
            continue
        first[tuple(ov)] = label
        folder = point_folder(root, ov)
        done = _read_done(folder, ov)
        if done is not None:
            out[label] = done
            if log:
                log(f"{label}: {done.status} (kept from an earlier run of the study)")
        else:
            todo.append((label, ov, folder))

    def one(item: tuple[str, list[str], Path]) -> tuple[str, Outcome]:
        label, ov, folder = item
        res = runner(case, ov, folder)
        rec = {"label": label, "overrides": ov, "status": res.status, "code": res.code,
               "message": res.message}
        if not collective or comm.rank == 0:
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "point.json").write_text(json.dumps(rec, indent=1))
        if log:
            log(f"{label}: {res.status}" + (f" ({res.message[:200]})" if res.message else ""))
        return label, res

    if jobs is None:
        jobs = max(1, (os.cpu_count() or 1) // max(1, ranks))
    if collective or jobs <= 1 or len(todo) <= 1:
        results = [one(t) for t in todo]
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            results = list(pool.map(one, todo))
    out.update(dict(results))
    for label, others in same.items():
        for other in others:
            out[other] = out[label]
    return out
