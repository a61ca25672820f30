# SPDX-License-Identifier: GPL-3.0-or-later
"""The coupling manager's options from a scene's ``coupling`` section."""

from __future__ import annotations

import numpy as np

from gipsy_cosim.coupling import CouplingOptions
from gipsy_cosim.scene import Scene

__all__ = ["coupling_options"]


def coupling_options(scene: Scene, dem_interpolates: bool = False) -> CouplingOptions:
    """The :class:`~gipsy_cosim.coupling.CouplingOptions` of ``scene``.

    ``dem_interpolates``: the DEM engine moves written surfaces linearly over its own steps.
    """
    c = scene.coupling
    mr = c.multirate
    g = float(np.linalg.norm(scene.dem.gravity)) if scene.dem is not None else 0.0
    return CouplingOptions(
        multirate=1 if mr is None else mr.max_ratio,
        multirate_safety=2.0 if mr is None else mr.safety,
        gravity=g,
        dem_interpolates=dem_interpolates,
        substeps=c.substeps,
        iterations=c.iterations,
        tolerance=c.tolerance,
        relaxation=c.relaxation.method,
        factor=c.relaxation.factor,
        max_factor=c.relaxation.max_factor,
        reuse=c.relaxation.reuse,
        qn_filter=c.relaxation.filter,
        qn_epsilon=c.relaxation.epsilon,
        predictor=c.relaxation.predictor,
        sleep=c.sleep,
    )
