# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``beam`` structure kind: from a scene's beam entry to a dolfinx Simo-Reissner beam.

Registered as the entry point ``beam`` of ``gipsy_cosim.structures`` (see
:mod:`gipsy_cosim.registry`). :meth:`BeamKind.plan` builds the :class:`~.beam_spec.BeamSpec` once
(every error under its YAML path) and the reference contact surface: spheres of the section's
contact radius on the axis, at the FE nodes.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError, at_path
from gipsy_cosim.plugin import BuildContext, ContactSurface
from gipsy_cosim.scene import Beam, Scene
from gipsy_dolfinx import beam_spec as bs
from gipsy_dolfinx.load_control import control_spec
from gipsy_dolfinx.mean_loads import interface_loads
from gipsy_dolfinx.prescribed import refuse_auto_motion

__all__ = ["BEAM", "BeamKind", "BeamPlan", "beam_spec"]


def beam_spec(scene: Scene, i: int) -> Any:
    """The :class:`~gipsy_dolfinx.beam_spec.BeamSpec` of ``structures[i]`` (validated; no engine)."""
    st = scene.structures[i]
    assert isinstance(st, Beam)
    where = f"structures[{i}]"
    g = st.geometry
    geom = (
        bs.GeometrySpec(polyline=tuple(g.points()))
        if g.polyline is not None
        else bs.GeometrySpec(start=g.start, end=g.end)
    )
    sec = st.section
    section = (
        bs.SectionSpec(shape="circle", radius=sec.radius)
        if sec.shape == "circle"
        else bs.SectionSpec(shape="rectangle", width=sec.width, height=sec.height)
    )
    supports = []
    for j, s in enumerate(st.supports):
        if s.at is None:
            raise ConfigError(
                f"given {'box' if s.box else 'group'} for a beam support, expected at: start|end",
                f"{where}.supports[{j}]",
            )
        refuse_auto_motion(st, s, f"{where}.supports[{j}]")
        supports.append(bs.SupportSpec(at=s.at, fix=s.fix if isinstance(s.fix, str) else tuple(s.fix),
                                       motion=tuple((s.motion or {}).items())))
    loads = []
    for j, ld in enumerate(st.loads):
        if ld.pressure is not None:
            raise ConfigError(
                f"given pressure {ld.pressure:g} on a beam, expected force or moment",
                f"{where}.loads[{j}].pressure",
            )
        ramp = None if ld.ramp is None else ld.ramp.until
        if ld.line_load is not None:
            loads.append(bs.LoadSpec(at=None, distributed=ld.line_load, ramp=ramp))
            continue
        if ld.at is None:
            raise ConfigError("given a box load on a beam, expected at: start|end", f"{where}.loads[{j}]")
        loads.append(bs.LoadSpec(at=ld.at, force=ld.force, moment=ld.moment, ramp=ramp))
    n = st.newton
    solver = "linear" if st.model == "linear" else ("modified" if n.modified else "newton")
    integ = bs.IntegratorSpec(
        kind=st.integrator.scheme,
        beta=st.integrator.beta,
        gamma=st.integrator.gamma,
        rho_inf=st.integrator.rho_inf,
        solver=solver,
        tolerance=n.tolerance,
        max_iterations=n.max_iterations,
        control=control_spec(st),
    )
    gravity = st.gravity_vector(scene.dem) or (0.0, 0.0, 0.0)
    return bs.BeamSpec(
        name=st.name,
        geometry=geom,
        section=section,
        material=bs.MaterialSpec(st.material.young, st.material.poisson, st.material.density),
        elements=bs.ElementsSpec(count=st.elements.count, nodes=st.elements.nodes),
        model=st.model,
        switch_rotation=st.switch_rotation,
        damping=bs.DampingSpec(alpha=st.damping.mass, beta=st.damping.stiffness),
        integrator=integ,
        supports=tuple(supports),
        loads=tuple(loads),
        gravity=gravity,
    )


def node_arc_lengths(spec: bs.BeamSpec) -> np.ndarray:
    """Arc lengths [m] of a beam's FE nodes (equal spacing, as the engine's mesh on a straight axis)."""
    return np.linspace(0.0, spec.geometry.length, spec.elements.count * (spec.elements.nodes - 1) + 1)


def _at_arc_lengths(spec: bs.BeamSpec, s: np.ndarray) -> np.ndarray:
    """Points (n, 3) of the reference axis at arc lengths ``s`` [m]."""
    pts = spec.geometry.points
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s_pts = np.concatenate([[0.0], np.cumsum(seg)])
    return np.column_stack([np.interp(s, s_pts, pts[:, k]) for k in range(3)])


def axis_points(spec: bs.BeamSpec) -> np.ndarray:
    """Reference positions of a beam's FE nodes (equal arc-length spacing) [m], without dolfinx.

    The engine's own nodes agree to rounding (about 1e-16 m); these serve the pre-run checks only,
    the DEM gets the engine's nodes before it starts.
    """
    pts = spec.geometry.points
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s_nodes = np.linspace(0.0, seg.sum(), spec.elements.count * (spec.elements.nodes - 1) + 1)
    return _at_arc_lengths(spec, s_nodes)


class BeamPlan:
    """A validated beam: its spec and reference contact surface; :meth:`build` starts dolfinx."""

    def __init__(self, scene: Scene, index: int) -> None:
        st = scene.structures[index]
        assert isinstance(st, Beam)
        with at_path(f"structures[{index}]"):
            self.spec = beam_spec(scene, index)
        self.name = st.name
        # Spins and moments matter only with tangential forces (friction, rolling friction):
        # without them the contact moment about a sphere centre is zero, so they are not exchanged.
        mats = scene.dem.materials if scene.dem is not None else {}
        rotations = any(c.friction > 0 for c in scene.contact if st.name in c.between) or any(
            m.rolling_friction > 0 or m.friction > 0 for m in mats.values()
        )
        length = self.spec.geometry.length
        n_spheres, _ = st.contact.chain(length, st.contact_radius, st.n_nodes)
        s_nodes = node_arc_lengths(self.spec)
        s_spheres = np.linspace(0.0, length, n_spheres)
        if len(s_spheres) != len(s_nodes) or not np.allclose(s_spheres, s_nodes, rtol=0, atol=1e-12 * length):
            # spheres between the nodes too, placed (and loaded back) by the shape functions
            self.spec = dataclasses.replace(self.spec, coupling_points=tuple(float(v) for v in s_spheres))
            points = _at_arc_lengths(self.spec, s_spheres)
        else:  # the FE nodes are the chain: read at the nodes directly
            points = axis_points(self.spec)
        self.surface = ContactSurface(points, None, st.contact_radius, rotations)
        self.loads = interface_loads(scene)

    def build(self, comm: Any, dt: float) -> Any:
        """The initialized beam participant (collective)."""
        from gipsy_dolfinx.beam_structure import BeamStructure

        if self.spec.model == "auto":
            from gipsy_dolfinx.beam_auto import AutoBeamStructure

            beam: BeamStructure = AutoBeamStructure(self.spec, comm, dt=dt, interface_loads=self.loads)
        else:
            beam = BeamStructure(self.spec, comm, dt=dt, interface_loads=self.loads)
        beam.initialize()
        return beam


class BeamKind:
    """The ``beam`` kind of ``structures[].kind``."""

    def plan(self, scene: Scene, index: int, ctx: BuildContext) -> BeamPlan:
        """Validate ``structures[index]`` and plan its engine (no engine starts)."""
        return BeamPlan(scene, index)

    def check_environment(self, report: Any) -> None:
        """The rows of ``gipsy doctor`` for this engine package."""
        from gipsy_dolfinx.doctor import check_environment

        check_environment(report)


BEAM = BeamKind()
