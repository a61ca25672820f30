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
with the log open (no quiet runs). Then each frame's pieces made cheaper in session 9, each against
the path before it in the same process, interleaved: the rod's rotations and rotation vectors
(compiled against numpy), its two energies (one ScalarForms call against assemble_scalar and an
allreduce per form), and the three files' writers with rows written into chunks already in the file
against HDF5's chunk write for every row (files compared dataset by dataset).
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
            en_old, en_new = replay_energies(sim)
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
        "rotations numpy [ms]": 1e3 * rot_old,
        "rotations compiled [ms]": 1e3 * rot_new,
        "energies before [ms]": 1e3 * en_old,
        "energies now [ms]": 1e3 * en_new,
    }


def replay_rotations(sim) -> tuple[float, float]:
    """Seconds of the rod's frame rotations and rotation vectors at the end of a run, old against new.

    Before: gipsy_dolfinx.beam_output.output_rotations (the numpy interpolation exp(sum N log(Q Q0^T)) Q0)
    and np_logm of the result; now: output_rotations_and_vectors (one compiled call), interleaved 300
    times each. Returns (before, now) medians [s]; stops if they differ by more than 1e-13.
    """
    import time

    import numpy as np

    from gipsy_dolfinx.beam_output import output_rotations, output_rotations_and_vectors
    from gipsy_dolfinx.rotations import np_logm

    m = sim.structures[0]._ensure()
    pts = m.contact
    R0 = output_rotations(m, pts)
    R1, psi1 = output_rotations_and_vectors(m, pts)
    if np.abs(R1 - R0).max() > 1e-13 or np.abs(psi1 - np_logm(R0)).max() > 1e-13:
        raise SystemExit("replay: the compiled rotations differ from the numpy path")
    old, new = [], []
    pair = ((lambda: np_logm(output_rotations(m, pts)), old),
            (lambda: output_rotations_and_vectors(m, pts), new))
    for n in range(300):
        for fn, acc in pair[:: 1 - 2 * (n % 2)]:
            t0 = time.perf_counter()
            fn()
            acc.append(time.perf_counter() - t0)
    return statistics.median(old), statistics.median(new)


def replay_energies(sim) -> tuple[float, float]:
    """Seconds of the rod's two energies at the end of a run, before against now.

    Before: assemble_scalar and an allreduce per form; now: one ScalarForms call (BeamModel.energies),
    interleaved 300 times each. Stops unless they are equal bit for bit. Returns (before, now) [s].
    """
    import time

    from dolfinx.fem import assemble_scalar

    m = sim.structures[0]._ensure()
    m.energies()

    def before() -> tuple[float, ...]:
        return tuple(float(m.comm.allreduce(assemble_scalar(f))) for f in m._energy_forms)

    if before() != m.energies():
        raise SystemExit("replay: ScalarForms differs from assemble_scalar")
    old, new = [], []
    pair = ((before, old), (m.energies, new))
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


def _datasets(f) -> list[str]:
    """The names of every dataset in an open HDF5 file, in visiting order."""
    import h5py

    names: list[str] = []
    f.visititems(lambda key, obj: names.append(key) if isinstance(obj, h5py.Dataset) else None)
    return names


def replay_direct(out: Path, tmp: Path) -> tuple[float, float]:
    """Seconds per frame of results.h5's and the two ParaView series' writers, two ways, interleaved.

    Now: rows into a chunk already in the file written as their bytes (gipsy_cosim.h5column, the
    datasets opened without a chunk cache); before: every row through HDF5's direct chunk write (the
    same writers with that path off). Each frame: results.h5, particles.vtkhdf, rod.vtkhdf, each
    flushed. Stops unless the two ways' files are equal dataset by dataset. Returns (before, now) [s].
    """
    import time

    import h5py
    import numpy as np

    import gipsy_cosim.h5column as h5column
    from gipsy_cosim.paraview.output import _frozen_copy
    from gipsy_cosim.paraview.vtkhdf import VTK_POLY_LINE, VTK_VERTEX, VtkhdfSeries
    from gipsy_cosim.results import ENERGY_TERMS, ResultsWriter

    with h5py.File(out / "results.h5", "r") as f:
        t, x, v = f["time"][:], f["particles/position"][:], f["particles/velocity"][:]
        ids, r = f["particles/id"][:], f["particles/radius"][:]
        g = f["structures/rod"]
        ref = g["reference_position"][:]
        rod = {k: g[k][:] for k in ("displacement", "velocity", "rotation", "contact_force")}
        energy = {k: f[f"energy/{k}"][:] for k in ENERGY_TERMS}
    k, m, f3 = len(ref), len(ids), (3, np.float64)
    p_cells = tuple(_frozen_copy(a) for a in (np.arange(m), np.arange(m + 1), np.full(m, VTK_VERTEX)))
    r_cells = tuple(_frozen_copy(np.asarray(a)) for a in (np.arange(k), [0, k], [VTK_POLY_LINE]))
    zero, radius = np.zeros((m, 3)), np.full(k, 0.025)

    def results_frame(w: ResultsWriter, n: int) -> None:
        w.frame(float(t[n]), {"position": x[n], "velocity": v[n], "radius": r},
                {"rod": {key: a[n] for key, a in rod.items()}},
                {key: float(a[n]) for key, a in energy.items()})

    writers = {}
    for name in ("before", "now"):
        d = tmp / f"direct_{name}"
        direct = h5column._direct_fd
        if name == "before":
            h5column._direct_fd = lambda ds: None  # every row through H5Dwrite_chunk
        try:
            w = ResultsWriter(d, paraview=False)
            w.open({"gipsy_version": "bench"}, {"id": ids, "radius": r},
                   {"rod": {"reference_position": ref, "rotation": True}})
            ps = VtkhdfSeries(d / "particles.vtkhdf", {"id": (1, np.int64), "radius": (1, np.float64),
                                                       "velocity": f3, "spin": f3, "force": f3}, {}, 1)
            rs = VtkhdfSeries(d / "rod.vtkhdf", {"section_radius": (1, np.float64), "displacement": f3,
                                                 "velocity": f3, "rotation": f3, "contact_force": f3}, {}, k)
            results_frame(w, 0)
        finally:
            h5column._direct_fd = direct
        writers[name] = (w, ps, rs)

    def frame(name: str, n: int) -> None:
        w, ps, rs = writers[name]
        if n:  # frame 0 went with the writers' first frame (its columns made then)
            results_frame(w, n)
        ps.append(t[n], x[n], *p_cells,
                  {"id": ids, "radius": r, "velocity": v[n], "spin": zero, "force": zero})
        u, w_n = rod["displacement"][n], rod["velocity"][n]  # the velocities stand in for the nodal forces
        rs.append(t[n], ref + u, *r_cells, {"section_radius": radius, "displacement": u, "velocity": w_n,
                                            "rotation": rod["rotation"][n], "contact_force": w_n})

    times: dict[str, list[float]] = {"before": [], "now": []}
    for n in range(len(t)):
        for name in ("before", "now") if n % 2 else ("now", "before"):
            t0 = time.perf_counter()
            frame(name, n)
            times[name].append(time.perf_counter() - t0)
    for w, ps, rs in writers.values():
        w.close()
        ps.close()
        rs.close()
    for file in ("results.h5", "particles.vtkhdf", "rod.vtkhdf"):
        with h5py.File(tmp / "direct_before" / file, "r") as a, h5py.File(tmp / "direct_now" / file) as b:
            names = _datasets(a)
            if names != _datasets(b) or any(a[key][()].tobytes() != b[key][()].tobytes() for key in names):
                raise SystemExit(f"replay: the two ways' {file} differ")
    return statistics.median(times["before"]), statistics.median(times["now"])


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
        dir_before, dir_now = replay_direct(Path(tmp) / "vtkhdf_0", Path(tmp))
    keys = list(got[VARIANTS[0]][0])
    print(f"\ncase 6.1 to t = {args.end:g} s, medians of {args.repeat} runs")
    print(f"{'variant':20s}" + "".join(f"{k:>16s}" for k in keys))
    for v in VARIANTS:
        med = [statistics.median(r[k] for r in got[v]) for k in keys]
        print(f"{v:20s}" + "".join(f"{m:16.4g}" for m in med))
    rot_old = statistics.median(r["rotations numpy [ms]"] for r in got["vtkhdf"]) / 1e3
    rot_new = statistics.median(r["rotations compiled [ms]"] for r in got["vtkhdf"]) / 1e3
    en_old = statistics.median(r["energies before [ms]"] for r in got["vtkhdf"]) / 1e3
    en_new = statistics.median(r["energies now [ms]"] for r in got["vtkhdf"]) / 1e3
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
    print(f"the rod's frame rotations and rotation vectors (interleaved, median): compiled "
          f"{1e3 * rot_new:.3f} ms against the numpy path {1e3 * rot_old:.3f} ms ({rot_new / rot_old:.2f}x)")
    print(f"the rod's two energies (interleaved, median): one ScalarForms call {1e3 * en_new:.3f} ms against "
          f"assemble_scalar and an allreduce each {1e3 * en_old:.3f} ms ({en_new / en_old:.2f}x)")
    print(f"the three files' frame writers (interleaved, median per frame): rows written into chunks in the "
          f"file {1e3 * dir_now:.3f} ms against HDF5's chunk write for every row {1e3 * dir_before:.3f} ms "
          f"({dir_now / dir_before:.2f}x)")


if __name__ == "__main__":
    main()
