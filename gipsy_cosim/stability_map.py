# SPDX-License-Identifier: GPL-3.0-or-later
"""The stability map of a scene: where over two controls it runs, is refused, stops, or is wrong.

``gipsy study CASE.yaml --vary X=... --vary Y=... --map X Y`` runs every combination of the two
controls' values (the other knobs at their first value) and classes each point:

- ``stable``: it finished, and every measure is within ``study.wrong_above`` (default 0.1) of the
  reference (every knob at its first value);
- ``refused``: validation refused it (exit 2); the limit that refused it is kept (for a time step,
  ``dt <= LIMIT`` of the time-step check) and drawn as a line;
- ``stopped``: validation accepted it and the run monitor stopped it (exit 4, with its diagnosis);
  each such point is a **finding**: validation should have refused it, or the scheme should have
  held. They are listed in ``map.md``;
- ``wrong``: it finished with an error above ``wrong_above`` (or not finite);
- ``failed``: anything else (an engine error), with its message.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.measures import Measure
from gipsy_cosim.sweep import Point, yaml_value

__all__ = ["CLASSES", "classify", "map_points", "main_map", "main_map_cli", "limit_of"]

CLASSES = ("stable", "refused", "stopped", "wrong", "failed")
_LIMIT = re.compile(r"use dt <= ([0-9.eE+-]+) s")
_GIVEN = re.compile(r"\bdt = ([0-9.eE+-]+) s")


def classify(status: str, errors: dict[str, float] | None, wrong_above: float) -> str:
    """The class of one point (see the module docstring)."""
    if status == "refused":
        return "refused"
    if status == "stopped":
        return "stopped"
    if status != "ok":
        return "failed"
    vals = list((errors or {}).values())
    if not vals or any(not math.isfinite(e) or e > wrong_above for e in vals):
        return "wrong"
    return "stable"


def limit_of(message: str, axis_dt: float | None = None) -> float | None:
    """The time-step limit a refusal names (``use dt <= X s``), if it names one.

    The limit is the DEM step's; with ``axis_dt`` (the ``time.dt`` of the refused point) it is
    scaled to the axis by the ratio of ``axis_dt`` to the DEM step the message gives
    (``dt = Y s``), which differ by ``coupling.substeps``.
    """
    m = _LIMIT.search(message)
    if not m:
        return None
    limit = float(m.group(1))
    given = _GIVEN.search(message)
    if axis_dt is not None and given and float(given.group(1)) > 0:
        limit *= axis_dt / float(given.group(1))
    return limit


def map_points(vary: dict[str, list[Any]], axes: list[str], common: list[str]) -> list[Point]:
    """The reference and the X x Y grid (the other knobs at their first value)."""
    x, y = axes
    ref = {k: v[0] for k, v in vary.items()}
    points = [Point("reference", common + [f"{k}={yaml_value(v)}" for k, v in ref.items()], "reference",
                    dict(ref))]
    for vy in vary[y]:
        for vx in vary[x]:
            values = {**ref, x: vx, y: vy}
            ov = common + [f"{k}={yaml_value(v)}" for k, v in values.items()]
            points.append(Point(f"{x}={yaml_value(vx)}, {y}={yaml_value(vy)}", ov, "point", values))
    return points


def _axis(values: list[Any]) -> tuple[np.ndarray, list[str], bool]:
    """Plot positions of an axis' values, their labels, and whether the axis is logarithmic."""
    labels = [yaml_value(v) for v in values]
    try:
        num = np.array([float(v) for v in values])
    except (TypeError, ValueError):
        return np.arange(len(values), dtype=float), labels, False
    if (num > 0).all() and num.max() / num.min() > 20:
        return num, labels, True
    return num, labels, False


def _edges(pos: np.ndarray, log: bool) -> tuple[np.ndarray, np.ndarray]:
    """The rank of each position along its axis, and the cell edges in sorted order.

    Edges are the midpoints between neighbours (geometric on a log axis), the ends mirrored, so
    that the cell of rank k spans ``edges[k]`` to ``edges[k + 1]``.
    """
    order = np.argsort(pos)
    rank = np.empty(len(pos), int)
    rank[order] = np.arange(len(pos))
    p = np.log(pos[order]) if log else pos[order].astype(float)
    if len(p) == 1:
        edges = np.array([p[0] - 0.5, p[0] + 0.5])
    else:
        inner = 0.5 * (p[1:] + p[:-1])
        edges = np.concatenate([[2 * p[0] - inner[0]], inner, [2 * p[-1] - inner[-1]]])
    return rank, (np.exp(edges) if log else edges)


def _plot(rows: list[dict[str, Any]], vary: dict[str, list[Any]], axes: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, y = axes
    px, lx, logx = _axis(vary[x])
    py, ly, logy = _axis(vary[y])
    style = {"stable": ("o", "tab:green"), "refused": ("s", "0.6"), "stopped": ("X", "tab:red"),
             "wrong": ("^", "tab:orange"), "failed": ("v", "k")}
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for cls in CLASSES:
        sel = [r for r in rows if r["class"] == cls]
        if sel:
            ax.scatter([px[r["ix"]] for r in sel], [py[r["iy"]] for r in sel], marker=style[cls][0],
                       c=style[cls][1], s=70, label=f"{cls} ({len(sel)})", zorder=3)
    # validation limits: a named dt limit where there is one, else the boundary between accepted
    # and refused neighbouring cells (in either direction)
    lim = [(py[r["iy"]], r["limit"]) for r in rows if r.get("limit") is not None]
    if lim and x == "time.dt":
        lim.sort()
        # a marker too, so that a single refused point still shows its limit
        ax.plot([v for _, v in lim], [u for u, _ in lim], "k--", marker="|", ms=14, mew=1.5, lw=1.2,
                label="validation: dt limit")
    else:
        (rx, ex), (ry, ey) = _edges(px, logx), _edges(py, logy)
        refused = {(rx[r["ix"]], ry[r["iy"]]): r["class"] == "refused" for r in rows}
        segs = []
        for (kx, ky), ref in refused.items():
            if (kx + 1, ky) in refused and refused[(kx + 1, ky)] != ref:
                segs.append(([ex[kx + 1]] * 2, [ey[ky], ey[ky + 1]]))
            if (kx, ky + 1) in refused and refused[(kx, ky + 1)] != ref:
                segs.append(([ex[kx], ex[kx + 1]], [ey[ky + 1]] * 2))
        for k, (sx, sy) in enumerate(segs):
            ax.plot(sx, sy, "k--", lw=1.2, label="validation limit" if k == 0 else None)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    if not logx:
        ax.set_xticks(px, lx, rotation=30, fontsize=7)
    if not logy:
        ax.set_yticks(py, ly, fontsize=7)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title("stability map")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_map(rows: list[dict[str, Any]], vary: dict[str, list[Any]], axes: list[str], out_dir: Path,
              wrong_above: float) -> list[Path]:
    """map.md (the grid of classes, the findings), map.json and map.png; their paths."""
    x, y = axes
    out_dir.mkdir(parents=True, exist_ok=True)
    grid = {(r["ix"], r["iy"]): r for r in rows}
    short = {c: c for c in CLASSES} | {"stopped": "STOPPED"}
    md = [f"Stability map over `{x}` (columns) and `{y}` (rows); `wrong`: an error above {wrong_above:g}.",
          "",
          "| " + y + " \\ " + x + " | " + " | ".join(yaml_value(v) for v in vary[x]) + " |",
          "|" + "---|" * (len(vary[x]) + 1)]
    for iy, vy in enumerate(vary[y]):
        cells = []
        for ix in range(len(vary[x])):
            r = grid[(ix, iy)]
            err = max(r["errors"].values()) if r.get("errors") else None
            shown = err is not None and math.isfinite(err)
            cells.append(short[r["class"]] + (f" {err:.2g}" if shown else ""))
        md.append(f"| {yaml_value(vy)} | " + " | ".join(cells) + " |")
    findings = [r for r in rows if r["class"] == "stopped"]
    md += ["", f"Findings (validation accepted, the run monitor stopped): {len(findings)}"]
    md += [f"- {r['label']}: {r['message'][:400]}" for r in findings]
    refused = [r for r in rows if r["class"] == "refused"]
    if refused:
        md += ["", "Refused by validation (the first line of each reason):"]
        md += [f"- {r['label']}: {r['message'][:300]}" for r in refused]
    paths = [out_dir / "map.md", out_dir / "map.json", out_dir / "map.png"]
    paths[0].write_text("\n".join(md) + "\n")
    paths[1].write_text(json.dumps(rows, indent=1, default=str))
    _plot(rows, vary, axes, paths[2])
    return paths


def main_map_cli(case: str, vary_args: list[str], sets: list[str], out: str | None, axes: list[str],
                 jobs: int | None, ranks: int) -> int:
    """``gipsy study CASE --map X Y``: the map of the scene's study section and ``--vary``."""
    import sys

    from mpi4py import MPI

    from gipsy_cosim.study import study_inputs

    a = study_inputs(case, vary_args, sets, out)
    comm = MPI.COMM_WORLD
    log = (lambda m: print(m, file=sys.stderr)) if comm.rank == 0 else None
    wrong = a["study"].wrong_above if a["study"] is not None else 0.1
    return main_map(a["case"], a["vary"], axes, a["common"], a["measures"], a["out_dir"], wrong, jobs, ranks,
                    comm, log)


def main_map(case: Path, vary: dict[str, list[Any]], axes: list[str], common: list[str],
             measures: list[Measure], out_dir: Path, wrong_above: float, jobs: int | None, ranks: int,
             comm: Any, log: Any, runner: Any = None) -> int:
    """Run and write the map (``gipsy study --map X Y``)."""
    from gipsy_cosim.study import evaluate, study_overrides
    from gipsy_cosim.sweep import run_points

    if len(axes) != 2 or any(a not in vary for a in axes) or axes[0] == axes[1]:
        raise ConfigError(f"given {axes}, expected two different keys of --vary or study.vary "
                          f"({', '.join(vary) or 'none given'})", "--map")
    points = map_points(vary, axes, common)
    plan = [(p.label, study_overrides(case, p.overrides)) for p in points]
    outcomes = run_points(case, plan, out_dir, jobs=jobs, ranks=ranks, comm=comm, log=log, runner=runner)
    if comm is not None and comm.rank != 0:
        return 0
    rows = evaluate(points, outcomes, measures, vary)
    x, y = axes
    for r in rows:
        if r["kind"] == "reference":
            continue
        r["ix"], r["iy"] = vary[x].index(r["values"][x]), vary[y].index(r["values"][y])
        r["class"] = classify(r["status"], r.get("errors"), wrong_above)
        axis_dt = float(r["values"][x]) if x == "time.dt" else None
        r["limit"] = limit_of(r["message"], axis_dt) if r["class"] == "refused" else None
    grid = [r for r in rows if r["kind"] != "reference"]
    paths = write_map(grid, vary, axes, out_dir, wrong_above)
    if log:
        print(paths[0].read_text())
        for p in paths:
            print(p)
    return 0
