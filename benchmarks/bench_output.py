# SPDX-License-Identifier: GPL-3.0-or-later
"""The output stage of paper case 6.1: VTKHDF series against the per-frame VTU files, and the quiet log.

Variants, run in turn in one process (interleaved, ``--repeat`` times each; medians reported):

- ``vtkhdf``: the default output, one ``.vtkhdf`` per series, quiet ``log.liggghts``;
- ``vtu``: ``output.paraview: vtu``, the older ASCII VTU file per frame and series and a ``.pvd``
  (the baseline of the output stage);
- ``vtkhdf, loud log``: the default, with LIGGGHTS' log kept open for every run (the baseline of
  the log: a banner per coupling step), to show that the quiet log does not cost stepping time.

    docker/env.sh python3 benchmarks/bench_output.py [--end 0.01] [--repeat 3]

Prints per variant the files in the output folder, the bytes of ``paraview/``, the output stage
[s] (results.h5 and ParaView, frames every 10 steps), the DEM stage [s] and ``log.liggghts``'s lines;
then the two ParaView writers alone on the first run's frames, interleaved frame by frame (robust to
the load of a shared machine, which moves whole-run timings by tens of percent), and the same for
results.h5's writer: whole-chunk appends (gipsy_cosim.h5column) against the hyperslab appends
before them. The "loud log" variant runs every coupled advance through LIGGGHTS' ``run`` command
with the log open (no quiet runs).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

import gipsy_cosim as gc
from gipsy_liggghts.engine import LiggghtsEngine

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
VARIANTS = ("vtkhdf", "vtu", "vtkhdf, loud log")


def run(variant: str, end: float, out: Path) -> dict[str, float]:
    """One run of case 6.1 to ``end``; its figures."""
    quiet = LiggghtsEngine._log_run
    if variant.endswith("loud log"):
        LiggghtsEngine._log_run = lambda self, lmp, n, quiet=False: False  # type: ignore[method-assign]
    try:
        fmt = variant.split(",")[0]
        with gc.simulate(CASE, {"time.end": end, "output.paraview": fmt}, out_dir=out) as sim:
            secs = sim.run()
            rot_old, rot_new = replay_rotations(sim)
    finally:
        LiggghtsEngine._log_run = quiet  # type: ignore[method-assign]
    files = [p for p in out.rglob("*") if p.is_file()]
    pv = [p for p in files if "paraview" in p.parts]
    return {
        "files": len(files),
        "paraview files": len(pv),
        "paraview bytes": sum(p.stat().st_size for p in pv),
        "output [s]": secs["output"],
        "dem [s]": secs["dem"],
        "wall [s]": secs["wall"],
        "log lines": len((out / "log.liggghts").read_text().splitlines()),
        "rotations_at [ms]": 1e3 * rot_old,
        "output rotations [ms]": 1e3 * rot_new,
    }


def replay_rotations(sim) -> tuple[float, float]:
    """Seconds of the rod's rotations at its contact points at the end of a run, old against new.

    rotations_at (exp(psi) Q_nodes, then interpolated) and gipsy_dolfinx.beam_output's (Q_nodes as
    it is after a finished step), interleaved 300 times each. Returns (rotations_at, output) medians [s].
    """
    import time

    from gipsy_dolfinx.beam_output import output_rotations

    m = sim.structures[0]._ensure()
    pts = m.contact
    if output_rotations(m, pts).tobytes() != m.rotations_at(pts).tobytes():
        raise SystemExit("replay: the output rotations differ from rotations_at")
    old, new = [], []
    pair = ((lambda: m.rotations_at(pts), old), (lambda: output_rotations(m, pts), new))
    for n in range(300):
        for fn, acc in pair[:: 1 - 2 * (n % 2)]:
            t0 = time.perf_counter()
            fn()
            acc.append(time.perf_counter() - t0)
    return statistics.median(old), statistics.median(new)


def replay(out: Path, tmp: Path) -> tuple[float, float]:
    """Seconds per frame of the two ParaView writers alone on a run's frames, interleaved frame by frame.

    The frames of ``out/results.h5`` (case 6.1: one particle, a rod of 21 nodes) go through the VTU
    writer (a particle file and a rod file per frame, each added to its ``.pvd``) and through the
    VTKHDF writer (a step appended to each of two series, with the fields of a run), alternately, so
    that both see the same load on a shared machine. Returns (vtu, vtkhdf) medians [s].
    """
    import time

    import h5py
    import numpy as np

    from gipsy_cosim.paraview.output import _frozen_copy
    from gipsy_cosim.paraview.vtkhdf import VTK_POLY_LINE, VTK_VERTEX, VtkhdfSeries
    from gipsy_cosim.results import _Pvd, write_vtu

    with h5py.File(out / "results.h5", "r") as f:
        t, x, v = f["time"][:], f["particles/position"][:], f["particles/velocity"][:]
        ids, r = f["particles/id"][:], f["particles/radius"][:]
        g = f["structures/rod"]
        ref, u, w, rot = g["reference_position"][:], g["displacement"][:], g["velocity"][:], g["rotation"][:]
    k = len(ref)
    old, new = tmp / "replay_vtu", tmp / "replay_vtkhdf"
    old.mkdir()
    new.mkdir()
    pvd = {"particles": _Pvd(old / "particles.pvd"), "rod": _Pvd(old / "rod.pvd")}
    f3 = (3, np.float64)
    ps = VtkhdfSeries(new / "particles.vtkhdf", {"id": (1, np.int64), "radius": (1, np.float64),
                                                 "velocity": f3, "spin": f3, "force": f3}, {}, 1)
    rs = VtkhdfSeries(new / "rod.vtkhdf", {"section_radius": (1, np.float64), "displacement": f3,
                                           "velocity": f3, "rotation": f3, "contact_force": f3}, {}, k)
    chain = np.column_stack([np.arange(k - 1), np.arange(1, k)])
    m = len(ids)
    # the cells as ParaviewOutput gives them: read-only arrays, the same objects every frame
    p_cells = tuple(_frozen_copy(a) for a in (np.arange(m), np.arange(m + 1), np.full(m, VTK_VERTEX)))
    r_cells = tuple(_frozen_copy(np.asarray(a)) for a in (np.arange(k), [0, k], [VTK_POLY_LINE]))
    zero = np.zeros((len(ids), 3))
    tv, th = [], []
    for n in range(len(t)):
        def vtu(n: int = n) -> None:
            write_vtu(old / f"particles_{n:06d}.vtu", x[n], None, {"radius": r, "velocity": v[n]})
            pvd["particles"].add(t[n], f"particles_{n:06d}.vtu")
            write_vtu(old / f"rod_{n:06d}.vtu", ref + u[n], ("line", chain),
                      {"displacement": u[n], "velocity": w[n], "rotation": rot[n]})
            pvd["rod"].add(t[n], f"rod_{n:06d}.vtu")

        def vtkhdf(n: int = n) -> None:
            ps.append(t[n], x[n], *p_cells,
                      {"id": ids, "radius": r, "velocity": v[n], "spin": zero, "force": zero})
            rs.append(t[n], ref + u[n], *r_cells,
                      {"section_radius": np.full(k, 0.025), "displacement": u[n], "velocity": w[n],
                       "rotation": rot[n], "contact_force": w[n]})

        for fn, acc in ((vtu, tv), (vtkhdf, th)) if n % 2 else ((vtkhdf, th), (vtu, tv)):
            t0 = time.perf_counter()
            fn()
            acc.append(time.perf_counter() - t0)
    for p in pvd.values():
        p.close()
    ps.close()
    rs.close()
    return statistics.median(tv), statistics.median(th)


class _Hyperslab:
    """The frame append before gipsy_cosim.h5column: set_extent and a hyperslab write per dataset."""

    def __init__(self, ds) -> None:
        self.ds = ds

    def extend(self, rows) -> None:
        import numpy as np
        from h5py import h5s

        did = self.ds.id
        n, rest = did.shape[0], did.shape[1:]
        did.set_extent((n + 1, *rest))
        space = did.get_space()
        space.select_hyperslab((n,) + (0,) * len(rest), (1, *rest))
        data = np.ascontiguousarray(rows, dtype=self.ds.dtype).reshape((1, *rest))
        did.write(h5s.create_simple((1, *rest)), space, data)

    append_row = extend  # one row: the writer's call now


def replay_results(out: Path, tmp: Path) -> tuple[float, float, float]:
    """Seconds per frame of results.h5's writer, three ways.

    Hyperslab appends, whole-chunk appends of one frame per chunk, and now (whole-chunk appends,
    up to 16 frames per chunk of a small per-frame array).

    The frames of ``out/results.h5`` go through three ResultsWriters (no ParaView), in turn frame
    by frame, each frame with its flush. Returns (hyperslab, one-frame chunks, now) medians [s].
    """
    import time

    import h5py
    import numpy as np

    from gipsy_cosim.results import ENERGY_TERMS, ResultsWriter

    class Before(ResultsWriter):
        def _ds(self, name: str):
            return _Hyperslab(self.h5[name])

    with h5py.File(out / "results.h5", "r") as f:
        t, x, v = f["time"][:], f["particles/position"][:], f["particles/velocity"][:]
        ids, r = f["particles/id"][:], f["particles/radius"][:]
        g = f["structures/rod"]
        ref = g["reference_position"][:]
        rod = {k: g[k][:] for k in ("displacement", "velocity", "rotation", "contact_force")}
        energy = {k: f[f"energy/{k}"][:] for k in ENERGY_TERMS}
    import gipsy_cosim.results as results

    class OneFrameChunks(ResultsWriter):
        """Whole-chunk appends (Column.extend), one frame per chunk of the (frame, k, 3) arrays."""

        def open(self, *a, **k) -> None:
            rows, results.frame_rows = results.frame_rows, lambda values: 1
            try:
                super().open(*a, **k)
            finally:
                results.frame_rows = rows

    writers = {}
    names = ("before", "one-frame chunks", "now")
    for name, cls in zip(names, (Before, OneFrameChunks, ResultsWriter), strict=True):
        w = writers[name] = cls(tmp / f"replay_{name.replace(' ', '_')}", paraview=False)
        w.open({"gipsy_version": "bench"}, {"id": ids, "radius": r},
               {"rod": {"reference_position": ref, "rotation": True}})
    times: dict[str, list[float]] = {name: [] for name in names}
    for n in range(len(t)):
        order = names[n % 3:] + names[: n % 3]
        for name in order:
            t0 = time.perf_counter()
            writers[name].frame(float(t[n]), {"position": x[n], "velocity": v[n], "radius": r},
                                {"rod": {k: a[n] for k, a in rod.items()}},
                                {k: float(a[n]) for k, a in energy.items()})
            times[name].append(time.perf_counter() - t0)
    for w in writers.values():
        w.close()
    before, now = tmp / "replay_before" / "results.h5", tmp / "replay_now" / "results.h5"
    with h5py.File(before, "r") as a, h5py.File(now, "r") as b:
        same = all(np.array_equal(a[k][()], b[k][()], equal_nan=True)
                   for k in ("time", "particles/position", "structures/rod/rotation", "energy/injected"))
    if not same:
        raise SystemExit("replay: the two writers' files differ")
    return statistics.median(times["before"]), statistics.median(times["one-frame chunks"]), \
        statistics.median(times["now"])


def main() -> None:
    """Run the variants in turn and print their medians."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end", type=float, default=0.01, help="end time [s] (case 6.1: 0.01)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    got: dict[str, list[dict[str, float]]] = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory(prefix="bench-output-") as tmp:
        for k in range(args.repeat):
            for v in VARIANTS:
                out = Path(tmp) / f"{v.replace(', ', '_').replace(' ', '_')}_{k}"
                got[v].append(run(v, args.end, out))
                print(f"  {v:18s} run {k + 1}: {got[v][-1]}", flush=True)
        per_vtu, per_h5 = replay(Path(tmp) / "vtkhdf_0", Path(tmp))
        res_before, res_one, res_now = replay_results(Path(tmp) / "vtkhdf_0", Path(tmp))
    keys = list(got[VARIANTS[0]][0])
    print(f"\ncase 6.1 to t = {args.end:g} s, medians of {args.repeat} runs")
    print(f"{'variant':20s}" + "".join(f"{k:>16s}" for k in keys))
    for v in VARIANTS:
        med = [statistics.median(r[k] for r in got[v]) for k in keys]
        print(f"{v:20s}" + "".join(f"{m:16.4g}" for m in med))
    rot_old = statistics.median(r["rotations_at [ms]"] for r in got["vtkhdf"]) / 1e3
    rot_new = statistics.median(r["output rotations [ms]"] for r in got["vtkhdf"]) / 1e3
    base = statistics.median(r["output [s]"] for r in got["vtu"])
    new = statistics.median(r["output [s]"] for r in got["vtkhdf"])
    print(f"output stage: vtkhdf {new:.3f} s against the vtu baseline {base:.3f} s ({new / base:.2f}x)")
    loud = statistics.median(r["dem [s]"] for r in got["vtkhdf, loud log"])
    dem = statistics.median(r["dem [s]"] for r in got["vtkhdf"])
    print(f"the writers alone, frame by frame interleaved (median per frame): vtkhdf {1e3 * per_h5:.3f} ms "
          f"against the vtu baseline {1e3 * per_vtu:.3f} ms ({per_h5 / per_vtu:.2f}x)")
    print(f"dem stage: quiet log {dem:.3f} s against the loud-log baseline {loud:.3f} s ({dem / loud:.2f}x)")
    print(f"results.h5 writer alone, frame by frame interleaved (median per frame, flush included): "
          f"whole-chunk "
          f"appends {1e3 * res_now:.3f} ms against the hyperslab baseline {1e3 * res_before:.3f} ms "
          f"({res_now / res_before:.2f}x), against one frame per chunk {1e3 * res_one:.3f} ms "
          f"({res_now / res_one:.2f}x)")
    print(f"the rod's output rotations per frame (interleaved, median): from Q_nodes {1e3 * rot_new:.3f} ms "
          f"against rotations_at {1e3 * rot_old:.3f} ms ({rot_new / rot_old:.2f}x)")


if __name__ == "__main__":
    main()
