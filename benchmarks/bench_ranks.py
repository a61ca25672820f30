# SPDX-License-Identifier: GPL-3.0-or-later
"""When two ranks pay: wall time per coupling step, 1 rank against 2, busy-polling against yielding.

Each variant is a ``gipsy run`` of a short window of a case in its own process:

- ``serial``;
- ``2 ranks, busy poll``: ``mpirun -n 2`` with Open MPI's default wait (``OMPI_MCA_mpi_yield_when_idle=0``,
  ``OMP_NUM_THREADS`` unset), as before ``gipsy_cosim/mpi_defaults.py``;
- ``2 ranks, yield``: ``mpirun -n 2`` with gipsy's defaults (yield when idle, one OpenMP thread per rank).

Cases: 6.1 (``cases/rod_impact``, 500 steps), reduced 6.2 (``case_reduced.yaml``, 120 steps), paper
6.2 (``case.yaml``, nonlinear shell, 30 steps; the grains still in the air). Per step = (wall - set-up -
output) / steps, from the run's own timers. Variants are interleaved over the repeats; the table gives
medians and the load average before and after each run (the machine is shared).

    docker/env.sh python3 benchmarks/bench_ranks.py [--repeat 3] [--cases 6.1 6.2r 6.2p] [--json F]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "6.1": (ROOT / "cases" / "rod_impact" / "case.yaml", 1.0e-3, 2.0e-6),
    "6.2r": (ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml", 1.2e-2, 1.0e-4),
    "6.2p": (ROOT / "cases" / "grains_on_shell" / "case.yaml", 3.0e-3, 1.0e-4),
}
VARIANTS = {"serial": (1, {}), "2 ranks, busy poll": (2, {"OMPI_MCA_mpi_yield_when_idle": "0"}),
            "2 ranks, yield": (2, {})}
_STAGE = re.compile(r"^(setup|structure|dem|exchange|output|coupling|wall)\s+([0-9.]+)", re.M)


def run(case: Path, end: float, out: Path, ranks: int, extra: dict[str, str]) -> dict[str, float]:
    """One ``gipsy run`` of the window; its stage seconds, load before/after."""
    cmd = [sys.executable, "-m", "gipsy_cosim.cli", "run", str(case), "--out", str(out), "--overwrite",
           "--quiet", "--set", f"time.end={end}", "--set", f"output.every={end}"]
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("OMPI_COMM_WORLD", "PMIX", "PMI_")) and k not in ("OMP_NUM_THREADS",
                                                                            "OMPI_MCA_mpi_yield_when_idle")}
    env.update(extra)
    if ranks > 1:
        cmd = ["mpirun", "--oversubscribe", "-n", str(ranks), *cmd]
    l0 = os.getloadavg()[0]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd)}: {done.stderr[-2000:]}")
    fig = {k: float(v) for k, v in _STAGE.findall(done.stdout + done.stderr)}
    fig["load_before"], fig["load_after"] = l0, os.getloadavg()[0]
    return fig


def main() -> None:
    """Run the variants interleaved; print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--json", type=Path)
    ap.add_argument("--end", type=float, help="time.end of every case (default: each case's window)")
    a = ap.parse_args()
    res: dict[tuple[str, str], list[dict[str, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(a.repeat):
            for case in a.cases:
                path, end, dt = CASES[case]
                end = a.end or end
                for label, (ranks, extra) in VARIANTS.items():
                    f = run(path, end, Path(tmp) / f"{case}_{ranks}", ranks, extra)
                    steps = round(end / dt)
                    f["per_step_ms"] = 1e3 * (f["wall"] - f.get("setup", 0.0) - f.get("output", 0.0)) / steps
                    f["utc"] = time.strftime("%H:%M:%S", time.gmtime())
                    res.setdefault((case, label), []).append(f)
                    print(f"{rep} {case:5} {label:20} {f['per_step_ms']:9.2f} ms/step  load "
                          f"{f['load_before']:.1f}-{f['load_after']:.1f}  {f['utc']}", flush=True)
    print("| case | variant | ms/step (median) | runs | / serial | load |")
    print("|---|---|---|---|---|---|")
    for case in a.cases:
        base = statistics.median(x["per_step_ms"] for x in res[(case, "serial")])
        for label in VARIANTS:
            fs = res[(case, label)]
            m = statistics.median(x["per_step_ms"] for x in fs)
            ld = f"{min(x['load_before'] for x in fs):.1f}-{max(x['load_after'] for x in fs):.1f}"
            each = ", ".join(f"{x['per_step_ms']:.1f}" for x in fs)
            print(f"| {case} | {label} | {m:.2f} | {each} | {m / base:.2f} | {ld} |")
    if a.json:
        a.json.write_text(json.dumps({f"{k[0]}|{k[1]}": v for k, v in res.items()}, indent=1))


if __name__ == "__main__":
    main()
