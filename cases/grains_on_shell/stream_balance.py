# SPDX-License-Identifier: GPL-3.0-or-later
"""The load on the chute against the weight of the grains on it, from a stream run's results.h5.

Used by ``make_stream_figures.py`` and ``tests/case62/test_case62_stream.py``
(README.md, "Case 6.2 with a stream").

Between two frames k and k+1 (interval dt_k) every grain i obeys, exactly in the DEM's
velocity Verlet (no drag here),

    m_i (v_i(k+1) - v_i(k)) = m_i g dt_k + J_i,

J_i the impulse of its contacts. Summed over the set S_k of the grains that can touch the chute
in the interval (centre in a box about it, present at both frames), the grain-grain impulses
cancel and the chute's reaction remains:

    J_chute(k) = sum_{S_k} m_i (g dt_k - (v_i(k+1) - v_i(k)))                         (1)

J_chute the impulse the grains give the chute, the sum over the interval's coupling steps of
``/history/chute/contact_force`` times dt (the DEM's impulse-averaged load of each step). A
grain in free flight over the interval (in the stream falling from the inlet, or hopping) adds
exactly zero to (1); a grain whose velocity a contact changed is *carried*. So

    F_chute(k) = J_chute(k) / dt_k = W_on(k) - dP_on(k) / dt_k                           (2)

with W_on the weight and P_on the momentum of the grains *on the chute* in the interval: those
between their first landing (the first interval in which a contact changed their velocity) and
their last leaving (over the free end, or over a rim), including the hops between (a hop's
free flight adds m g to both terms). So (2) reads "the load is the weight of the grains on the chute, less the
rate of change of their momentum", to round-off; its only error is a contact between a grain in
the box and one outside it (a grain just gone over the free end touching the one behind it),
which the box's margin makes small.

In a steady stream the mean of dP_on/dt is what the grains bring minus what they take away:
each enters with its landing velocity and leaves with its leaving velocity, so over a window T

    <F_chute> = <W_on> + (1/T) sum m v_land - (1/T) sum m v_leave - (P_on(t2) - P_on(t1)) / T  (3)

the sums over the grains landing and leaving in the window. Along the trough's normal the
leavers carry little (they roll off along the chute), so the normal load exceeds the normal
weight by the stream's impact, mdot <v_land,n>; downhill the chute takes the weight's component
less the momentum the grains gain, mdot (<v_leave> - <v_land>).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

__all__ = ["Balance", "balance", "window"]

FREE = 1e-6  # relative: |dv - g dt| below this of |g| dt is free flight (round-off is ~1e-13)


@dataclass
class Balance:
    """Per frame interval k (arrays of length n - 1) and per grain; SI units, vectors (.., 3)."""

    t: np.ndarray  # the intervals' mid-times [s]
    dt: np.ndarray  # their lengths [s]
    load: np.ndarray  # F_chute(k): mean force of the grains on the chute over the interval [N]
    weight_on: np.ndarray  # W_on(k) [N]
    momentum_rate: np.ndarray  # dP_on/dt: sum over C_k of m dv / dt [N]
    residual: np.ndarray  # J_chute - right side of (1), over dt [N]
    n_on: np.ndarray  # grains on the chute (first landing to last leaving)
    n_carried: np.ndarray  # of them, those a contact touched in the interval
    n_box: np.ndarray  # |S_k|
    gravity: np.ndarray  # (3,)
    mass: np.ndarray  # (p,) every reserved grain's mass [kg]
    on: np.ndarray  # (n - 1, p) bool: on the chute in interval k
    first: np.ndarray  # (p,) each grain's first landing interval (n - 1: never)
    last: np.ndarray  # (p,) its last interval on the chute (-1: never)
    v: np.ndarray  # (n, p, 3) the frames' velocities
    x_leave: np.ndarray  # (p, 3) each grain's position at the start of its last interval on the chute
    frame_t: np.ndarray  # (n,) the frames' times


def balance(out: Path, density: float, box: tuple[tuple[float, ...], tuple[float, ...]],
            structure: str = "chute") -> Balance:
    """The balance (1)-(2) of the run in ``out`` over every frame interval.

    ``box``: [lo, hi] of the centres counted in S_k (it must hold every grain that can touch the
    chute within a frame interval, and the outlets must lie farther than a frame's travel).
    """
    with h5py.File(Path(out) / "results.h5", "r") as f:
        t = f["time"][:]
        x = f["particles/position"][:]
        v = f["particles/velocity"][:]
        r = f["particles/radius"][:]
        g = _gravity(f)
        th = f["history/time"][:]
        fh = f[f"history/{structure}/contact_force"][:]
    m = density * 4.0 / 3.0 * np.pi * r**3
    lo, hi = np.asarray(box[0]), np.asarray(box[1])
    present = np.all(np.isfinite(x), axis=2)
    inside = present & np.all((x >= lo) & (x <= hi), axis=2)
    s = inside[:-1] & present[1:]
    dt = np.diff(t)
    dv = np.where(s[..., None], v[1:] - v[:-1], 0.0)
    excess = dv - g[None, None, :] * dt[:, None, None]
    carried = s & (np.linalg.norm(excess, axis=2) > FREE * np.linalg.norm(g) * dt[:, None])
    ever = carried.any(axis=0)
    first = np.where(ever, np.argmax(carried, axis=0), len(dt))
    last = np.where(ever, len(dt) - 1 - np.argmax(carried[::-1], axis=0), -1)
    last[ever & s[-1]] = len(dt) - 1  # still in the box at the end: on the chute to the end
    k = np.arange(len(dt))[:, None]
    on = s & (k >= first[None, :]) & (k <= last[None, :])
    # the impulse on the chute over each interval: the history rows with t_k < t_j <= t_{k+1}
    step = np.median(np.diff(th))
    cum = np.concatenate([np.zeros((1, 3)), np.cumsum(fh, axis=0) * step])
    idx = np.searchsorted(th, t + 1e-6 * step, side="right")  # rows up to and including t_k
    impulse = cum[idx[1:]] - cum[idx[:-1]]
    rhs = np.einsum("p,kpc->kc", m, np.where(s[..., None], -excess, 0.0))
    weight_on = np.einsum("p,kp->k", m, on)[:, None] * g[None, :]
    mom = np.einsum("p,kpc->kc", m, np.where(on[..., None], dv, 0.0)) / dt[:, None]
    return Balance(
        t=0.5 * (t[1:] + t[:-1]), dt=dt, load=impulse / dt[:, None], weight_on=weight_on,
        momentum_rate=mom, residual=(impulse - rhs) / dt[:, None], n_on=on.sum(axis=1),
        n_carried=carried.sum(axis=1), n_box=s.sum(axis=1), gravity=g, mass=m, on=on, first=first,
        last=last, v=v, frame_t=t, x_leave=x[np.maximum(last, 0), np.arange(len(r))],
    )


def _gravity(f: h5py.File) -> np.ndarray:
    """The run's gravity, from the scene it stored (``scene_yaml``, the scene as run)."""
    import yaml

    return np.asarray(yaml.safe_load(f.attrs["scene_yaml"])["dem"]["gravity"], dtype=float)


@dataclass
class Window:
    """Means over a window [t1, t2] of the balance, and the terms of (3) (vectors [N])."""

    t1: float
    t2: float
    load: np.ndarray  # <F_chute>
    weight_on: np.ndarray  # <W_on>
    momentum_rate: np.ndarray  # <dP_on/dt>
    load_sem: np.ndarray  # standard error of <F_chute> from block means
    weight_sem: np.ndarray
    residual_max: float  # max over the intervals of |residual| / |W_on| (the exactness of (1))
    influx: np.ndarray  # (1/T) sum m v_land over the grains landing in the window
    outflux: np.ndarray  # (1/T) sum m v_leave over the grains leaving in it
    storage: np.ndarray  # (P_on(t2) - P_on(t1)) / T
    landings: int
    leavings: int
    leavings_tip: int  # of them, over the free end (the others over a rim or the clamped end)
    mass_rate: float  # [kg/s] the mass landing per unit time
    n_on: float  # <grains on the chute>
    stay_time: float  # mean time from landing to leaving of the grains landing in the window [s]
    stays: int  # how many grains that mean is over
    unfinished: int  # grains landing in the window still on the chute at the run's end (biases it)


def window(b: Balance, t1: float, t2: float, blocks: int = 10, tip_x: float = 0.148) -> Window:
    """The means of :func:`balance` over the intervals inside [t1, t2] and the terms of (3).

    A grain's stay telescopes: the sum over its intervals of m dv is m v(leaving) - m v(landing),
    so <dP_on/dt> = outflux - influx + storage exactly (checked here).
    """
    k = np.flatnonzero((b.t > t1) & (b.t < t2))
    T = float(b.dt[k].sum())
    wts = b.dt[k][:, None] / T

    def mean(a: np.ndarray) -> np.ndarray:
        return (a[k] * wts).sum(axis=0)

    def sem(a: np.ndarray) -> np.ndarray:
        parts = np.array_split(k, blocks)
        means = np.array([np.average(a[p], axis=0, weights=b.dt[p]) for p in parts])
        return means.std(axis=0, ddof=1) / np.sqrt(blocks)

    c, first, last = b.on, b.first, b.last
    in_w = (b.t > t1) & (b.t < t2)
    lands = (first < len(b.t)) & in_w[np.minimum(first, len(b.t) - 1)]
    leaves = (last >= 0) & (last < len(b.t) - 1) & in_w[np.maximum(last, 0)]
    influx = np.einsum("p,pc->c", b.mass[lands], b.v[first[lands], lands]) / T
    outflux = np.einsum("p,pc->c", b.mass[leaves], b.v[last[leaves] + 1, leaves]) / T
    k1, k2 = k[0], k[-1]
    before = c[k1] & (first < k1)  # on the chute as the window opens
    after = c[k2] & ~(leaves & (last == k2))  # still on it as it closes
    storage = (np.einsum("p,pc->c", b.mass[after], b.v[k2 + 1, after])
               - np.einsum("p,pc->c", b.mass[before], b.v[k1, before])) / T
    mom = mean(b.momentum_rate)
    assert np.allclose(mom, outflux - influx + storage, rtol=1e-9, atol=1e-12 * np.abs(mom).max()), (
        mom, outflux - influx + storage)
    done = lands & (last < len(b.t) - 1)  # landed in the window and left before the run's end
    tip = leaves & (b.x_leave[:, 0] > tip_x)
    frame = float(np.median(b.dt))
    wn = np.linalg.norm(b.weight_on[k], axis=1)
    return Window(
        t1=t1, t2=t2, load=mean(b.load), weight_on=mean(b.weight_on), momentum_rate=mom,
        load_sem=sem(b.load), weight_sem=sem(b.weight_on),
        residual_max=float(np.max(np.linalg.norm(b.residual[k], axis=1) / np.maximum(wn, 1e-30))),
        influx=influx, outflux=outflux, storage=storage, landings=int(lands.sum()),
        leavings=int(leaves.sum()), leavings_tip=int(tip.sum()), mass_rate=float(b.mass[lands].sum()) / T,
        n_on=float(mean(b.n_on[:, None].astype(float))[0]),
        stay_time=float((last[done] + 1 - first[done]).mean() * frame) if done.any() else float("nan"),
        stays=int(done.sum()), unfinished=int((lands & ~done).sum()),
    )
