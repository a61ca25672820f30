# SPDX-License-Identifier: GPL-3.0-or-later
"""What ``structures[i].partition`` costs under MPI, beside the serial run on the same work.

A structure distributed over 2 ranks against the same structure replicated on every rank.

    docker/env.sh python3 benchmarks/bench_partition.py [--case rod|chute] [--end T] [--repeat 3]

``rod``: paper case 6.1 (cases/rod_impact, a 10-element rod, 1 ball); ``chute``: the reduced case
6.2 (cases/grains_on_shell/case_reduced.yaml, a 273-node shell, 2000 grains). Each variant is a
``gipsy run`` in its own process (``mpirun -n 2`` for the MPI ones), repeated; prints the medians
of the wall and of the structure, DEM and exchange stages as the run reports them, the ratios to
the serial run, the machine's load average before and after, and whether the replicated
results.h5 equals the serial one dataset by dataset (it should, bit for bit, when the DEM's sums do
not depend on the rank count). No threshold: the figures are the result.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "rod": (ROOT / "cases" / "rod_impact" / "case.yaml", "rod", 5e-4),
    "chute": (ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml", "chute", 1.2e-2),
}
_STAGE = re.compile(r"^(structure|dem|exchange|wall)\s+([0-9.]+)", re.M)


def run(case: Path, name: str, end: float, out: Path, ranks: int, partition: str) -> dict[str, float]:
    """One ``gipsy run``; its stage seconds."""
    cmd = [sys.executable, "-m", "gipsy_cosim.cli", "run", str(case), "--out", str(out), "--overwrite",
           "--quiet", "--set", f"time.end={end}", "--set", f"structures.{name}.partition={partition}"]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_COMM_WORLD", "PMIX", "PMI_"))}
    if ranks > 1:
        cmd = ["mpirun", "--oversubscribe", "-n", str(ranks), *cmd]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    return {k: float(v) for k, v in _STAGE.findall(done.stdout + done.stderr)}


def same(a: Path, b: Path) -> tuple[int, int]:
    """(datasets compared, datasets that differ in any bit) between two results.h5."""
    def read(p: Path) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        with h5py.File(p / "results.h5", "r") as f:
            f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
        return out

    da, db = read(a), read(b)
    common = sorted(set(da) & set(db))
    return len(common), sum(np.asarray(da[k]).tobytes() != np.asarray(db[k]).tobytes() for k in common)


def main() -> None:
    """Run the variants interleaved and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=sorted(CASES), default="rod")
    ap.add_argument("--end", type=float, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    case, name, end = CASES[a.case]
    end = a.end or end
    variants = [("serial", 1, "auto"), ("2 ranks, distributed", 2, "distributed"),
                ("2 ranks, replicated", 2, "replicated")]
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        res: dict[str, list[dict[str, float]]] = {v[0]: [] for v in variants}
        for _ in range(a.repeat):  # interleaved, so that a change of load hits every variant alike
            for label, ranks, part in variants:
                res[label].append(run(case, name, end, Path(tmp) / label.replace(" ", "_"), ranks, part))
        n, diff = same(Path(tmp) / "serial", Path(tmp) / "2_ranks,_replicated")
    load1 = os.getloadavg()[0]
    med = {lab: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for lab, rs in res.items()}
    base = med["serial"]["wall"]
    print(f"{a.case}: time.end = {end:g} s, medians of {a.repeat}; load average {load0:.1f} -> {load1:.1f} "
          f"on {os.cpu_count()} cores")
    print(f"{'variant':<24}{'wall [s]':>10}{'/ serial':>10}{'structure':>11}{'dem':>9}{'exchange':>10}")
    for lab, m in med.items():
        print(f"{lab:<24}{m['wall']:>10.2f}{m['wall'] / base:>10.2f}{m['structure']:>11.2f}{m['dem']:>9.2f}"
              f"{m['exchange']:>10.2f}")
    print(f"replicated vs serial results.h5: {n} datasets, {diff} differ")


if __name__ == "__main__":
    main()
