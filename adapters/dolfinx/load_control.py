# SPDX-License-Identifier: GPL-3.0-or-later
"""How a static structure follows its load path: the settings and the integrator they choose.

``scheme: static`` with ``control: {method: load}`` (default) is load stepping with automatic
sub-step cutting and growth (:class:`~.integrators.QuasiStatic`); ``method: arc_length`` is
Crisfield's arc-length path following (:class:`~.arc_length.ArcLength`). Both beam and shell map
the scene's ``integrator.control`` onto :class:`LoadControlSpec` and build with :func:`make_static`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from gipsy_cosim.errors import ConfigError
from gipsy_dolfinx.newton import NewtonOptions

__all__ = ["LoadControlSpec", "control_spec", "make_static"]


@dataclass(frozen=True)
class LoadControlSpec:
    """``integrator.control`` (see :class:`gipsy_cosim.scene.LoadControl` for the meanings)."""

    method: Literal["load", "arc_length"] = "load"
    max_cutbacks: int = 8
    grow_after: int = 3
    easy_iterations: int = 5
    initial: float = 0.1
    shape: Literal["cylindrical", "spherical"] = "cylindrical"
    max_ratio: float = 4.0

    def __post_init__(self) -> None:
        where = "integrator.control"
        if self.method not in ("load", "arc_length"):
            raise ConfigError(f"given {self.method!r}, expected load or arc_length", f"{where}.method")
        for name, low in (("max_cutbacks", 0), ("grow_after", 1), ("easy_iterations", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ConfigError(f"given {v!r}, expected an integer >= {low}", f"{where}.{name}")
        if not (isinstance(self.initial, int | float) and math.isfinite(self.initial) and self.initial > 0):
            raise ConfigError(f"given {self.initial!r}, expected a number > 0", f"{where}.initial")
        if not (isinstance(self.max_ratio, int | float) and self.max_ratio >= 1):
            raise ConfigError(f"given {self.max_ratio!r}, expected a number >= 1", f"{where}.max_ratio")


def control_spec(st: Any) -> LoadControlSpec | None:
    """The spec of a scene structure's ``integrator.control`` (None unless ``scheme: static``)."""
    if st.integrator.scheme != "static":
        return None
    c = st.integrator.control
    return LoadControlSpec(method=c.method, max_cutbacks=c.max_cutbacks, grow_after=c.grow_after,
                           easy_iterations=c.easy_iterations, initial=c.initial, shape=c.shape,
                           max_ratio=c.max_ratio)


def reported_load_factor(integrator: Any, control: LoadControlSpec | None) -> float | None:
    """The load factor a structure reports in its nodes.

    The integrator's; before the first step of a path-following run 0.0 (so that the output makes its
    ``load_factor`` dataset at the first frame); None for the schemes without one.
    """
    if integrator is not None:
        return integrator.load_factor
    return 0.0 if getattr(control, "method", None) == "arc_length" else None


def make_static(model: Any, dt: float, solver: str, options: NewtonOptions, control: LoadControlSpec | None):
    """The static integrator of ``control`` (None: fixed load steps, no cutting)."""
    from gipsy_dolfinx.integrators import QuasiStatic

    c = control or LoadControlSpec(max_cutbacks=0)
    if c.method == "arc_length":
        from gipsy_dolfinx.arc_length import ArcLength

        if solver == "linear":
            raise ConfigError(
                "given control.method arc_length with a linear model, expected model: nonlinear "
                "(a linear path has no limit point to follow)",
                "integrator.control.method",
            )
        return ArcLength(model, dt, options=options, shape=c.shape, initial=c.initial,
                         max_cutbacks=c.max_cutbacks, grow_after=c.grow_after,
                         easy_iterations=c.easy_iterations, max_ratio=c.max_ratio)
    return QuasiStatic(model, dt, solver=solver, options=options, max_cutbacks=c.max_cutbacks,
                       grow_after=c.grow_after, easy_iterations=c.easy_iterations)
