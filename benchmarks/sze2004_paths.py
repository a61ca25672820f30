# SPDX-License-Identifier: GPL-3.0-or-later
"""Mesh tables of the Sze, Liu & Lo (2004) nonlinear shell paths (hinged roof, pinched semi-cylinder).

Runs benchmarks/sze2004/*.yaml (the scenes of tests/shell/test_shell_sze2004.py) on the given
meshes and element options and prints Markdown tables: the characteristic points of each path
(limit loads, turning points, the deflection at P_max) against the reference tables, and the
largest deviation of the path from the tabulated points.

    docker/env.sh python3 benchmarks/sze2004_paths.py roof12 --n 4 8 16
    docker/env.sh python3 benchmarks/sze2004_paths.py roof6 --n 12 24
    docker/env.sh python3 benchmarks/sze2004_paths.py semi --n 10 20 [--dt 0.05]
    (options: --bubble on off, --locking psri reduced full)
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.shell import _sze2004 as ref  # noqa: E402


def _row(case: str, n: int, what: str, value: float, reference: float, err: float, unit: str = "%") -> str:
    return f"| {case} | {n} x {n} | {what} | {value:.5g} | {reference:.5g} | {err:+.2f} {unit} |"


def roof12(n: int, options: dict, secs: list[float]) -> list[str]:
    """The 12.7 roof: limit loads relative, the path's loads as a fraction of the limit load."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        w, p = ref.roof_path(Path(d), {"structures.roof.geometry.divisions": [n, n], **options})
    secs.append(time.perf_counter() - t0)
    tab = ref.ROOF_12_7
    e = ref.load_errors(w, p, tab, tab[:, 0].max())
    (top, bottom), (rt, rb) = ref.roof_limits(w, p), ref.roof_limits(tab[:, 1], tab[:, 0])
    c = "roof t 12.7"
    return [_row(c, n, "upper limit P/P_max", top, rt, 100 * (top / rt - 1)),
            _row(c, n, "lower limit P/P_max", bottom, rb, 100 * (bottom / rb - 1)),
            _row(c, n, f"largest load error at the {len(e)} W of Table 9a", float(e[np.argmax(abs(e))]), 0.0,
                 100 * float(e[np.argmax(abs(e))]), "% of the limit load")]


def roof6(n: int, options: dict, secs: list[float]) -> list[str]:
    """The 6.35 roof (snap-back): the turning points, the path's distance from the table."""
    t0 = time.perf_counter()
    over = {**ref.THIN_ROOF, "structures.roof.geometry.divisions": [n, n], **options}
    with tempfile.TemporaryDirectory() as d:
        w, p = ref.roof_path(Path(d), over, stop_w=38.5)
    secs.append(time.perf_counter() - t0)
    tab = ref.ROOF_6_35
    got, want = ref.roof_thin_points(w, p), ref.roof_thin_points(tab[:, 1], tab[:, 0])
    dist = ref.path_distances(w, p, tab, tab[:, 1].max(), want["upper limit P/P_max"])
    c = "roof t 6.35"
    rows = [_row(c, n, k, got[k], want[k], 100 * (got[k] / want[k] - 1)) for k in want]
    rows.append(_row(c, n, f"largest distance of the {len(tab)} points of Table 9d", float(dist.max()), 0.0,
                     100 * float(dist.max()), "% (W of 38.45, P of the upper limit)"))
    return rows


def semi(n: int, options: dict, secs: list[float], dt: float) -> list[str]:
    """The pinched semi-cylinder: W at P_max and the largest W error at the tabulated loads."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        over = {"structures.semi.geometry.divisions": [n, n], "time.dt": dt, **options}
        p, w = ref.semi_path(Path(d), over)
    secs.append(time.perf_counter() - t0)
    tab = ref.SEMI_PATH
    e = ref.stepped_errors(p, w, tab)
    k = int(np.argmax(np.abs(e)))
    c = "semi-cylinder"
    hit = np.isin(np.round(tab[:, 0], 9), np.round(p, 9))
    each = ", ".join(f"{q:g}: {100 * x:+.2f}" for q, x in zip(tab[hit, 0], e, strict=True))
    return [_row(c, n, "W at P_max", float(w[-1]), float(tab[-1, 1]), 100 * (w[-1] / tab[-1, 1] - 1)),
            _row(c, n, f"largest W error at the {len(e)} tabulated loads stepped on", float(e[k]), 0.0,
                 100 * float(e[k])),
            f"| {c} | {n} x {n} | W / W_ref - 1 [%] at P / P_max = | {each} | | |"]


def main() -> None:
    """Run the chosen benchmark on each mesh and option and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=["roof12", "roof6", "semi"])
    ap.add_argument("--n", type=int, nargs="+", default=[8], help="squares per side (two triangles each)")
    ap.add_argument("--bubble", nargs="+", default=["on"], choices=["on", "off"])
    ap.add_argument("--locking", nargs="+", default=["psri"], choices=["psri", "reduced", "full"])
    ap.add_argument("--dt", type=float, default=0.05, help="semi-cylinder: the load step (of P_max)")
    args = ap.parse_args()
    name = {"roof12": "roof", "roof6": "roof", "semi": "semi"}[args.case]
    for locking in args.locking:
        for bubble in args.bubble:
            options = {f"structures.{name}.locking": locking, f"structures.{name}.bubble": bubble == "on"}
            print(f"\n### {args.case}, locking: {locking}, bubble: {bubble}\n")
            print("| benchmark | mesh | quantity | result | reference | error |")
            print("|---|---|---|---|---|---|")
            for n in args.n:
                secs: list[float] = []
                if args.case == "semi":
                    rows = semi(n, options, secs, args.dt)
                else:
                    rows = (roof12 if args.case == "roof12" else roof6)(n, options, secs)
                print("\n".join(rows), flush=True)
                print(f"  ({secs[0]:.0f} s)", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
