# SPDX-License-Identifier: GPL-3.0-or-later
"""The annotated value types of the scene schema: names, physical quantities, vectors and boxes.

Each quantity is a finite float (``true``/``false`` refused, not read as 1/0) with its range; the
magnitude of every physical value lies in [:data:`TINY`, :data:`HUGE`] (or is 0 where 0 is
allowed), so that the products and quotients derived from a few of them (masses from radius and
density, stiffness over mass, end time over time step) stay finite and normal floats. The
name says what it is and the comment its unit, so that a model's field reads like the scene
documentation (``radius: Length``, ``dt: Duration``). All are plain ``float`` to the code that
uses a validated scene.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, Field

from gipsy_cosim.errors import quote

__all__ = [
    "TINY",
    "HUGE",
    "MAX_NAME",
    "NAME_PATTERN",
    "Name",
    "NoBool",
    "Real",
    "Positive",
    "NonNegative",
    "Length",
    "Duration",
    "Density",
    "Modulus",
    "Stiffness",
    "Vec3",
    "Box",
    "short",
]

#: Longest name of a material or structure (LIGGGHTS ids are built from them).
MAX_NAME = 32
NAME_PATTERN = rf"^[A-Za-z][A-Za-z0-9_]{{0,{MAX_NAME - 1}}}$"


def short(v: Any) -> str:
    """``repr(v)``, escaped and cut to 60 characters for an error message (never a huge repr)."""
    return quote(v)


def _no_bool(v: Any) -> Any:
    if isinstance(v, bool):
        raise ValueError(f"given {str(v).lower()}, expected a number")
    return v


#: Refuses ``true``/``false`` where a number is expected (pydantic would read them as 1 and 0).
NoBool = BeforeValidator(_no_bool)

#: Smallest magnitude of a non-zero physical value (SI units).
TINY = 1e-30
#: Largest magnitude of a physical value (SI units).
HUGE = 1e30


def _sane(v: float) -> float:
    if v != 0.0 and not TINY <= abs(v) <= HUGE:
        raise ValueError(
            f"given {v:g}, expected a magnitude between {TINY:g} and {HUGE:g} (or 0 where 0 is allowed), "
            "in SI units"
        )
    return v


#: The magnitude window [TINY, HUGE] of every physical value.
Sane = AfterValidator(_sane)

#: A material, structure or mesh-group name: a letter, then letters, digits or ``_`` (no user string
#: can carry a LIGGGHTS command).
Name = Annotated[str, Field(pattern=NAME_PATTERN)]

#: Any finite number.
Real = Annotated[float, NoBool, Field(allow_inf_nan=False), Sane]
#: A finite number > 0 (dimensionless, or with the unit its field names).
Positive = Annotated[float, NoBool, Field(gt=0, allow_inf_nan=False), Sane]
#: A finite number >= 0: friction coefficients [-], damping coefficients (unit at the field).
NonNegative = Annotated[float, NoBool, Field(ge=0, allow_inf_nan=False), Sane]

#: A length > 0 [m]: radii, thicknesses, edge lengths, the neighbour skin.
Length = Positive
#: A time interval > 0 [s]: the time step, the end time, output intervals, load ramps.
Duration = Positive
#: A mass density > 0 [kg/m^3].
Density = Positive
#: An elastic modulus > 0 [Pa] (Young's modulus).
Modulus = Positive
#: A contact spring stiffness > 0 [N/m].
Stiffness = Positive


def _n_items(n: int, what: str) -> Any:
    def check(v: Any) -> Any:
        if not isinstance(v, list | tuple) or len(v) != n:
            raise ValueError(f"given {short(v)}, expected {what}")
        return v

    return BeforeValidator(check)


#: A vector [x, y, z] of finite numbers: a position [m], a velocity [m/s], a force [N], ...
Vec3 = Annotated[tuple[Real, Real, Real], _n_items(3, "a list of 3 numbers [x, y, z]")]
#: An axis-aligned box [[x0, y0, z0], [x1, y1, z1]] [m] (min < max is checked where it is used).
Box = Annotated[tuple[Vec3, Vec3], _n_items(2, "two corners [[x0, y0, z0], [x1, y1, z1]]")]
