# SPDX-License-Identifier: GPL-3.0-or-later
"""The particle flows' books in ``results.h5`` (a scene with ``dem.inlets`` or ``dem.outlets``).

One row per output frame (n frames, I inlets, O outlets)::

    /flows/inlets/count, mass              (n, I)  inserted during the output interval ending at the frame
    /flows/inlets/count_total, mass_total  (n, I)  inserted since the start
    /flows/outlets/count, mass             (n, O)  removed by each outlet during the interval
    /flows/outlets/count_total, mass_total (n, O)
    /flows/boundary/count, mass            (n,)    lost through the domain's boundary during the interval
    /flows/boundary/count_total, mass_total (n,)
    /flows/particles                       (n,)    particles in the domain at the frame

Masses in kg, counts as numbers (float64); a scene without inlets (outlets) has no
``/flows/inlets`` (``/flows/outlets``). The first frame's interval is empty (zeros). The rows
are cut with the other frames on a restart (their first axis is the frames' axis).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["write_flows"]


def _series(g: Any, name: str, width: int | None, unit: str) -> Any:
    if name in g:
        return g[name]
    shape, maxshape = ((0,), (None,)) if width is None else ((0, width), (None, width))
    ds = g.create_dataset(name, shape=shape, maxshape=maxshape, dtype="f8", chunks=(256, *shape[1:]))
    ds.attrs["units"] = unit
    return ds


def _append(ds: Any, total: np.ndarray, interval_ds: Any) -> None:
    n = ds.shape[0]
    prev = ds[n - 1] if n else np.zeros_like(total)
    for d, value in ((ds, total), (interval_ds, total - prev if n else np.zeros_like(total))):
        d.resize(n + 1, axis=0)
        d[n] = value


def write_flows(writer: Any, dem: Any, present: int) -> None:
    """Append the books of ``dem.flows`` (if it has any inlet or outlet) for this frame (rank 0 writes)."""
    flows = getattr(dem, "flows", None)
    if flows is None or not flows.active or writer.rank != 0 or writer.h5 is None:
        return
    fig = flows.figures()
    f = writer.h5
    root = f.require_group("flows")
    n_in, n_out = len(fig["in_count"]), len(fig["out_count"]) - 1
    for group, width, count, mass in (
        ("inlets", n_in, fig["in_count"], fig["in_mass"]),
        ("outlets", n_out, fig["out_count"][:-1], fig["out_mass"][:-1]),
        ("boundary", None, fig["out_count"][-1], fig["out_mass"][-1]),
    ):
        if width == 0:  # no inlet, or no outlet: no group
            continue
        g = root.require_group(group)
        for key, value, unit in (("count", count, "1"), ("mass", mass, "kg")):
            total = _series(g, f"{key}_total", width, unit)
            interval = _series(g, key, width, unit)
            _append(total, np.asarray(value, dtype=float), interval)
    ds = _series(root, "particles", None, "1")
    ds.resize(ds.shape[0] + 1, axis=0)
    ds[-1] = float(present)
    f.flush()
