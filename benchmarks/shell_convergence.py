# SPDX-License-Identifier: GPL-3.0-or-later
"""Convergence table of the linear shell benchmarks (the MacNeal-Harder / Belytschko obstacle course).

The pinched cylinder with rigid end diaphragms (1.8248e-5 under the load), the Scordelis-Lo roof
(0.3024 at the midpoint of the free edge) and the pinched hemisphere with an 18 degree hole (0.094
at the load points), on N x N quarter (eighth) meshes of 2 N^2 six-node triangles, regular and
distorted (Lee & Bathe: edges divided 1 : 2 : ... : N), with the small-displacement (linear) model.
Prints a Markdown table (mesh, result, reference, error) per locking treatment and bubble setting.

    docker/env.sh python3 benchmarks/shell_convergence.py [--n 4 8 16] [--locking psri reduced]
        [--bubble default on off]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.shell._cases import OBSTACLE_COURSE, obstacle_course  # noqa: E402


def main() -> None:
    """Solve every benchmark on every mesh and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[8, 16], help="cells per side of the quarter")
    ap.add_argument("--locking", nargs="+", default=["psri"], help="locking treatments to compare")
    ap.add_argument("--bubble", nargs="+", default=["default"], help="default (the case's), on or off")
    ap.add_argument("--cases", nargs="+", default=list(OBSTACLE_COURSE), help="benchmarks to run")
    args = ap.parse_args()
    for locking in args.locking:
        for bubble in args.bubble:
            options: dict = {"locking": locking}
            if bubble != "default":
                options["bubble"] = bubble == "on"
            print(f"\n### locking: {locking}, bubble: {bubble}\n")
            print("| benchmark | mesh | N | result | reference | error | ratio e(N/2)/e(N) |")
            print("|---|---|---|---|---|---|---|")
            for case in args.cases:
                ref = OBSTACLE_COURSE[case]
                for distorted in (False, True):
                    prev = None
                    for n in args.n:
                        t0 = time.perf_counter()
                        value = obstacle_course(case, n, distorted, **options)
                        err = value / ref - 1
                        ratio = "" if prev is None else f"{abs(prev / err):.2f}" if err else "inf"
                        prev = err
                        mesh = "distorted" if distorted else "regular"
                        print(
                            f"| {case} | {mesh} | {n} | {value:.5g} | {ref:.5g} | {100 * err:+.2f} % "
                            f"| {ratio} |",
                            flush=True,
                        )
                        print(f"  ({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
