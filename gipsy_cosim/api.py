# SPDX-License-Identifier: GPL-3.0-or-later
"""The public Python API: load a scene, override and validate it, simulate it (docs/python_api.md).

::

    import gipsy_cosim as gc

    scene = gc.load("cases/rod_impact/case.yaml", {"time.end": 2e-4})
    warnings = gc.validate(scene)                       # every check of `gipsy run`, no engine
    with gc.simulate(scene, out_dir="/tmp/rod") as sim:  # engines started here (collective)
        sim.run(callback=lambda s: s.particles()["velocity"][0, 0] > 0)   # stop at the rebound
        tip = sim.nodes("rod").displacement[-1]

Everything a user writes is checked in Python before an engine starts (LIGGGHTS ends the process
on its own errors); errors are :class:`~gipsy_cosim.errors.ConfigError` naming the YAML path.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from gipsy_cosim.assembly import Assembly
from gipsy_cosim.errors import ConfigError
from gipsy_cosim.run import Simulation, build
from gipsy_cosim.scene import Scene, apply_overrides, load_scene, parse_scene, scene_to_yaml

__all__ = ["SceneFile", "load", "validate", "simulate"]


@dataclass(frozen=True)
class SceneFile:
    """A validated scene, the mapping it was validated from, and where its relative paths start."""

    scene: Scene
    data: dict[str, Any]
    base_dir: Path

    @property
    def yaml(self) -> str:
        """The scene as YAML text (as ``results.h5`` stores it)."""
        return scene_to_yaml(self.data)


def _override_list(overrides: dict[str, Any] | list[str] | None) -> list[str]:
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        return [f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"
                for k, v in overrides.items()]
    return list(overrides)


def load(
    source: str | Path | dict[str, Any] | SceneFile,
    overrides: dict[str, Any] | list[str] | None = None,
    base_dir: str | Path | None = None,
) -> SceneFile:
    """Read and validate a scene from a YAML file or a mapping, with overrides applied first.

    Args:
        source: a scene file, a mapping of its sections (the same keys as the YAML), or a
            :class:`SceneFile` to override again.
        overrides: ``{"key.path": value}`` (or ``["key.path=value", ...]`` as ``gipsy run --set``);
            list items are addressed by index or by their ``name``.
        base_dir: where relative paths (meshes) start; default: the file's folder, or the
            working directory for a mapping.
    """
    sets = _override_list(overrides)
    if isinstance(source, SceneFile):
        data = apply_overrides(copy.deepcopy(source.data), sets)
        base = Path(base_dir) if base_dir is not None else source.base_dir
        return SceneFile(parse_scene(data, base_dir=base), data, base)
    if isinstance(source, dict):
        data = apply_overrides(copy.deepcopy(source), sets)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        return SceneFile(parse_scene(data, base_dir=base), data, base)
    if not isinstance(source, str | Path):
        what = type(source).__name__
        raise ConfigError(f"given {what}, expected a file path, a mapping or a SceneFile", "scene")
    scene, data = load_scene(source, sets)
    base = Path(base_dir) if base_dir is not None else Path(source).parent
    return SceneFile(scene, data, base)


def validate(scene: SceneFile, out_dir: str | Path | None = None) -> list[str]:
    """Run every check ``gipsy run`` makes before it starts an engine; return the warnings.

    Raises :class:`~gipsy_cosim.errors.ConfigError` (with the YAML path) on the first error.
    """
    out = Path(out_dir) if out_dir is not None else scene.base_dir / scene.scene.output.dir
    return Assembly(scene.scene, scene.base_dir, out).warnings


def simulate(
    source: str | Path | dict[str, Any] | SceneFile,
    overrides: dict[str, Any] | list[str] | None = None,
    out_dir: str | Path | None = None,
    comm: Any = None,
) -> Simulation:
    """Validate a scene and start its engines (collective); the :class:`~gipsy_cosim.run.Simulation`.

    ``out_dir``: where ``results.h5`` goes (default: the scene's ``output.dir`` under its folder).
    The simulation is not stepped yet: call :meth:`~gipsy_cosim.run.Simulation.step` or
    :meth:`~gipsy_cosim.run.Simulation.run`, and :meth:`~gipsy_cosim.run.Simulation.close` at
    the end (or use it in a ``with`` block).
    """
    sf = load(source, overrides)
    out = Path(out_dir) if out_dir is not None else sf.base_dir / sf.scene.output.dir
    assembly = Assembly(sf.scene, sf.base_dir, out)
    return build(sf.scene, sf.yaml, out, sf.base_dir, comm=comm, assembly=assembly)
