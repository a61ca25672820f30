# SPDX-License-Identifier: GPL-3.0-or-later
"""``structures[i]`` with ``kind: membrane``: a surface that carries membrane forces only.

A membrane has the keys of a shell's surface (``mesh`` or ``geometry``, ``thickness``,
``material``, supports, loads, integrator, damping, newton, gravity) and a ``prestress`` [N/m]:
an isotropic tension per unit length in the reference state. It has no rotations, so a support
fixes translations (``all`` and ``translations`` are the same) and a load has no moment.
``geometry`` adds the kind ``disk`` (``radius``, ``divisions: n``: ``6 n^2`` six-node triangles,
group ``edge`` the rim, ``centre`` the centre node). ``model``: ``nonlinear`` (large
displacements, the default) or ``linear`` (small deflections about the prestressed reference).
``mass``: ``lumped`` (default) or ``consistent``.

Imported by :mod:`.schema` for its structures union; whether a membrane is singular (no prestress
on a flat reference under a static scheme) needs its mesh and is checked when its engine is
planned (``gipsy_dolfinx.membrane_plugin``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.schema import ShellGeometry, StructureBase
from gipsy_cosim.scene.types import Length, NonNegative

__all__ = ["Membrane", "MembraneGeometry"]


class MembraneGeometry(ShellGeometry):
    """A generated membrane surface: ``disk`` (``radius``, ``divisions: n``) or a shell geometry."""

    kind: Literal["disk", "rectangle", "plate", "cylinder", "hemisphere", "chute"] = "rectangle"

    @model_validator(mode="after")
    def _params(self) -> MembraneGeometry:
        if self.kind != "disk":
            return ShellGeometry._params(self)  # type: ignore[return-value]
        given = {
            k
            for k in ("origin", "u", "v", "length", "width", "radius", "angle", "hole", "wall")
            if getattr(self, k) is not None
        } | {"divisions"}
        if given != {"radius", "divisions"}:
            raise ValueError(f"given {sorted(given)} for a disk, expected exactly ['radius', 'divisions']")
        if isinstance(self.divisions, tuple):
            raise ValueError(f"given divisions {list(self.divisions)!r}, expected one integer n (rings)")
        return self

    def params(self) -> dict:
        """The parameters of this kind, by name."""
        if self.kind == "disk":
            return {"radius": self.radius, "divisions": self.divisions}
        return ShellGeometry.params(self)


class Membrane(StructureBase):
    """A membrane on a 6-node triangle mesh, read from ``mesh`` or generated from ``geometry``."""

    kind: Literal["membrane"]
    mesh: str | None = None
    geometry: MembraneGeometry | None = None
    thickness: Length
    #: isotropic tension per unit length of the reference state [N/m]
    prestress: NonNegative = 0.0
    #: the mass matrix: lumped (diagonal, the nodes' shares; default) or consistent (P2's, whose
    #: vertex nodes carry no mass of their own)
    mass: Literal["lumped", "consistent"] = "lumped"

    @model_validator(mode="after")
    def _membrane(self) -> Membrane:
        if (self.mesh is None) == (self.geometry is None):
            raise ValueError("given both or neither of mesh and geometry, expected exactly one")
        if self.model == "auto":
            raise SceneError(
                "model",
                "given auto on a membrane, expected nonlinear or linear "
                "(auto switches on rotations, which a membrane has not)",
            )
        for key, items in (("supports", self.supports), ("loads", self.loads)):
            for j, s in enumerate(items):
                if s.at is not None:
                    raise SceneError(
                        f"{key}[{j}].at", f"given at: {s.at} on a membrane, expected box or group"
                    )
        for j, s in enumerate(self.supports):
            if s.motion:
                raise SceneError(f"supports[{j}].motion", "given a prescribed motion on a membrane, expected "
                                 "none (supported on beams and shells)")
            rot = [d for d in s.dofs() if d.startswith("r")] if s.fix != "all" else []
            if rot:
                raise SceneError(
                    f"supports[{j}].fix",
                    f"given {s.fix!r} on a membrane, expected translations "
                    "(all, translations or some of ux, uy, uz): a membrane has no rotations",
                )
        for j, ld in enumerate(self.loads):
            if ld.moment is not None:
                raise SceneError(
                    f"loads[{j}].moment",
                    f"given moment {list(ld.moment)} on a membrane, "
                    "expected force, pressure or traction (a membrane has no rotations)",
                )
            if ld.line_load is not None:
                raise SceneError(
                    f"loads[{j}].line_load",
                    f"given line_load {list(ld.line_load)} on a membrane, "
                    "expected traction (force per area) or force",
                )
        return self
