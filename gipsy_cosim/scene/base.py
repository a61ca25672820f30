# SPDX-License-Identifier: GPL-3.0-or-later
"""The base of every scene model, and the small models that several section files share.

:mod:`.schema` and the section files it refers to (:mod:`.flows`) both import from here, so that
no section file imports :mod:`.schema` back.
"""

from __future__ import annotations

import difflib
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator
from pydantic_core import PydanticCustomError

from gipsy_cosim.errors import quote
from gipsy_cosim.scene.types import Box, Length

__all__ = ["Strict", "SizeDistribution"]


class Strict(BaseModel):
    """Base of every scene model: unknown keys are errors, with a did-you-mean."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _unknown_keys(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        known = set(cls.model_fields)
        for key in data:
            if key not in known:
                close = difflib.get_close_matches(str(key), sorted(known), n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                text = f"given unknown key {quote(key)}{hint} (expected one of: {', '.join(sorted(known))})"
                raise PydanticCustomError(
                    "unknown_key", text.replace("{", "(").replace("}", ")"), {"key": str(key)}
                )
        return data


def _check_box(box: Box, what: str) -> Box:
    """``box`` if its min corner is below its max corner in x, y and z."""
    lo, hi = box
    if not all(a < b for a, b in zip(lo, hi, strict=True)):
        raise ValueError(f"given {what} {list(lo)} .. {list(hi)}, expected min < max in x, y and z")
    return box


class SizeDistribution(Strict):
    """Radii uniformly distributed in [min, max]."""

    kind: Literal["uniform"] = "uniform"
    min: Length
    max: Length

    @model_validator(mode="after")
    def _ordered(self) -> SizeDistribution:
        if self.max < self.min:
            raise ValueError(f"given min = {self.min:g} > max = {self.max:g}, expected min <= max")
        return self
