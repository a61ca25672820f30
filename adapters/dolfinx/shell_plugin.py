# SPDX-License-Identifier: GPL-3.0-or-later
"""The ``shell`` structure kind: from a scene's shell entry to a dolfinx Naghdi shell.

Registered as the entry point ``shell`` of ``gipsy_cosim.structures`` (see
:mod:`gipsy_cosim.registry`). :meth:`ShellKind.plan` builds the :class:`~.shell_spec.ShellSpec`
once, reads (or generates) the surface mesh once, checks its groups against the scene's supports
and loads, and gives the reference contact surface as LIGGGHTS sees it: the 4 linear sub-triangles
of each 6-node triangle of the shell's faces (``contact_side``: top, bottom or both, offset by half
the thickness, :mod:`.shell_faces`) or of its mid-surface (``contact_side: mid``). The engine is
built from that same surface.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError, at_path
from gipsy_cosim.plugin import BuildContext, ContactSurface
from gipsy_cosim.scene import Scene, Shell
from gipsy_dolfinx import shell_spec as ss
from gipsy_dolfinx.load_control import control_spec
from gipsy_dolfinx.mean_loads import interface_loads
from gipsy_dolfinx.prescribed import refuse_auto_motion
from gipsy_dolfinx.shell_faces import ShellFaces
from gipsy_dolfinx.shell_surface import sub_triangles

__all__ = ["SHELL", "ShellKind", "ShellPlan", "contact_surface", "shell_spec"]


def shell_spec(scene: Scene, i: int, base_dir: Path) -> Any:
    """The :class:`~gipsy_dolfinx.shell_spec.ShellSpec` of ``structures[i]``."""
    st = scene.structures[i]
    assert isinstance(st, Shell)
    geometry = None
    if st.geometry is not None:
        params = st.geometry.params()
        if isinstance(params["divisions"], tuple):
            params["divisions"] = tuple(params["divisions"])
        geometry = ss.ShellGeometry(kind=st.geometry.kind, params=params)
    for j, s in enumerate(st.supports):
        refuse_auto_motion(st, s, f"structures[{i}].supports[{j}]")
    supports = tuple(
        ss.ShellSupport(box=s.box, group=s.group, fix=s.fix if isinstance(s.fix, str) else tuple(s.fix),
                        motion=tuple((s.motion or {}).items()))
        for s in st.supports
    )
    loads = tuple(
        ss.ShellLoad(
            box=ld.box,
            group=ld.group,
            force=ld.force,
            moment=ld.moment,
            pressure=ld.pressure,
            traction=ld.traction,
            ramp_until=None if ld.ramp is None else ld.ramp.until,
        )
        for ld in st.loads
    )
    gravity = st.gravity_vector(scene.dem)
    return ss.ShellSpec(
        name=st.name,
        thickness=st.thickness,
        material=ss.ShellMaterial(st.material.young, st.material.poisson, st.material.density),
        mesh=None if st.mesh is None else str(base_dir / st.mesh),
        geometry=geometry,
        model=st.model,
        switch_rotation=st.switch_rotation,
        damping=ss.ShellDamping(st.damping.mass, st.damping.stiffness),
        integrator=ss.ShellIntegrator(
            scheme="quasi_static" if st.integrator.scheme == "static" else st.integrator.scheme,
            beta=st.integrator.beta,
            gamma=st.integrator.gamma,
            rho_inf=st.integrator.rho_inf,
            control=control_spec(st),
        ),
        newton=ss.ShellNewton(st.newton.tolerance, st.newton.max_iterations, st.newton.modified),
        supports=supports,
        loads=loads,
        gravity=gravity,
        drilling=st.drilling,
        bubble=st.bubble,
        locking=st.locking,
        contact_side=st.contact_side,
    )


def _check_places(st: Shell, surface: Any, where: str) -> None:
    """Every group a support or load names exists in the mesh, and every place holds what it needs.

    The rules the engine applies when it builds supports and loads, found at validate time under
    the YAML path: a group is known (with a did-you-mean), a box holds a node, and the place of a
    pressure or a traction holds a cell (a group: a surface group, or nodes covering whole cells).
    """
    pts = np.asarray(surface.points, dtype=float)
    cells = np.asarray(surface.cells)
    tol = 1e-7 * max(float(np.ptp(pts, axis=0).max()), 1e-300)  # the engine's tolerance
    span = f"{pts.min(axis=0).round(9).tolist()}..{pts.max(axis=0).round(9).tolist()}"
    for key, items in (("supports", st.supports), ("loads", st.loads)):
        for j, item in enumerate(items):
            needs_cells = key == "loads" and (item.pressure is not None or item.traction is not None)
            what = "pressure" if key == "loads" and item.pressure is not None else "traction"
            if item.group is not None:
                path = f"{where}.{key}[{j}].group"
                with at_path(path):
                    surface.group_nodes(item.group)
                if needs_cells and len(surface.group_cells(item.group)) == 0:
                    raise ConfigError(
                        f"given group {item.group!r} (nodes of points or edges only) for a {what}, "
                        "expected a surface group (a force per area acts on cells)",
                        path,
                    )
            elif item.box is not None:
                lo, hi = (np.asarray(c, dtype=float) for c in item.box)
                inside = np.all((pts >= lo - tol) & (pts <= hi + tol), axis=1)
                if not np.any(inside):
                    raise ConfigError(
                        f"given box {[list(c) for c in item.box]} that holds no node of shell {st.name!r} "
                        f"(its nodes span {span}), expected a box around at least one node",
                        f"{where}.{key}[{j}].box",
                    )
                if needs_cells and not np.any(np.all(inside[cells], axis=1)):
                    raise ConfigError(
                        f"given box {[list(c) for c in item.box]} that holds no whole cell of shell "
                        f"{st.name!r} for a {what}, expected a box around at least one cell",
                        f"{where}.{key}[{j}].box",
                    )


def contact_surface(mesh: Any, spec: Any, where: str) -> ContactSurface:
    """The reference contact surface of a shell: its faces (one-sided triangles) or its mid-surface."""
    points = np.asarray(mesh.points, dtype=float)
    if spec.contact_side == "mid":
        return ContactSurface(points, sub_triangles(np.asarray(mesh.cells)), 0.0, False)
    with at_path(where):
        faces = ShellFaces(points, mesh.cells, spec.thickness, spec.contact_side)
    x = faces.positions(points, np.zeros_like(points))
    return ContactSurface(x, faces.triangles, 0.0, False, one_sided=faces.groups)


class ShellPlan:
    """A validated shell: spec, surface mesh and reference contact surface; :meth:`build` starts dolfinx."""

    def __init__(self, scene: Scene, index: int, base_dir: Path) -> None:
        st = scene.structures[index]
        assert isinstance(st, Shell)
        where = f"structures[{index}]"
        with at_path(where):
            self.spec = shell_spec(scene, index, base_dir)
        with at_path(f"{where}.mesh" if st.mesh is not None else f"{where}.geometry"):
            self.mesh = self.spec.surface_mesh()
        _check_places(st, self.mesh, where)
        self.name = st.name
        self.surface = contact_surface(self.mesh, self.spec, f"{where}.contact_side")
        self.loads = interface_loads(scene)

    def build(self, comm: Any, dt: float) -> Any:
        """The initialized shell participant (collective), on the plan's surface mesh."""
        from gipsy_dolfinx.shell_structure import ShellStructure

        if self.spec.model == "auto":
            from gipsy_dolfinx.shell_auto import AutoShellStructure

            shell: ShellStructure = AutoShellStructure(
                self.spec, comm, surface=self.mesh, interface_loads=self.loads
            )
        else:
            shell = ShellStructure(self.spec, comm, surface=self.mesh, interface_loads=self.loads)
        shell.initialize()
        return shell


class ShellKind:
    """The ``shell`` kind of ``structures[].kind``."""

    def plan(self, scene: Scene, index: int, ctx: BuildContext) -> ShellPlan:
        """Validate ``structures[index]`` and plan its engine (no engine starts)."""
        return ShellPlan(scene, index, ctx.base_dir)

    def check_environment(self, report: Any) -> None:
        """The rows of ``gipsy doctor`` for this engine package."""
        from gipsy_dolfinx.doctor import check_environment

        check_environment(report)


SHELL = ShellKind()
