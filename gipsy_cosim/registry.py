# SPDX-License-Identifier: GPL-3.0-or-later
"""Engines and structure kinds, found by name through entry points (docs/extending.md).

The scene's ``dem.engine`` is looked up in the group ``gipsy_cosim.engines`` and each
``structures[].kind`` in ``gipsy_cosim.structures``. This project's own adapters register
``liggghts`` (package ``gipsy_liggghts``), ``beam`` and ``shell`` (package ``gipsy_dolfinx``) in
its ``pyproject.toml``; a third party registers its own the same way, or in-process with
:func:`register` (tests, notebooks). The core never imports an adapter by name.
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any

from gipsy_cosim.errors import ConfigError

__all__ = ["ENGINES", "STRUCTURES", "register", "lookup", "names"]

ENGINES = "gipsy_cosim.engines"
STRUCTURES = "gipsy_cosim.structures"

_local: dict[str, dict[str, Any]] = {ENGINES: {}, STRUCTURES: {}}
_loaded: dict[tuple[str, str], Any] = {}


def register(group: str, name: str, kind: Any) -> None:
    """Register ``kind`` under ``name`` in ``group`` for this process (it wins over an entry point)."""
    if group not in _local:
        raise ValueError(f"given group {group!r}, expected {ENGINES!r} or {STRUCTURES!r}")
    _local[group][name] = kind


def names(group: str) -> list[str]:
    """Every name registered in ``group`` (entry points and :func:`register`), sorted."""
    return sorted({ep.name for ep in entry_points(group=group)} | set(_local[group]))


def lookup(group: str, name: str, where: str) -> Any:
    """The kind registered as ``name``; a :class:`ConfigError` at YAML path ``where`` if none is."""
    if name in _local[group]:
        return _local[group][name]
    key = (group, name)
    if key not in _loaded:
        found = [ep for ep in entry_points(group=group) if ep.name == name]
        if not found:
            known = ", ".join(names(group)) or "none"
            raise ConfigError(f"given {name!r}, expected one of the installed kinds: {known}", where)
        _loaded[key] = found[0].load()
    return _loaded[key]
