# SPDX-License-Identifier: GPL-3.0-or-later
"""Reference load-deflection paths of Sze, Liu & Lo (2004), and how a computed path is compared.

Sze, K. Y., Liu, X. H. and Lo, S. H., "Popular benchmark problems for geometric nonlinear
analysis of shells", Finite Elements in Analysis and Design 40(11), 1551-1569, 2004,
https://doi.org/10.1016/j.finel.2003.11.001. Their tables are ABAQUS S4R results (four-node,
reduced integration, finite strain) on the stated meshes, traced by Riks' method (roof) or load
increments (semi-cylinder); they are reference solutions of a converged-enough mesh, not exact.

The numbers below are the paper's tables as transcribed in two public repositories (data only):
Tables 9a and 9d from the tests of pyfe3d (github.com/saullocastro/pyfe3d,
tests/test_nonlinear_benchmarks_sze2004.py: "P/P_max and -W_C, in the order of the path"); the
semi-cylinder's table from the FEniCSx-Shells demo (github.com/FEniCS-Shells/fenicsx-shells,
demo/demo_nonlinear-naghdi-clamped-semicylinder.py: "Abaqus S4R element and a structured mesh of
40x40 elements"). The paper itself was not available here; its limit load of the thicker roof,
P_max x 0.7421 = 2226.3, is also quoted elsewhere as Sze et al.'s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import gipsy_cosim as gc

from ._cases import node_at

#: the scene files of the two benchmarks
SCENES = Path(__file__).resolve().parents[2] / "benchmarks" / "sze2004"

# --------------------------------------------------------------------- hinged cylindrical roof
#: Sze et al. section 3.8, Fig. 9: R 2540, half length L 254 (the roof is 508 x 508 in plan:
#: straight edges of length 2L, hinged; curved edges free), half angle 0.1 rad, E 3102.75,
#: nu 0.3, central point load P, P_max = 3000; one quarter modelled (16 x 16 S4R for t 12.7,
#: 24 x 24 for t 6.35). W_C is the deflection under the load.
ROOF = {"radius": 2540.0, "half_length": 254.0, "half_angle": 0.1, "young": 3102.75, "poisson": 0.3,
        "p_max": 3000.0}

#: Table 9a, t = 12.7, 16 x 16 S4R on the quarter: (P / P_max, -W_C) along the path
ROOF_12_7 = np.array([
    [0.0877, 0.693], [0.1980, 1.638], [0.3473, 3.087], [0.4686, 4.477],
    [0.5647, 5.802], [0.6381, 7.057], [0.6908, 8.237], [0.7246, 9.339],
    [0.7412, 10.358], [0.7421, 11.293], [0.7286, 12.141], [0.7023, 12.903],
    [0.6649, 13.583], [0.6182, 14.188], [0.5643, 14.728], [0.5055, 15.217],
    [0.4442, 15.676], [0.3830, 16.125], [0.3245, 16.590], [0.2717, 17.094],
    [0.2272, 17.657], [0.1940, 18.299], [0.1750, 19.028], [0.1729, 19.852],
    [0.1905, 20.771], [0.2303, 21.780], [0.2950, 22.875], [0.3871, 24.049],
    [0.4443, 24.663], [0.5093, 25.293], [0.5826, 25.940], [0.6644, 26.601],
    [0.7551, 27.276], [0.8549, 27.964], [0.9643, 28.663], [1.0835, 29.374]])

#: Table 9d, t = 6.35, 24 x 24 S4R on the quarter (snap-through and snap-back)
ROOF_6_35 = np.array([
    [0.0517, 1.846], [0.1182, 5.271], [0.1583, 8.257], [0.1837, 10.799],
    [0.1914, 11.904], [0.1953, 12.892], [0.1950, 13.752], [0.1901, 14.472],
    [0.1806, 15.050], [0.1671, 15.501], [0.1323, 16.145], [0.0923, 16.602],
    [0.0504, 16.915], [0.0083, 17.008], [-0.0312, 16.697], [-0.0622, 15.780],
    [-0.0739, 15.206], [-0.0861, 14.767], [-0.1001, 14.520],
    [-0.1142, 14.451], [-0.1247, 14.862], [-0.1288, 15.778],
    [-0.1271, 16.961], [-0.1196, 18.320], [-0.1055, 19.817],
    [-0.0825, 21.420], [-0.0484, 23.100], [-0.0006, 24.824],
    [0.0626, 26.565], [0.1427, 28.302], [0.2403, 30.023], [0.3559, 31.720],
    [0.4898, 33.388], [0.6417, 35.024], [0.8114, 36.626], [1.0313, 38.450]])

#: the thinner roof through the same scene (overrides): t 6.35 on 12 x 12 (the nodes of the
#: paper's 24 x 24 S4R), arc steps of one length (the first step's predictor raises P by
#: 0.06 P_max). The turns of the snap-back are located by parabolas through three path points,
#: whose error grows with the square of the step (measured: steps growing from 0.05 to twice
#: that put the lower limit load 3.3 % off, steps from 0.03 to 1.5 x that 0.5 %).
THIN_ROOF = {"structures.roof.thickness": 6.35, "structures.roof.geometry.divisions": [12, 12],
             "structures.roof.integrator.control.initial": 0.06,
             "structures.roof.integrator.control.max_ratio": 1.0, "time.end": 400.0}

# --------------------------------------------------------------------- pinched semi-cylinder
#: Sze et al., the pinched semi-cylinder: R 1.016, L 3.048, t 0.03, E 2.0685e7, nu 0.3; one end
#: clamped, the straight edges on the symmetry plane of the whole cylinder, a point load P at
#: the middle of the free end's arc, P_max = 2000; 40 x 40 S4R (the demo's words; that these
#: cover one half of the semi-cylinder, by symmetry, as here, is this project's reading of the
#: paper, not checked against its text).
SEMI = {"radius": 1.016, "length": 3.048, "thickness": 0.03, "young": 2.0685e7, "poisson": 0.3,
        "p_max": 2000.0}

#: (P / P_max, -W at the load point)
SEMI_PATH = np.column_stack([
    [0.05, 0.1, 0.125, 0.15, 0.175, 0.2, 0.225, 0.25, 0.275, 0.3, 0.325, 0.35, 0.4, 0.45, 0.5,
     0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0],
    1e-2 * np.array([5.421, 16.1, 22.195, 27.657, 32.7, 37.582, 42.633, 48.537, 56.355, 66.410,
                     79.810, 94.669, 113.704, 124.751, 132.653, 138.920, 144.185, 148.770,
                     152.863, 156.584, 160.015, 163.211, 166.200, 168.973, 171.505])])


def limit_point(w: np.ndarray, p: np.ndarray, largest: bool = True) -> tuple[float, float]:
    """The extreme load of a path (W, P) and its W: a parabola through the extreme point and its
    two neighbours (the path's points are steps of a path-following run, so the extreme of the
    points alone lies below the true one by the step squared)."""
    k = int(np.argmax(p) if largest else np.argmin(p))
    k = min(max(k, 1), len(p) - 2)
    a, b, c = np.polyfit(w[k - 1:k + 2], p[k - 1:k + 2], 2)
    wx = -b / (2 * a)
    return float(np.polyval([a, b, c], wx)), float(wx)


def local_extreme(w: np.ndarray, p: np.ndarray, lo: float, hi: float, largest: bool) -> tuple[float, float]:
    """:func:`limit_point` of the part of the path with ``lo <= W <= hi``."""
    sel = np.flatnonzero((w >= lo) & (w <= hi))
    return limit_point(w[sel], p[sel], largest)


def roof_limits(w: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """The upper (W < 15) and lower (15 < W < 25) limit loads of the 12.7 roof's path."""
    return local_extreme(w, p, 0.0, 15.0, True)[0], local_extreme(w, p, 15.0, 25.0, False)[0]


def stepped_errors(p: np.ndarray, w: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``W / W_ref - 1`` at the tabulated loads the run stepped on (no interpolation)."""
    hit = np.isin(np.round(ref[:, 0], 9), np.round(p, 9))
    at = np.searchsorted(np.round(p, 9), np.round(ref[hit, 0], 9))
    return w[at] / ref[hit, 1] - 1


def load_errors(w: np.ndarray, p: np.ndarray, ref: np.ndarray, scale: float) -> np.ndarray:
    """At each reference point (P_ref, W_ref) inside the computed range of W (W rising along
    both paths): ``(P(W_ref) - P_ref) / scale``, the computed P linearly interpolated in W."""
    if np.any(np.diff(w) <= 0):
        raise ValueError("the computed W does not rise along the path")
    inside = (ref[:, 1] >= w[0]) & (ref[:, 1] <= w[-1])
    return (np.interp(ref[inside, 1], w, p) - ref[inside, 0]) / scale


def deflection_errors(p: np.ndarray, w: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """At each reference point inside the computed range of P (P rising along both paths):
    ``W(P_ref) / W_ref - 1``, the computed W linearly interpolated in P."""
    inside = (ref[:, 0] >= p[0]) & (ref[:, 0] <= p[-1])
    return np.interp(ref[inside, 0], p, w) / ref[inside, 1] - 1


def _turn(x: np.ndarray, y: np.ndarray, k: int) -> float:
    """The extreme of the parabola y(x) through the path points k - 1, k, k + 1."""
    a, b, c = np.polyfit(x[k - 1:k + 2], y[k - 1:k + 2], 2)
    return float(np.polyval([a, b, c], -b / (2 * a)))


def roof_thin_points(w: np.ndarray, p: np.ndarray) -> dict[str, float]:
    """The four turning points of the snap-back path of the 6.35 roof, in the order of the path:
    the upper limit load, the largest W of the snap-back (W turns back), the smallest W (W turns
    forward again) and the lower limit load; each the extreme of a parabola through the path's
    extreme point and its neighbours (P(W) at the load limits, W(P) at the turns)."""
    dw = np.diff(w)
    i1 = int(np.flatnonzero(dw < 0)[0])  # the first point after which W falls
    i2 = i1 + int(np.flatnonzero(dw[i1:] > 0)[0])  # then the first after which it rises again
    top = int(np.argmax(p[:i1 + 1]))
    low = i2 + int(np.argmin(p[i2:]))
    return {"upper limit P/P_max": _turn(w, p, top), "W_C where W turns back": _turn(p, w, i1),
            "W_C where W turns forward": _turn(p, w, i2), "lower limit P/P_max": _turn(w, p, low)}


def path_distances(w: np.ndarray, p: np.ndarray, ref: np.ndarray, w_scale: float,
                   p_scale: float) -> np.ndarray:
    """The distance of each reference point (P_ref, W_ref) to the computed path (the polyline
    through its points), W measured in ``w_scale`` and P in ``p_scale``: for paths that turn in
    both W and P (snap-back), where neither can be interpolated in the other."""
    a = np.column_stack([w / w_scale, p / p_scale])
    seg = a[1:] - a[:-1]
    out = []
    for q in np.column_stack([ref[:, 1] / w_scale, ref[:, 0] / p_scale]):
        s = np.clip(np.einsum("ij,ij->i", q - a[:-1], seg) / np.einsum("ij,ij->i", seg, seg), 0.0, 1.0)
        out.append(np.linalg.norm(a[:-1] + s[:, None] * seg - q, axis=1).min())
    return np.array(out)


def roof_path(out: Path, overrides: dict | None = None,
              stop_w: float = 30.0) -> tuple[np.ndarray, np.ndarray]:
    """(W_C, P / P_max) of benchmarks/sze2004/hinged_roof.yaml (arc length), from the unloaded
    start, step by step until W_C passes ``stop_w``."""
    ws, lams = [0.0], [0.0]
    with gc.simulate(SCENES / "hinged_roof.yaml", overrides, out_dir=out) as sim:
        roof = sim.structure("roof")
        centre = node_at(roof.coupling.reference_points, (0.0, 0.0, ROOF["radius"]))
        while ws[-1] <= stop_w:
            sim.step()
            ws.append(-float(roof.node_values()[centre, 2]))
            lams.append(float(roof.nodes().load_factor))
    return np.array(ws), np.array(lams)


def semi_path(out: Path, overrides: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(P / P_max, W) of benchmarks/sze2004/pinched_semicylinder.yaml (load steps of time.dt)."""
    ps, ws = [0.0], [0.0]
    with gc.simulate(SCENES / "pinched_semicylinder.yaml", overrides, out_dir=out) as sim:
        semi = sim.structure("semi")
        a = node_at(semi.coupling.reference_points, (SEMI["length"], 0.0, SEMI["radius"]))
        for _ in range(sim.scene.n_steps):
            sim.step()
            ps.append(sim.time)  # the load ramps to P_max at t = 1
            ws.append(-float(semi.node_values()[a, 2]))
    return np.array(ps), np.array(ws)
