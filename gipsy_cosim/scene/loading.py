# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading a scene: YAML text, ``--set`` overrides, validation into a :class:`~.document.Scene`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene.document import Scene
from gipsy_cosim.scene.errors import SceneError, convert
from gipsy_cosim.scene.schema import MeshWall, Shell
from gipsy_cosim.scene.types import short

__all__ = ["load_scene", "parse_scene", "apply_overrides", "scene_to_yaml"]


def _parse_value(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``key.path=value`` overrides (values parsed as YAML) to the raw scene mapping.

    A list is indexed by position (``structures.0.elements.count``) or by an item's ``name``
    (``structures.rod.elements.count``).
    """
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"given {item!r}, expected key.path=value", "--set")
        key, _, text = item.partition("=")
        parts = [p for p in key.strip().split(".") if p]
        if not parts:
            raise ConfigError(f"given {item!r}, expected a non-empty key path", "--set")
        node: Any = data
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                idx = _list_index(node, part, where)
                if last:
                    node[idx] = _parse_value(text)
                else:
                    node = node[idx]
            elif isinstance(node, dict):
                if last:
                    node[part] = _parse_value(text)
                else:
                    if node.get(part) is None:
                        node[part] = {}
                    node = node[part]
            else:
                raise ConfigError(f"given {item!r}: {where} is a value, expected a section", "--set")
    return data


def _list_index(node: list[Any], part: str, where: str) -> int:
    if part.lstrip("-").isdigit():
        idx = int(part)
        if not -len(node) <= idx < len(node):
            raise ConfigError(f"given index {idx}, expected 0..{len(node) - 1}", f"--set {where}")
        return idx
    for i, v in enumerate(node):
        if isinstance(v, dict) and v.get("name") == part:
            return i
    raise ConfigError(f"given {part!r}, expected a list index or the name of an item", f"--set {where}")


def parse_scene(data: Any, base_dir: Path | None = None) -> Scene:
    """Validate a raw mapping into a :class:`Scene`; raise :class:`ConfigError` on the first problem."""
    if not isinstance(data, dict):
        raise ConfigError(f"given {short(data)}, expected a mapping of sections", "scene")
    try:
        scene = Scene.model_validate(data)
    except ValidationError as exc:
        raise convert(exc) from None
    except SceneError as exc:  # pragma: no cover - pydantic wraps it, kept for safety
        raise ConfigError(str(exc), exc.path or "scene") from None
    if base_dir is not None:
        _check_files(scene, base_dir)
    return scene


def _check_files(scene: Scene, base: Path) -> None:
    for i, st in enumerate(scene.structures):
        if isinstance(st, Shell) and st.mesh is not None and not (base / st.mesh).is_file():
            raise ConfigError(f"given {st.mesh!r}, expected an existing mesh file", f"structures[{i}].mesh")
    if scene.dem is not None:
        for i, w in enumerate(scene.dem.walls):
            if isinstance(w, MeshWall) and not (base / w.mesh).is_file():
                raise ConfigError(f"given {w.mesh!r}, expected an existing STL file", f"dem.walls[{i}].mesh")


def load_scene(path: str | Path, overrides: list[str] | None = None) -> tuple[Scene, dict[str, Any]]:
    """Read, override and validate a scene file. Returns the scene and the raw mapping as run."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"given {str(path)!r}, expected an existing scene file", "scene")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown place"
        raise ConfigError(f"YAML syntax error at {where}: {getattr(exc, 'problem', exc)}", str(p)) from None
    except UnicodeDecodeError:
        raise ConfigError("given a binary file, expected YAML text", str(p)) from None
    if data is None:
        data = {}
    if isinstance(data, dict) and overrides:
        data = apply_overrides(data, overrides)
    return parse_scene(data, base_dir=p.parent), data


def scene_to_yaml(data: dict[str, Any]) -> str:
    """The raw scene mapping as YAML text (stored in results.h5 as it was run)."""
    return yaml.safe_dump(data, sort_keys=False)
