# SPDX-License-Identifier: GPL-3.0-or-later
"""Fidelity studies: run a case at several settings and compare each with the finest.

A study varies ``--set`` key paths (``gipsy study CASE.yaml --vary time.dt=1e-6,2e-6,4e-6`` or a
``study:`` section of the scene). Each key lists its values **finest first**. The reference run
takes every key at its first value; every other run changes exactly one key to one of its other
values, so that each row shows what that one knob costs in accuracy and saves in time. The case as
written (no study values) is run too, as the ``case`` row.

Errors, against the reference (read from each run's ``results.h5``):

- ``tip``: the largest distance over time between the run's and the reference's displacement of the
  tip node (the node with the largest peak displacement in the reference; in a refined mesh the
  node nearest to it), divided by the reference's peak tip displacement. Histories are compared
  at the reference's frame times (linear interpolation).
- ``peak_force``: the relative difference of the peak contact force magnitude on the structure.
- ``rebound``: the relative difference of the particles' final velocities (norm over all particles).

Every run writes a frame at every coupling step (so that the peak force is seen) and no ParaView
files. The cost is the wall time per stage (root attributes of ``results.h5``); ``compute`` is the
wall time of the time loop without output (setup, i.e. building the engines, is outside the loop).
"""

from __future__ import annotations

import csv
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError, GipsyError

__all__ = ["Setting", "RunData", "parse_vary", "plan", "read_run", "errors", "run_study", "write_report"]

OUTPUTS = ("tip", "peak_force", "rebound")
STAGES = ("setup", "structure", "dem", "exchange", "coupling", "output")


@dataclass
class Setting:
    """One run of a study: its label, the knob it changes (None: reference or case) and overrides."""

    label: str
    overrides: list[str]
    knob: str | None = None
    value: Any = None


@dataclass
class RunData:
    """What a study reads from one run's results.h5."""

    time: np.ndarray
    reference_position: np.ndarray  # (nodes, 3)
    displacement: np.ndarray  # (frames, nodes, 3)
    force: np.ndarray  # (frames,) magnitude of the total contact force [N]
    velocity: np.ndarray | None  # (particles, 3) at the last frame
    timings: dict[str, float] = field(default_factory=dict)


def _split_values(text: str) -> list[str]:
    """Split ``v1,v2,...`` on commas outside brackets (a value may be ``[0,0,0.05]``)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return [v.strip() for v in out if v.strip()]


def parse_vary(items: list[str]) -> dict[str, list[Any]]:
    """Parse ``key.path=v1,v2,...`` arguments (values as YAML by the scene's rules, the finest first)."""
    from gipsy_cosim.scene.reader import read_yaml

    vary: dict[str, list[Any]] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        values = _split_values(text)
        if not sep or not key or not values:
            raise ConfigError(
                f"given {item!r}, expected key.path=v1,v2,... (the finest value first)", "--vary"
            )
        vary[key] = [_number(read_yaml(v, f"--vary {key}")) for v in values]
    return vary


def _number(v: Any) -> Any:
    """YAML 1.1 reads ``1e-6`` (no dot) as a string: take it as the number it is."""
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return v
    return v


def _yaml_value(v: Any) -> str:
    import yaml

    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()


def plan(vary: dict[str, list[Any]], common: list[str] | None = None) -> list[Setting]:
    """The study's runs: the case, the reference (all keys finest), then one knob changed at a time."""
    common = list(common or [])
    ref = [f"{k}={_yaml_value(v[0])}" for k, v in vary.items()]
    runs = [Setting("case", common), Setting("reference", common + ref)]
    for k, values in vary.items():
        for v in values[1:]:
            ov = common + [o for o in ref if not o.startswith(f"{k}=")] + [f"{k}={_yaml_value(v)}"]
            runs.append(Setting(f"{k}={_yaml_value(v)}", ov, k, v))
    return runs


# ---------------------------------------------------------------------------- one run
def _run_overrides(case: Path, overrides: list[str]) -> list[str]:
    """Overrides of one study run: its settings, one frame per coupling step, no ParaView files."""
    from gipsy_cosim.scene import load_scene

    scene, _ = load_scene(case, overrides + ["output.every=null"])
    return overrides + [f"output.every={scene.time.dt!r}", "output.paraview=false"]


def run_one(case: Path, overrides: list[str], out: Path, comm: Any = None, monitor: Any = None) -> Path:
    """Run ``case`` with ``overrides`` into ``out`` (collective); return the results.h5 path."""
    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.run import build
    from gipsy_cosim.scene import load_scene, scene_to_yaml

    scene, raw = load_scene(case, _run_overrides(case, overrides))
    assembly = Assembly(scene, case.parent, out)
    for w in assembly.warnings:
        print(f"warning: {w}", file=sys.stderr)
    sim = build(scene, scene_to_yaml(raw), out, case.parent, comm=comm, assembly=assembly)
    try:
        sim.run()
    finally:
        sim.finalize()
    return out / "results.h5"


def read_run(path: Path, structure: str | None = None) -> RunData:
    """Read the compared outputs and the stage timings of one run."""
    import h5py

    with h5py.File(path, "r") as f:
        t = f["time"][()]
        names = list(f["structures"]) if "structures" in f else []
        if structure is None and names:
            structure = names[0]
        if structure is not None:
            if structure not in names:
                raise ConfigError(f"given {structure!r}, expected one of {names}", "study.structure")
            g = f["structures"][structure]
            x0, u = g["reference_position"][()], g["displacement"][()]
            force = np.linalg.norm(g["contact_force"][()], axis=1)
        else:
            x0, u, force = np.zeros((0, 3)), np.zeros((len(t), 0, 3)), np.zeros(len(t))
        vel = f["particles/velocity"][-1] if "particles/velocity" in f else None
        timings = json.loads(f.attrs["timings"]) if "timings" in f.attrs else {}
    return RunData(t, x0, u, force, vel, timings)


# ---------------------------------------------------------------------------- errors
def _tip_history(run: RunData, tip_x: np.ndarray) -> np.ndarray:
    i = int(np.argmin(np.linalg.norm(run.reference_position - tip_x, axis=1)))
    return run.displacement[:, i, :]


def errors(ref: RunData, run: RunData, outputs: list[str] | tuple[str, ...] = OUTPUTS) -> dict[str, float]:
    """Relative errors of ``run`` against ``ref`` (see the module docstring)."""
    out: dict[str, float] = {}
    if "tip" in outputs and ref.displacement.shape[1] > 0:
        peak = np.linalg.norm(ref.displacement, axis=2).max(axis=0)
        tip_x = ref.reference_position[int(np.argmax(peak))]
        u_ref = _tip_history(ref, tip_x)
        u = _tip_history(run, tip_x)
        u_i = np.stack([np.interp(ref.time, run.time, u[:, k]) for k in range(3)], axis=1)
        scale = float(np.max(np.linalg.norm(u_ref, axis=1)))
        out["tip"] = float(np.max(np.linalg.norm(u_i - u_ref, axis=1))) / scale if scale > 0 else math.nan
    if "peak_force" in outputs:
        f_ref = float(np.max(ref.force))
        out["peak_force"] = abs(float(np.max(run.force)) - f_ref) / f_ref if f_ref > 0 else math.nan
    if "rebound" in outputs and ref.velocity is not None and run.velocity is not None:
        v_ref = float(np.linalg.norm(ref.velocity))
        out["rebound"] = float(np.linalg.norm(run.velocity - ref.velocity)) / v_ref if v_ref > 0 else math.nan
    return out


def compute_cost(timings: dict[str, float]) -> float:
    """Wall time of the time loop without output [s] (``wall`` is the loop's; setup is outside it)."""
    return float(timings.get("wall", math.nan) - timings.get("output", 0.0))


# ---------------------------------------------------------------------------- the study
def run_study(
    case: Path,
    vary: dict[str, list[Any]],
    out_dir: Path,
    common: list[str] | None = None,
    outputs: list[str] | tuple[str, ...] = OUTPUTS,
    structure: str | None = None,
    comm: Any = None,
    log: Any = None,
) -> list[dict[str, Any]]:
    """Run every setting of :func:`plan`; return one row per run (errors, costs, or why it was refused)."""
    if not vary:
        raise ConfigError(
            "given no settings to vary, expected --vary key.path=v1,v2,... or study.vary", "study"
        )
    rows: list[dict[str, Any]] = []
    ref: RunData | None = None
    settings = plan(vary, common)
    for i, s in enumerate(settings):
        out = out_dir / f"run{i:02d}"
        row: dict[str, Any] = {"label": s.label, "knob": s.knob, "value": s.value, "overrides": s.overrides}
        if log is not None:
            log(f"[{i + 1}/{len(settings)}] {s.label}")
        try:
            path = run_one(case, s.overrides, out, comm=comm)
        except GipsyError as exc:  # a refused or diverged setting is a result of the study
            if s.label == "reference":
                raise
            row["status"] = f"refused: {exc}"
            rows.append(row)
            continue
        row["status"] = "ok"
        if comm is None or comm.rank == 0:  # only rank 0 wrote results.h5
            data = read_run(path, structure)
            if s.label == "reference":
                ref = data
            row["timings"] = data.timings
            row["compute"] = compute_cost(data.timings)
            row["wall"] = data.timings.get("wall", math.nan)
            row["_data"] = data
        rows.append(row)
    if ref is not None:
        for row in rows:
            data = row.pop("_data", None)
            if data is not None:
                row["errors"] = errors(ref, data, outputs)
    return rows


def _fmt(v: float) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3g}"


def write_report(
    rows: list[dict[str, Any]], out_dir: Path, outputs: list[str] | tuple[str, ...] = OUTPUTS
) -> list[Path]:
    """Write study.md, study.csv, study.json and study.png into ``out_dir``; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stages = [s for s in STAGES if any(s in r.get("timings", {}) for r in rows)]
    head = [
        "setting",
        *[f"err {o}" for o in outputs],
        "compute [s]",
        *[f"{s} [s]" for s in stages],
        "wall [s]",
    ]
    table = []
    for r in rows:
        if r["status"] != "ok":
            table.append([r["label"], *([""] * (len(head) - 2)), r["status"]])
            continue
        e, t = r.get("errors", {}), r["timings"]
        table.append(
            [r["label"], *[_fmt(e.get(o, math.nan)) for o in outputs], _fmt(r["compute"])]
            + [_fmt(t.get(s, math.nan)) for s in stages]
            + [_fmt(r["wall"])]
        )
    md = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    md += ["| " + " | ".join(c.replace("|", "/") for c in line) + " |" for line in table]
    paths = [out_dir / "study.md", out_dir / "study.csv", out_dir / "study.json", out_dir / "study.png"]
    paths[0].write_text("\n".join(md) + "\n")
    with paths[1].open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        w.writerows(table)
    paths[2].write_text(json.dumps(rows, indent=1, default=str))
    _plot(rows, paths[3], outputs)
    return paths


def _plot(rows: list[dict[str, Any]], path: Path, outputs: list[str] | tuple[str, ...]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5.5))
    markers = dict(zip(OUTPUTS, ("o", "s", "^"), strict=True))
    floor = 1e-7  # errors below this (the reference itself) are drawn at the floor
    for o in outputs:
        pts = [
            (r["compute"], max(r["errors"].get(o, math.nan), floor), r["label"])
            for r in rows
            if r.get("errors")
        ]
        pts = [p for p in pts if not math.isnan(p[1])]
        if not pts:
            continue
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], marker=markers[o], label=o)
        if o == outputs[0]:
            for x, y, lab in pts:
                ax.annotate(lab, (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("compute: wall time of the time loop without output [s]")
    ax.set_ylabel("relative error against the reference")
    ax.set_title("error against cost (reference drawn at 1e-7)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main_study(case: str, vary_args: list[str], sets: list[str], out: str | None) -> int:
    """The ``gipsy study`` command (collective): plan from the scene's study section and ``--vary``."""
    from mpi4py import MPI

    from gipsy_cosim.scene import load_scene

    comm = MPI.COMM_WORLD
    path = Path(case)
    scene, _ = load_scene(path, sets)
    st = scene.study
    vary = dict(st.vary) if st is not None else {}
    vary.update(parse_vary(vary_args))
    common = (list(st.set) if st is not None else []) + list(sets)
    outputs = tuple(st.outputs) if st is not None else OUTPUTS
    out_dir = Path(out) if out else path.parent / scene.output.dir / "study"
    rank0 = comm.rank == 0
    rows = run_study(
        path,
        vary,
        out_dir,
        common,
        outputs,
        st.structure if st else None,
        comm=comm,
        log=(lambda m: print(m, file=sys.stderr)) if rank0 else None,
    )
    if rank0:
        paths = write_report(rows, out_dir, outputs)
        print(paths[0].read_text())
        for p in paths:
            print(p)
    return 0
