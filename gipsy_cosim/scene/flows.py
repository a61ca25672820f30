# SPDX-License-Identifier: GPL-3.0-or-later
"""``dem.inlets`` and ``dem.outlets``: particles entering and leaving the domain during a run.

An inlet inserts spheres of one material at a ``rate`` (particles per second) or ``mass_rate``
(kg per second), exactly one, with ``velocity``, from ``start`` to ``stop`` (default 0 and
``time.end``). Its ``region`` is a ``box`` (the spheres are placed inside it), a ``disc`` or a
``rectangle`` in a plane with its ``normal`` along x, y or z (placed in a layer one lattice cell
thick on the normal's side of the face). An outlet is a ``box``: every particle whose centre is
in it at the end of a coupling step is removed (and counted) before the next step.
How the engine places and counts them: :mod:`gipsy_liggghts.inlets`, docs/scenes_and_results.md.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import Field, field_validator, model_validator

from gipsy_cosim.scene.base import SizeDistribution, Strict, _check_box
from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.types import Box, Duration, Length, Name, NoBool, NonNegative, Positive, Vec3

__all__ = ["Disc", "Rectangle", "InletRegion", "Inlet", "Outlet", "check_flows", "axis_of"]


def axis_of(normal: Vec3) -> tuple[int, float]:
    """(axis 0..2, sign) of a unit normal along x, y or z; ValueError otherwise."""
    n = math.sqrt(sum(c * c for c in normal))
    if n == 0.0:
        raise ValueError("given normal [0, 0, 0], expected a unit vector along x, y or z")
    k = max(range(3), key=lambda i: abs(normal[i]))
    if not math.isclose(abs(normal[k]) / n, 1.0, rel_tol=0.0, abs_tol=1e-12):
        raise ValueError(f"given normal {list(normal)}, expected a normal along x, y or z (e.g. [0, 0, -1])")
    return k, math.copysign(1.0, normal[k])


class Disc(Strict):
    """A disc of ``radius`` about ``center`` in the plane normal to ``normal`` (x, y or z)."""

    center: Vec3
    radius: Length
    normal: Vec3

    @field_validator("normal")
    @classmethod
    def _normal(cls, v: Vec3) -> Vec3:
        axis_of(v)
        return v


class Rectangle(Strict):
    """A rectangle about ``center`` normal to ``normal``; ``size``: its edges along the other two axes."""

    center: Vec3
    size: tuple[Length, Length]
    normal: Vec3

    @field_validator("normal")
    @classmethod
    def _normal(cls, v: Vec3) -> Vec3:
        axis_of(v)
        return v


class InletRegion(Strict):
    """``box``, ``disc`` or ``rectangle``: exactly one."""

    box: Box | None = None
    disc: Disc | None = None
    rectangle: Rectangle | None = None

    @model_validator(mode="after")
    def _one(self) -> InletRegion:
        given = [k for k in ("box", "disc", "rectangle") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"given {given or 'none'}, expected exactly one of box, disc, rectangle")
        if self.box is not None:
            _check_box(self.box, "box")
        return self


class Inlet(Strict):
    """``dem.inlets[i]``: a stream of new particles (module docstring)."""

    region: InletRegion
    material: Name
    radius: Length | None = None
    distribution: SizeDistribution | None = None
    rate: Positive | None = None  # particles per second
    mass_rate: Positive | None = None  # kg per second
    velocity: Vec3
    start: NonNegative = 0.0
    stop: Duration | None = None  # default time.end
    seed: Annotated[int, NoBool, Field(ge=1, lt=2**31)] = 12345

    @model_validator(mode="after")
    def _exactly_one(self) -> Inlet:
        if (self.radius is None) == (self.distribution is None):
            raise ValueError("given both or neither of radius and distribution, expected exactly one")
        if (self.rate is None) == (self.mass_rate is None):
            raise ValueError(
                "given both or neither of rate (particles/s) and mass_rate (kg/s), expected exactly one"
            )
        if self.stop is not None and self.stop <= self.start:
            raise SceneError(
                "stop", f"given stop {self.stop:g} s <= start {self.start:g} s, expected stop > start"
            )
        return self

    @property
    def max_radius(self) -> float:
        """The largest radius of the inlet's spheres [m]."""
        return self.radius if self.radius is not None else self.distribution.max  # type: ignore[union-attr]


class Outlet(Strict):
    """``dem.outlets[i]``: an axis-aligned box that removes the particles whose centres enter it."""

    box: Box

    @field_validator("box")
    @classmethod
    def _box(cls, v: Box) -> Box:
        return _check_box(v, "box")


def _overlap(a: tuple, b: tuple) -> bool:
    return all(a[0][k] < b[1][k] and b[0][k] < a[1][k] for k in range(3))


def check_flows(scene: Any) -> None:
    """Cross-section checks of the inlets and outlets (material, times, domain, multirate)."""
    d = scene.dem
    if d is None or (not d.inlets and not d.outlets):
        return
    end = scene.time.end
    dom = d.domain
    for i, inlet in enumerate(d.inlets):
        where = f"dem.inlets[{i}]"
        if inlet.material not in d.materials:
            raise SceneError(
                f"{where}.material",
                f"given {inlet.material!r}, expected one of the materials {sorted(d.materials)}",
            )
        if inlet.start >= end:
            raise SceneError(
                f"{where}.start", f"given {inlet.start:g} s, expected a time before time.end = {end:g} s"
            )
        if scene.coupling.multirate is not None:
            raise SceneError(
                "coupling.multirate",
                "given multirate with dem.inlets, expected no multirate (its macro-steps freeze the "
                "structures while particles may be inserted next to them)",
            )
    for j, out in enumerate(d.outlets):
        if not _overlap(out.box, dom):
            raise SceneError(
                f"dem.outlets[{j}].box",
                f"given {[list(c) for c in out.box]}, expected a box that overlaps dem.domain "
                f"{[list(c) for c in dom]}",
            )
