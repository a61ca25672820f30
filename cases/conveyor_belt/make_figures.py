# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures and checks of a conveyor_belt run: mass on the belt, its load, the grains' speed, the sag.

    docker/env.sh python3 cases/conveyor_belt/make_figures.py RESULTS_DIR [--steady T0] [--out DIR]

Reads ``RESULTS_DIR/results.h5`` and writes into ``--out`` (default RESULTS_DIR):

- ``mass.png``: the mass on the belt against time, with feed x t and the steady feed x travel time;
  below it the vertical load on the belt against the weight of the grains on it;
- ``sag.png``: the belt's deflection along its length (width-averaged, mean over the steady window)
  against the continuous-beam closed form for the grain load measured along it;
- ``snapshots.png``: side views of the grains and the belt at four times, and a top view at the end;
- ``checks.json``: the numbers of the four checks, their references and tolerances.

"On the belt" is every grain whose centre is over the belt (0 <= x < L, |y| < b/2, above
z = -0.01 m), the few still dropping from the feed box included: that is the control volume whose
momentum balance makes the time-mean vertical load equal to its weight (the grains enter it with no
vertical velocity and leave it over the head edge moving along the belt).

The closed form of the sag (README.md): an Euler-Bernoulli beam of bending stiffness
EI = E t^3 b / 12 (nu = 0: the width-averaged deflection of a Kirchhoff plate strip with free long
edges then obeys the beam equation exactly, whatever the load's distribution across the width),
continuous over the idlers, clamped in slope at the two pulleys, under the load q_i and the riding
grains' mass mu_i measured on 1 cm segments. The grains ride the belt's shape at its speed v, so
the belt carries mu_i (g - v^2 w''): EI w'''' + mu_i v^2 w'' = q_i, solved in closed form segment by
segment (``segment_deflection``; ``moving_deflection`` per span for a uniform load); plus the
shear deflection q_i x (s - x) / (2 kappa G b t) (Timoshenko, kappa = 5/6). The static beam
(v = 0, Clapeyron's three-moment equation) is reported beside it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import matplotlib
import numpy as np
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

G = 9.81
SMALL_P = 1e-6  # [1/m^2]: below this p / EI a span is a plain beam (the trigonometric basis degenerates)
TOL = {"mass": 0.05, "load": 0.02, "speed": 0.02, "sag": 0.05}  # why each: README.md


def support_moments(q: np.ndarray, s: float) -> np.ndarray:
    """Support moments (sagging positive) of the static beam, continuous over equal spans s.

    Clamped at both ends, span i carrying the uniform load q[i]: Clapeyron's three-moment
    equation, the clamped ends as imaginary spans of zero length.
    """
    n = len(q)
    a = np.zeros((n + 1, n + 1))
    rhs = np.zeros(n + 1)
    for j in range(n + 1):  # support j between span j-1 (left) and span j (right)
        left, right = (s if j > 0 else 0.0), (s if j < n else 0.0)
        a[j, j] = 2.0 * (left + right)
        if j > 0:
            a[j, j - 1] = left
            rhs[j] -= q[j - 1] * s**3 / 4.0
        if j < n:
            a[j, j + 1] = right
            rhs[j] -= q[j] * s**3 / 4.0
    return np.linalg.solve(a, rhs)


def static_deflection(x: np.ndarray, q: np.ndarray, s: float, ei: float) -> np.ndarray:
    """Downward deflection at x (0 <= x <= len(q) s) of that beam (Euler-Bernoulli)."""
    m = support_moments(q, s)
    i = np.clip((x // s).astype(int), 0, len(q) - 1)
    xi = x / s - i
    w = q[i] * s**4 / (24.0 * ei) * (xi - 2.0 * xi**3 + xi**4)
    w += m[i] * s**2 / (6.0 * ei) * (2.0 * xi - 3.0 * xi**2 + xi**3)
    return w + m[i + 1] * s**2 / (6.0 * ei) * (xi - xi**3)


def _span_basis(p: float, ei: float, xi: np.ndarray) -> np.ndarray:
    """(4, 3, len(xi)): the homogeneous solutions of EI w'''' + p w'' = 0, with 1st and 2nd derivatives."""
    z, o = np.zeros_like(xi), np.ones_like(xi)
    if p <= SMALL_P * ei:
        return np.array([[o, z, z], [xi, o, z], [xi**2, 2 * xi, 2 * o], [xi**3, 3 * xi**2, 6 * xi]])
    k = np.sqrt(p / ei)
    c, sn = np.cos(k * xi), np.sin(k * xi)
    return np.array([[o, z, z], [xi, o, z], [c, -k * sn, -k * k * c], [sn, k * c, -k * k * sn]])


def _span_particular(q: float, p: float, ei: float, xi: np.ndarray) -> np.ndarray:
    """(3, len(xi)): a particular solution of EI w'''' + p w'' = q, with 1st and 2nd derivatives."""
    if p <= SMALL_P * ei:
        return np.array([q * xi**4 / (24 * ei), q * xi**3 / (6 * ei), q * xi**2 / (2 * ei)])
    return np.array([q * xi**2 / (2 * p), q * xi / p, q / p * np.ones_like(xi)])


def moving_deflection(x: np.ndarray, q: np.ndarray, s: float, ei: float, speed: float) -> np.ndarray:
    """Downward deflection at x of the continuous beam under grains riding it at ``speed``.

    Clamped at both ends, supported every s; span i carries grains of mass mu_i = q_i / g per metre.

    A grain following the belt's shape w(x) at speed v accelerates upward by -v^2 w'', so the belt
    carries mu (g - v^2 w''): EI w'''' + mu_i v^2 w'' = q_i on span i (in effect an axial
    compression mu_i v^2). Closed form per span (trigonometric), its four constants from w = 0 at
    the supports, w' and w'' continuous over the idlers and w' = 0 at the pulleys (4 N equations).
    """
    n = len(q)
    p = q / G * speed**2
    zero, end = np.zeros(1), np.full(1, s)
    a = np.zeros((4 * n, 4 * n))
    rhs = np.zeros(4 * n)
    rows = iter(range(4 * n))

    def put(row: int, span: int, at: np.ndarray, order: int, sign: float) -> None:
        a[row, 4 * span : 4 * span + 4] += sign * _span_basis(p[span], ei, at)[:, order, 0]
        rhs[row] -= sign * _span_particular(q[span], p[span], ei, at)[order, 0]

    for i in range(n):
        for at in (zero, end):  # w = 0 at both supports of the span
            put(next(rows), i, at, 0, 1.0)
    for i in range(n - 1):  # slope and moment continuous over the idler between spans i, i + 1
        for order in (1, 2):
            row = next(rows)
            put(row, i, end, order, 1.0)
            put(row, i + 1, zero, order, -1.0)
    put(next(rows), 0, zero, 1, 1.0)  # the pulleys: slope 0
    put(next(rows), n - 1, end, 1, 1.0)
    coef = np.linalg.solve(a, rhs).reshape(n, 4)
    i = np.clip((x // s).astype(int), 0, n - 1)
    xi = x - i * s
    out = np.empty_like(x)
    for j in range(n):
        sel = i == j
        out[sel] = (
            coef[j] @ _span_basis(p[j], ei, xi[sel])[:, 0] + _span_particular(q[j], p[j], ei, xi[sel])[0]
        )
    return out


def _basis3(p: float, ei: float, xi: np.ndarray) -> np.ndarray:
    """(4, 4, len(xi)): the homogeneous solutions of EI w'''' + p w'' = 0 and their derivatives 0..3."""
    z, o = np.zeros_like(xi), np.ones_like(xi)
    if p <= SMALL_P * ei:
        return np.array(
            [[o, z, z, z], [xi, o, z, z], [xi**2, 2 * xi, 2 * o, z], [xi**3, 3 * xi**2, 6 * xi, 6 * o]]
        )
    k = np.sqrt(p / ei)
    c, sn = np.cos(k * xi), np.sin(k * xi)
    return np.array(
        [
            [o, z, z, z],
            [xi, o, z, z],
            [c, -k * sn, -(k**2) * c, k**3 * sn],
            [sn, k * c, -(k**2) * sn, -(k**3) * c],
        ]
    )


def _particular3(q: float, p: float, ei: float, xi: np.ndarray) -> np.ndarray:
    """(4, len(xi)): a particular solution of EI w'''' + p w'' = q and its derivatives 0..3."""
    if p <= SMALL_P * ei:
        return np.array([q * xi**4 / (24 * ei), q * xi**3 / (6 * ei), q * xi**2 / (2 * ei), q * xi / ei])
    return np.array([q * xi**2 / (2 * p), q * xi / p, q / p * np.ones_like(xi), np.zeros_like(xi)])


def segment_deflection(
    x: np.ndarray,
    edges: np.ndarray,
    support: np.ndarray,
    q: np.ndarray,
    mu: np.ndarray,
    ei: float,
    speed: float,
) -> np.ndarray:
    """Downward deflection at x of a beam over segments [edges[j], edges[j + 1]], clamped at both ends.

    Segment j carries the load q[j] [N/m] and grains of mass mu[j] [kg/m] riding it at ``speed``:
    EI w'''' + mu_j v^2 w'' = q_j (a grain following the belt's shape accelerates upward by
    -v^2 w''). ``support[e]`` marks the edges that are idlers (w = 0 on both sides, w' and w''
    continuous); at the others w, w', w'', w''' are continuous. Closed form on each segment
    (polynomial or trigonometric), its four constants from those conditions (4 M equations).
    """
    n = len(q)
    lengths = np.diff(edges)
    p = mu * speed**2
    a = np.zeros((4 * n, 4 * n))
    rhs = np.zeros(4 * n)
    rows = iter(range(4 * n))

    def put(row: int, j: int, at: float, order: int, sign: float) -> None:
        xi = np.full(1, at)
        a[row, 4 * j : 4 * j + 4] += sign * _basis3(p[j], ei, xi)[:, order, 0]
        rhs[row] -= sign * _particular3(q[j], p[j], ei, xi)[order, 0]

    for order in (0, 1):  # the pulleys: w = 0, slope 0
        put(next(rows), 0, 0.0, order, 1.0)
        put(next(rows), n - 1, lengths[-1], order, 1.0)
    for e in range(1, n):
        if support[e]:
            put(next(rows), e - 1, lengths[e - 1], 0, 1.0)
            put(next(rows), e, 0.0, 0, 1.0)
            orders = (1, 2)
        else:
            orders = (0, 1, 2, 3)
        for order in orders:
            row = next(rows)
            put(row, e - 1, lengths[e - 1], order, 1.0)
            put(row, e, 0.0, order, -1.0)
    coef = np.linalg.solve(a, rhs).reshape(n, 4)
    j = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n - 1)
    xi = x - edges[j]
    out = np.empty_like(x)
    for k in range(n):
        sel = j == k
        out[sel] = coef[k] @ _basis3(p[k], ei, xi[sel])[:, 0] + _particular3(q[k], p[k], ei, xi[sel])[0]
    return out


def landing_x(x: np.ndarray, v: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Where a grain in flight lands on the belt's plane (its centre r above z = 0), along x."""
    h = np.maximum(x[..., 2] - r, 0.0)
    t_fall = (v[..., 2] + np.sqrt(v[..., 2] ** 2 + 2.0 * G * h)) / G
    return x[..., 0] + v[..., 0] * t_fall


def shear_deflection(x: np.ndarray, q: np.ndarray, s: float, kga: float) -> np.ndarray:
    """The Timoshenko shear deflection of each span under its mean load, q_i x (s - x) / (2 kappa G A)."""
    i = np.clip((x // s).astype(int), 0, len(q) - 1)
    xi = x - i * s
    return q[i] * xi * (s - xi) / (2.0 * kga)


def _simpson(y: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Width average of P2 nodal values along a line across the belt (nodes h/2 apart, by y).

    Simpson's rule: exact for the quadratic of each element.
    """
    w = np.ones(len(y))
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return (values * w).sum(axis=-1) / w.sum()


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--steady", type=float, default=0.65, help="start of the steady window [s]")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    src = Path(args.dir)
    out = Path(args.out) if args.out else src
    out.mkdir(parents=True, exist_ok=True)
    with h5py.File(src / "results.h5", "r") as f:
        sc = yaml.safe_load(f.attrs["scene_yaml"])
        t = f["time"][:]
        x = f["particles/position"][:]
        v = f["particles/velocity"][:]
        r = f["particles/radius"][:]
        belt = f["structures/belt"]
        ref = belt["reference_position"][:]
        u = belt["displacement"][:]
        th = f["history/time"][:]
        fh = f["history/belt/contact_force"][:]
        m_in = f["flows/inlets/mass_total"][:, 0]
        m_out = f["flows/outlets/mass_total"][:, 0]
        m_lost = f["flows/boundary/mass_total"][:]
        timings = json.loads(f.attrs.get("timings", "{}"))
        ranks = int(f.attrs.get("mpi_ranks", 1))
    st = sc["structures"][0]
    inlet = sc["dem"]["inlets"][0]
    geo = st["geometry"]
    length, width = geo["u"][0], geo["v"][1]
    x0 = geo["origin"][0]
    speed = st["surface_velocity"][0]
    rate = inlet["mass_rate"]
    box = np.array(inlet["region"]["box"])
    x_feed = 0.5 * (box[0, 0] + box[1, 0])  # where the grains enter, on average
    idlers = sorted({round(0.5 * (b["box"][0][0] + b["box"][1][0]), 9) for b in st["supports"]})
    span = idlers[1] - idlers[0]
    n_spans = len(idlers) - 1
    young, nu, thick = st["material"]["young"], st["material"]["poisson"], st["thickness"]
    ei = young * thick**3 * width / (12.0 * (1.0 - nu**2))
    kga = 5.0 / 6.0 * young / (2.0 * (1.0 + nu)) * width * thick
    rho_p = sc["dem"]["materials"][inlet["material"]]["density"]
    m = 4.0 / 3.0 * np.pi * r**3 * rho_p

    here = np.isfinite(x[..., 0])
    xs = np.where(here, x[..., 0], np.inf)
    on = here & (xs >= x0) & (xs < x0 + length) & (np.abs(np.nan_to_num(x[..., 1])) < width / 2)
    on &= np.nan_to_num(x[..., 2], nan=-1.0) > -0.01
    mass_on = (on * m).sum(axis=1)
    steady = t >= args.steady - 1e-12
    travel = (x0 + length - x_feed) / speed
    m_ref = rate * travel

    # the vertical load: every coupling step's interface force (history) over the window, against
    # the weight of the grains on the belt at the frames in it
    hs = th >= args.steady - 1e-12
    load = -fh[:, 2]
    weight = mass_on * G

    # speed along the belt, away from the feed zone (the first span) and the head edge
    away = on & (xs > idlers[1] + 0.05) & (xs < x0 + length - 0.05)
    vx = np.where(away, np.nan_to_num(v[..., 0]), 0.0)
    vz = np.where(away, np.nan_to_num(v[..., 2]), 0.0)
    n_away = away[steady].sum()
    v_mean = vx[steady].sum() / n_away
    vz_mean = vz[steady].sum() / n_away
    per_grain = vx[steady][away[steady]]

    # the sag: width average of the nodes on each mid-span line, mean over the window
    w_fe = -u[steady, :, 2].mean(axis=0)
    mids = [0.5 * (a + b) for a, b in zip(idlers[:-1], idlers[1:], strict=True)]
    q = np.zeros(n_spans)
    for i in range(n_spans):
        inside = on[steady] & (xs[steady] >= idlers[i]) & (xs[steady] < idlers[i + 1])
        q[i] = (inside * m).sum(axis=1).mean() * G / span

    # the load on the belt in 1 cm bins, mean over the window: a grain riding the belt at its x, its
    # mass riding too; a grain in flight (more than 1.5 mm above the belt's plane and moving
    # vertically faster than 2 cm/s: dropping from the feed, bouncing) at the x where it lands,
    # which is where its weight reaches the belt, as the momentum it brings
    per_span = int(round(span / 0.01))
    edges = x0 + np.linspace(0.0, length, n_spans * per_span + 1)
    support = np.zeros(len(edges), dtype=bool)
    support[::per_span] = True
    xv, vv = np.nan_to_num(x[steady]), np.nan_to_num(v[steady])
    on_s = on[steady]
    riding = on_s & ~((xv[..., 2] - r > 1.5e-3) & (np.abs(vv[..., 2]) > 0.02))
    where = np.where(riding, xv[..., 0], landing_x(xv, vv, r))
    mm = np.broadcast_to(m, on_s.shape)
    width_bin = np.diff(edges)
    q_bin = np.histogram(where[on_s], edges, weights=mm[on_s])[0] * G / width_bin / on_s.shape[0]
    mu_bin = np.histogram(xv[..., 0][riding], edges, weights=mm[riding])[0] / width_bin / on_s.shape[0]
    riding_share = float((riding * mm).sum() / (on_s * mm).sum())

    def closed(xl_: np.ndarray, v_: float) -> np.ndarray:
        w = segment_deflection(xl_, edges - x0, support, q_bin, mu_bin, ei, v_)
        return w + shear_deflection(xl_, q, span, kga)

    sag_fe, sag_ref, sag_static, sag_centre = [], [], [], []
    for xm in mids:
        line = np.abs(ref[:, 0] - xm) < 1e-9
        order = np.argsort(ref[line, 1])
        sag_fe.append(float(_simpson(ref[line, 1][order], w_fe[line][order])))
        sag_centre.append(float(w_fe[line][order][len(order) // 2]))
        sag_ref.append(float(closed(np.array([xm - x0]), speed)[0]))
        sag_static.append(float(closed(np.array([xm - x0]), 0.0)[0]))
    sag_fe, sag_ref, sag_static = np.array(sag_fe), np.array(sag_ref), np.array(sag_static)
    uniform = moving_deflection(np.array(mids) - x0, q, span, ei, speed) + shear_deflection(
        np.array(mids) - x0, q, span, kga
    )

    checks = {
        "steady_window_s": [float(t[steady][0]), float(t[-1])],
        "ranks": ranks,
        "belt": {
            "length_m": length,
            "width_m": width,
            "speed_m_s": speed,
            "idlers_m": idlers,
            "EI_N_m2": ei,
            "kappa_G_A_N": kga,
        },
        "feed": {"mass_rate_kg_s": rate, "x_feed_m": x_feed, "travel_time_s": travel},
        "mass_on_belt": {
            "run_kg": float(mass_on[steady].mean()),
            "feed_x_travel_kg": m_ref,
            "ratio": float(mass_on[steady].mean() / m_ref),
            "std_over_mean": float(mass_on[steady].std() / mass_on[steady].mean()),
            "tolerance": TOL["mass"],
        },
        "load": {
            "run_N": float(load[hs].mean()),
            "weight_on_belt_N": float(weight[steady].mean()),
            "ratio": float(load[hs].mean() / weight[steady].mean()),
            "tolerance": TOL["load"],
        },
        "speed": {
            "mean_vx_m_s": float(v_mean),
            "belt_m_s": speed,
            "ratio": float(v_mean / speed),
            "mean_vz_m_s": float(vz_mean),
            "grain_frames": int(n_away),
            "vx_percentiles_1_50_99": [float(p) for p in np.percentile(per_grain, [1, 50, 99])],
            "tolerance": TOL["speed"],
        },
        "sag": {
            "span_load_N_m": q.tolist(),
            "riding_share_of_weight": riding_share,
            "mid_span_x_m": mids,
            "run_m": sag_fe.tolist(),
            "centre_line_m": sag_centre,
            "closed_form_m": sag_ref.tolist(),
            "ratio": (sag_fe / sag_ref).tolist(),
            "static_closed_form_m": sag_static.tolist(),
            "uniform_span_load_closed_form_m": uniform.tolist(),
            "ratio_to_static": (sag_fe / sag_static).tolist(),
            "worst": float(np.max(np.abs(sag_fe / sag_ref - 1))),
            "tolerance": TOL["sag"],
        },
        "flows_at_end_kg": {
            "in": float(m_in[-1]),
            "out": float(m_out[-1]),
            "boundary": float(m_lost[-1]),
            "on_belt": float(mass_on[-1]),
        },
        "timings_s": timings,
    }
    checks["passed"] = {
        "mass": abs(checks["mass_on_belt"]["ratio"] - 1) <= TOL["mass"],
        "load": abs(checks["load"]["ratio"] - 1) <= TOL["load"],
        "speed": abs(checks["speed"]["ratio"] - 1) <= TOL["speed"],
        "sag": checks["sag"]["worst"] <= TOL["sag"],
    }
    (out / "checks.json").write_text(json.dumps(checks, indent=2) + "\n")
    print(json.dumps({k: checks[k] for k in ("mass_on_belt", "load", "speed", "sag", "passed")}, indent=2))

    fig, ax = plt.subplots(2, 1, figsize=(7.5, 6.4), sharex=True)
    ax[0].plot(t, 1e3 * mass_on, lw=1.2, label="mass on the belt (run)")
    ax[0].plot(t, 1e3 * (m_in - m_out - m_lost), lw=0.8, color="0.5", label="inserted - removed")
    ax[0].plot(t, 1e3 * np.minimum(rate * t, m_ref), "k:", lw=1.0, label="feed x t")
    ax[0].axhline(1e3 * m_ref, color="k", ls="--", lw=1.0, label=f"feed x travel time = {1e3 * m_ref:.1f} g")
    ax[0].axvspan(args.steady, t[-1], color="0.92", zorder=-1)
    ax[0].set_ylabel("mass [g]")
    ax[0].legend(loc="lower right", fontsize=8)
    ax[0].set_title(
        f"steady window (grey): mass / (feed x L/v) = {checks['mass_on_belt']['ratio']:.4f}, "
        f"load / weight = {checks['load']['ratio']:.4f}",
        fontsize=9,
    )
    ax[1].plot(th, load, lw=0.4, color="C0", alpha=0.6, label="vertical load on the belt (every step)")
    k = max(1, int(round(0.05 / (th[1] - th[0]))))  # a 50 ms running mean
    ax[1].plot(
        th[k - 1 :],
        np.convolve(load, np.ones(k) / k, mode="valid"),
        color="C3",
        lw=1.2,
        label="the same, 50 ms running mean",
    )
    ax[1].plot(t, weight, "k--", lw=1.2, label="weight of the grains on the belt")
    ax[1].axvspan(args.steady, t[-1], color="0.92", zorder=-1)
    ax[1].set_ylim(0, 1.6 * max(weight.max(), 1e-12))
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("force [N]")
    ax[1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "mass.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    xl = np.linspace(0.0, length, 1201)
    ax.plot(
        x0 + xl,
        1e3 * closed(xl, speed),
        "k--",
        lw=1.2,
        label="continuous beam under the moving grains (closed form)",
    )
    ax.plot(x0 + xl, 1e3 * closed(xl, 0.0), "k:", lw=1.0, label="the same grains at rest (static beam)")
    centre = np.abs(ref[:, 1]) < 1e-9
    order = np.argsort(ref[centre, 0])
    ax.plot(ref[centre, 0][order], 1e3 * w_fe[centre][order], color="C1", lw=0.8, label="belt, centre line")
    lines = np.unique(np.round(ref[:, 0], 9))
    avg = []
    for xl_ in lines:
        sel = np.abs(ref[:, 0] - xl_) < 1e-9
        o = np.argsort(ref[sel, 1])
        avg.append(_simpson(ref[sel, 1][o], w_fe[sel][o]))
    ax.plot(lines, 1e3 * np.array(avg), color="C0", lw=1.4, label="belt, width average (FE)")
    ax.plot(idlers, np.zeros(len(idlers)), "k^", ms=7, label="idlers / pulleys")
    ax.invert_yaxis()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("sag (down) [mm]")
    ratios = ", ".join(f"{r_:.3f}" for r_ in sag_fe / sag_ref)
    ax.set_title(f"mean sag over the steady window; mid-span FE / closed form per span: {ratios}", fontsize=9)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "sag.png", dpi=120)
    plt.close(fig)

    times = [0.1, 0.3, 0.55, float(t[-1])]
    stretch = 4.0
    fig, axes = plt.subplots(len(times) + 1, 1, figsize=(11.0, 1.9 * len(times) + 2.2), layout="constrained")
    for a, time in zip(axes[:-1], times, strict=True):
        i = int(np.argmin(np.abs(t - time)))
        o = np.argsort(ref[centre, 0])
        a.plot(ref[centre, 0][o], u[i, centre, 2][o], "b-", lw=1.2)
        a.plot(idlers, np.full(len(idlers), -0.0035), "k^", ms=6)
        ok = here[i]
        a.scatter(
            x[i, ok, 0],
            x[i, ok, 2],
            s=6,
            c=np.clip(v[i, ok, 0], 0.9, 1.1),
            cmap="coolwarm",
            vmin=0.9,
            vmax=1.1,
        )
        a.add_patch(
            plt.Rectangle(
                (box[0, 0], box[0, 2]),
                box[1, 0] - box[0, 0],
                box[1, 2] - box[0, 2],
                fill=False,
                ec="g",
                lw=0.8,
            )
        )
        a.set_xlim(-0.02, 0.70)
        a.set_ylim(-0.012, 0.025)
        a.set_aspect(stretch)
        a.set_ylabel("z [m]")
        a.set_title(
            f"t = {t[i]:.3g} s: {int(on[i].sum())} grains on the belt, {1e3 * mass_on[i]:.1f} g", fontsize=9
        )
    a = axes[-1]
    i = len(t) - 1
    ok = here[i]
    sc_ = a.scatter(
        x[i, ok, 0], x[i, ok, 1], s=6, c=np.clip(v[i, ok, 0], 0.9, 1.1), cmap="coolwarm", vmin=0.9, vmax=1.1
    )
    a.add_patch(plt.Rectangle((x0, -width / 2), length, width, fill=False, ec="b", lw=1.0))
    for xi_ in idlers:
        a.plot([xi_, xi_], [-width / 2, width / 2], "k-", lw=0.6)
    a.set_xlim(-0.02, 0.70)
    a.set_aspect("equal")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_title(f"t = {t[i]:.3g} s from above (belt outline, idler lines)", fontsize=9)
    fig.colorbar(sc_, ax=axes, shrink=0.5, label="grain speed along x [m/s]")
    fig.suptitle(
        f"side views (belt centre line, vertical scale x {stretch:g}; feed box green) "
        "and the top view at the end",
        fontsize=10,
    )
    fig.savefig(out / "snapshots.png", dpi=120, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    main()
