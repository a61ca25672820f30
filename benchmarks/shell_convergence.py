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

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gipsy_dolfinx.shell_structure import ShellStructure  # noqa: E402
from tests.shell import _cases  # noqa: E402

REFERENCES = {"pinched cylinder": 1.8248e-5, "Scordelis-Lo": 0.3024, "pinched hemisphere": 0.094}


def solve(case: str, n: int, distorted: bool, **options) -> float:
    """The benchmark's measured displacement on an n x n mesh (linear model, one solve)."""
    if case == "pinched cylinder":
        spec = _cases.pinched_cylinder(n, distorted, **options)
    elif case == "Scordelis-Lo":
        spec = _cases.scordelis_lo(n, "linear", distorted, **options)
    else:
        spec = _cases.hemisphere(n, 1.0, "linear", distorted, **options)
    s = ShellStructure(spec)
    s.initialize()
    s.advance(1.0)
    u = s.node_values()
    pts = s.coupling.reference_points
    if case == "pinched cylinder":
        value = -u[_cases.node_at(pts, _cases.PINCHED_CYLINDER_POINT), 2]
    elif case == "Scordelis-Lo":
        value = -u[_cases.node_at(pts, _cases.SCORDELIS_LO_POINT), 2]
    else:
        value = u[s.model.surface.groups["A"][0], 0]
    s.finalize()
    return float(value)


def main() -> None:
    """Solve every benchmark on every mesh and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[8, 16], help="cells per side of the quarter")
    ap.add_argument("--locking", nargs="+", default=["psri"], help="locking treatments to compare")
    ap.add_argument(
        "--bubble", nargs="+", default=["default"], help="default (the case's), on or off"
    )
    ap.add_argument("--cases", nargs="+", default=list(REFERENCES), help="benchmarks to run")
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
                ref = REFERENCES[case]
                for distorted in (False, True):
                    prev = None
                    for n in args.n:
                        t0 = time.perf_counter()
                        value = solve(case, n, distorted, **options)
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
