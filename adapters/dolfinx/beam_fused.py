# SPDX-License-Identifier: GPL-3.0-or-later
"""A bound beam's step split for the manager's chunked step (:mod:`gipsy_cosim.fused`).

:meth:`BeamStructure.advance_bound <gipsy_dolfinx.beam_structure.BeamStructure.advance_bound>`
is: take the bound loads into the point loads (:meth:`.beam_bound.BoundSurface.take_loads`), solve
the step (``BeamModel.step``, already compiled where it applies), put the state into the bound
arrays through the point maps (:class:`.beam_bound.PointMap`). :func:`fused_surface` hands the
manager's C loop the first and the last as data (the load targets and the impulse weight; the
maps' CSR arrays and the state arrays they read), and the solve as the one Python call left per
step. Offered on one rank only (the maps need every point on it), for the beam of
:class:`~.beam_structure.BeamStructure` itself (``model: auto`` switches models between steps).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gipsy_cosim.fused_parts import FusedSurface
from gipsy_dolfinx.mean_loads import impulse_weight

__all__ = ["fused_surface"]


def fused_surface(structure: Any, plain: bool) -> FusedSurface | None:
    """The split step of a bound beam (``plain``: its class steps as BeamStructure does), or None."""
    b = structure._bound
    if b is None or b.reader is None or not plain:
        return None
    m = structure._ensure()
    m.initialize()
    r = b.reader
    g = impulse_weight(m.integrator) if structure.interface_loads == "mean" else None
    mean = g is not None
    if (b.moment is None) != (b.w is None):
        return None  # spins without moments or moments without spins: not what the C loop covers

    def prepare(dt: float) -> None:
        m.set_dt(dt)
        m.initialize()

    def arrays() -> tuple[np.ndarray, np.ndarray]:
        _, disp, _, vel = r._views(m)
        return disp, vel

    disp, vel = arrays()
    if disp.shape[0] < r.disp.size or vel.shape[0] < r.disp.size or vel.shape[0] < r.spin.size:
        return None
    return FusedSurface(
        prepare=prepare,
        step=m.step,
        current=lambda: structure._bound is b and structure.model is m,
        arrays=arrays,
        load_force=m.contact.force,
        load_moment=m.contact.moment if b.moment is not None else None,
        mean=mean,
        keep=-(1.0 - g) / g if mean else 0.0,
        gamma=g if mean else 1.0,
        d_ptr=r.disp.indptr,
        d_col=r.disp.columns,
        d_val=r.disp.data,
        s_ptr=r.spin.indptr,
        s_col=r.spin.columns,
        s_val=r.spin.data,
        reference=np.ascontiguousarray(r.reference, dtype=np.float64),
    )
