# SPDX-License-Identifier: GPL-3.0-or-later
"""The tables of ``bench_scaling.py`` again, from its saved runs, with where the time goes and what moves.

    docker/env.sh python3 benchmarks/bench_scaling_report.py /tmp/scaling

Reads ``runs.jsonl`` (and ``plain.jsonl`` when there) from the folder; prints, as medians over the
repeats: the cost table and slopes (``bench_scaling.table``), the DEM stage split by the LIGGGHTS
helper's clocks, the CPU share of each rank, and per rank what is held and sent per coupling step.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scaling import slope, table  # noqa: E402

NODES = {"6k": 6161, "25k": 24321}


def _med(xs: list[float]) -> float:
    return float(statistics.median(xs))


def _groups(runs: list[dict[str, Any]]) -> dict[tuple, list[dict[str, Any]]]:
    out: dict[tuple, list[dict[str, Any]]] = {}
    for f in runs:
        out.setdefault((f["grains"], f["mesh"], f.get("ranks", 1)), []).append(f)
    return dict(sorted(out.items(), key=lambda kv: (kv[0][2], NODES[kv[0][1]], kv[0][0])))


def where(runs: list[dict[str, Any]]) -> str:
    """The DEM stage by part [ms per coupling step] (rank 0's clocks), and each rank's CPU / wall."""
    keys = ["steps", "hook: set nodes + geometry", "hook: edge/corner activity", "hook: rebuild check",
            "hook: load accumulation", "surface_update", "load_read"]
    lines = ["| grains | nodes | ranks | LIGGGHTS own steps | set nodes + geometry | edge/corner activity "
             "| rebuild check | load accumulation | surface update + load read | CPU / wall per rank |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (g, m, r), fs in _groups(runs).items():
        d = {k: _med([f["dem_split_ms"].get(k, 0.0) for f in fs]) for k in keys}
        hooks = sum(d[k] for k in keys if k.startswith("hook"))
        share = [_med([f["ranks_figures"][i]["cpu"] / f["wall"] for f in fs]) for i in range(r)]
        lines.append(
            f"| {g} | {NODES[m]} | {r} | {d['steps'] - hooks:.1f} | {d['hook: set nodes + geometry']:.1f} "
            f"| {d['hook: edge/corner activity']:.1f} | {d['hook: rebuild check']:.2f} "
            f"| {d['hook: load accumulation']:.1f} | {d['surface_update'] + d['load_read']:.2f} "
            f"| {', '.join(f'{s:.2f}' for s in share)} |")
    for r in sorted({k[2] for k in _groups(runs)}):
        sel = [(g, fs) for (g, m, rr), fs in _groups(runs).items() if rr == r and m == "6k"]
        if len(sel) >= 2:  # LIGGGHTS' own steps, scaled by the rank's CPU share: CPU ms per step
            own = [_med([(f["dem_split_ms"]["steps"] - sum(v for k, v in f["dem_split_ms"].items()
                                                           if k.startswith("hook")))
                         * f["ranks_figures"][0]["cpu"] / f["wall"] for f in fs]) for _, fs in sel]
            gs = [g for g, _ in sel]
            lines.append(f"{r} rank(s), 6161 nodes: LIGGGHTS' own steps x CPU share [ms/step] "
                         f"{', '.join(f'{x:.1f}' for x in own)}; slope against grains {slope(gs, own):.2f}")
    return "\n".join(lines)


def moves(runs: list[dict[str, Any]]) -> str:
    """Per rank: peak memory, the interface buffers held, the bytes put into the shell's gathers per step."""
    lines = ["| grains | nodes | ranks | coupling points | peak RSS per rank [MiB] "
             "| interface buffers per rank [MB] | shell gathers per step: calls, MB per rank "
             "| DEM load sum per step [MB] |",
             "|---|---|---|---|---|---|---|---|"]
    for (g, m, r), fs in _groups(runs).items():
        pts = sum(fs[0]["points"].values())
        rss = [_med([f["ranks_figures"][i]["rss_mib"] for f in fs]) for i in range(r)]
        held = sum(fs[0]["buffers_bytes_per_rank"].values()) / 1e6
        calls = fs[0]["shell_collectives_per_step"]
        sent = fs[0]["shell_bytes_per_step_per_rank"] / 1e6
        lines.append(f"| {g} | {NODES[m]} | {r} | {pts} | {', '.join(f'{x:.0f}' for x in rss)} | {held:.2f} "
                     f"| {calls:.0f}, {sent:.2f} | {3 * 8 * pts / 1e6:.2f} |")
    return "\n".join(lines)


def cpu_table(runs: list[dict[str, Any]]) -> str:
    """Wall and CPU time per coupling step (the CPU time is much less inflated by other jobs), and slopes."""
    lines = ["| grains | nodes | ranks | wall [ms/step] | CPU per rank [ms/step] | CPU, all ranks [ms/step] "
             "| CPU share per rank | runs |", "|---|---|---|---|---|---|---|---|"]
    gs = _groups(runs)
    per: dict[tuple, float] = {}
    for (g, m, r), fs in gs.items():
        wall = _med([f["per_step_ms"] for f in fs])
        each = [_med([1e3 * f["ranks_figures"][i]["cpu"] / f["steps"] for f in fs]) for i in range(r)]
        per[(g, m, r)] = sum(each)
        share = [_med([f["ranks_figures"][i]["cpu"] / f["wall"] for f in fs]) for i in range(r)]
        lines.append(f"| {g} | {NODES[m]} | {r} | {wall:.1f} | {', '.join(f'{x:.1f}' for x in each)} "
                     f"| {sum(each):.1f} | {', '.join(f'{x:.2f}' for x in share)} | {len(fs)} |")
    for r in sorted({k[2] for k in gs}):
        g6 = sorted(k[0] for k in gs if k[1] == "6k" and k[2] == r)
        if len(g6) >= 2:
            lines.append(f"{r} rank(s), 6161 nodes: slope of log CPU (all ranks) against log grains "
                         f"{slope(g6, [per[(g, '6k', r)] for g in g6]):.2f}")
        n2 = [m for m in NODES if (2000, m, r) in per]
        if len(n2) >= 2:
            lines.append(f"{r} rank(s), 2000 grains: slope of log CPU (all ranks) against log nodes "
                         f"{slope([NODES[m] for m in n2], [per[(2000, m, r)] for m in n2]):.2f}")
    return "\n".join(lines)


def node_slope(runs: list[dict[str, Any]]) -> str:
    """Slopes of the structure stage and of the DEM's fix hooks against the shell's nodes (2000 grains)."""
    out = []
    gs = _groups(runs)
    for r in sorted({k[2] for k in gs}):
        pair = [(NODES[m], fs) for (g, m, rr), fs in gs.items() if rr == r and g == 2000]
        if len(pair) < 2:
            continue
        n = [p[0] for p in pair]
        st = [_med([f["stages_ms"]["structure"] for f in p[1]]) for p in pair]
        hk = [_med([sum(v for k, v in f["dem_split_ms"].items() if k.startswith("hook")) for f in p[1]])
              for p in pair]
        ex = [_med([f["stages_ms"]["exchange"] for f in p[1]]) for p in pair]
        wall = [_med([f["per_step_ms"] for f in p[1]]) for p in pair]
        out.append(f"{r} rank(s), 2000 grains: slope against nodes of the structure stage "
                   f"{slope(n, st):.2f}, the fix hooks {slope(n, hk):.2f}, the exchange {slope(n, ex):.2f}, "
                   f"the step {slope(n, wall):.2f}")
    return "\n".join(out)


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    a = ap.parse_args()
    runs = [json.loads(x) for x in (a.folder / "runs.jsonl").read_text().splitlines() if x.strip()]
    print(table(runs, False))
    print(node_slope(runs))
    print()
    print(cpu_table(runs))
    print()
    print(where(runs))
    print()
    print(moves(runs))
    plain = a.folder / "plain.jsonl"
    if plain.exists():
        ps = [json.loads(x) for x in plain.read_text().splitlines() if x.strip()]
        ps = [p for p in ps if "loop" in p["plain"]]
        print()
        print(table(ps, True))
        for g in sorted({p["grains"] for p in ps}):
            mine = [p for p in ps if p["grains"] == g]
            cpu = _med([g * p["dem_steps"] / p["plain"]["loop_cpu"] for p in mine])
            print(f"{g} grains: plain LIGGGHTS {cpu:.3g} particle-steps per CPU second (loop CPU, set-up run "
                  f"subtracted), {len(mine)} runs")


if __name__ == "__main__":
    main()
