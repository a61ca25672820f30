# SPDX-License-Identifier: GPL-3.0-or-later
"""The whole scene: its sections (:mod:`.schema`), the checks across them (:mod:`.checks`), queries."""

from __future__ import annotations

from pydantic import Field, model_validator

from gipsy_cosim.scene.checks import check_scene
from gipsy_cosim.scene.flows import check_flows
from gipsy_cosim.scene.probes import Probe, check_probes
from gipsy_cosim.scene.schema import (
    Beam,
    Contact,
    Coupling,
    Dem,
    Output,
    Shell,
    Strict,
    Study,
    Time,
)
from gipsy_cosim.scene.structures import Structure
from gipsy_cosim.scene.types import Name

__all__ = ["Scene"]


class Scene(Strict):
    """A complete scene."""

    name: Name
    time: Time
    output: Output = Field(default_factory=Output)
    dem: Dem | None = None
    structures: list[Structure] = Field(default_factory=list)
    contact: list[Contact] = Field(default_factory=list)
    coupling: Coupling = Field(default_factory=Coupling)
    study: Study | None = None
    probes: dict[Name, Probe] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _cross(self) -> Scene:
        check_scene(self)
        check_probes(self)
        check_flows(self)
        return self

    # Convenience ---------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of coupling steps."""
        return max(1, round(self.time.end / self.time.dt))

    @property
    def output_every(self) -> int:
        """Output interval in coupling steps."""
        if self.output.every is None:
            return max(1, self.n_steps // 100)
        return max(1, round(self.output.every / self.time.dt))

    @property
    def dem_dt(self) -> float:
        """The DEM time step [s] (coupling step over substeps)."""
        return self.time.dt / self.coupling.substeps

    def structure(self, name: str) -> Beam | Shell:
        """The structure called ``name``."""
        for s in self.structures:
            if s.name == name:
                return s
        raise KeyError(name)

    def contact_for(self, a: str, b: str) -> Contact | None:
        """The contact entry between ``a`` and ``b`` (in either order), if any."""
        for c in self.contact:
            if set(c.between) == {a, b} and (a != b or c.between == (a, b)):
                return c
        return None
