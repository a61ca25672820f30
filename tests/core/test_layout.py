# SPDX-License-Identifier: GPL-3.0-or-later
"""The package layout: the core imports no adapter, no import cycles, engines found by entry point."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = {"gipsy_cosim": ROOT / "gipsy_cosim", "gipsy_liggghts": ROOT / "adapters" / "liggghts",
            "gipsy_dolfinx": ROOT / "adapters" / "dolfinx"}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg, folder in PACKAGES.items():
        for f in folder.rglob("*.py"):
            rel = f.relative_to(folder).with_suffix("")
            parts = [pkg, *rel.parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _imports(path: Path, name: str, known: set[str]) -> set[str]:
    """Every project module ``name`` imports, at module level or inside functions."""
    found = set()
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package ``level - 1`` above this module's
                up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    return {m: _imports(p, m, known) for m, p in mods.items()}


def test_the_core_imports_no_adapter():
    bad = {m: sorted(d for d in deps if not d.startswith("gipsy_cosim"))
           for m, deps in _graph().items() if m.startswith("gipsy_cosim")}
    assert not {m: d for m, d in bad.items() if d}, bad


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle among modules (package __init__ files re-export and are left out), or None."""
    mods = _modules()
    inits = {m for m in graph if m in mods and mods[m].name == "__init__.py"}
    g = {m: {d for d in deps if d not in inits} for m, deps in graph.items() if m not in inits}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for d in sorted(g.get(m, ())):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state and (c := visit(d)):
                return c
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(g):
        if m not in state and (c := visit(m)):
            return c
    return None


def test_no_import_cycles():
    assert _cycle(_graph()) is None, " -> ".join(_cycle(_graph()) or [])


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a.x": {"a.y"}, "a.y": {"a.z"}, "a.z": {"a.x"}}) == ["a.x", "a.y", "a.z", "a.x"]


def test_engines_and_structure_kinds_are_registered_entry_points():
    from gipsy_cosim import registry

    assert "liggghts" in registry.names(registry.ENGINES)
    assert {"beam", "shell"} <= set(registry.names(registry.STRUCTURES))


def test_an_unknown_engine_is_a_scene_error_with_its_path(tmp_path):
    import yaml

    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.errors import ConfigError
    from gipsy_cosim.scene import parse_scene

    d = yaml.safe_load((ROOT / "tests" / "robustness" / "scenes" / "pile.yaml").read_text())
    d["dem"]["engine"] = "yade"
    with pytest.raises(ConfigError) as exc:
        Assembly(parse_scene(d), tmp_path, tmp_path)
    assert exc.value.path == "dem.engine" and "'yade'" in str(exc.value) and "liggghts" in str(exc.value)


def test_a_registered_engine_is_used_without_editing_the_core(tmp_path):
    """A third party's DEM engine, registered in-process, is planned from the scene's dem.engine."""
    import yaml

    from gipsy_cosim import registry
    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.scene import parse_scene

    seen = []

    class Plan:
        warnings = ["from the fake engine"]
        starts: list = []

        def build(self, comm, surfaces):
            raise AssertionError("not started by a plan")

    class Kind:
        def plan(self, scene, surfaces, ctx):
            seen.append((scene.dem.engine, sorted(surfaces)))
            return Plan()

        def check_environment(self, report):
            pass

    registry.register(registry.ENGINES, "fake_dem", Kind())
    try:
        d = yaml.safe_load((ROOT / "tests" / "robustness" / "scenes" / "pile.yaml").read_text())
        d["dem"]["engine"] = "fake_dem"
        a = Assembly(parse_scene(d), tmp_path, tmp_path)
    finally:
        registry._local[registry.ENGINES].pop("fake_dem")
    assert seen == [("fake_dem", [])] and a.warnings == ["from the fake engine"]


@pytest.mark.engine
def test_validate_refuses_a_shell_outside_the_dem_domain(tmp_path):
    """Found at validate time (it used to surface only when LIGGGHTS was opened); beams have the
    scene's own check (structures[i].geometry)."""
    import yaml

    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.errors import ConfigError
    from gipsy_cosim.scene import parse_scene

    case = ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml"
    d = yaml.safe_load(case.read_text())
    d["dem"]["domain"][0][1] = -0.03  # the trough's rim is at y = -0.035 m
    with pytest.raises(ConfigError) as exc:
        Assembly(parse_scene(d), case.parent, tmp_path)
    assert exc.value.path == "dem.domain" and "structure 'chute'" in str(exc.value), str(exc.value)


def test_validate_refuses_a_shell_support_box_beside_the_mesh(tmp_path):
    """The engine would refuse it when building the supports; validate finds it with its path."""
    import yaml

    from gipsy_cosim.assembly import Assembly
    from gipsy_cosim.errors import ConfigError
    from gipsy_cosim.scene import parse_scene

    case = ROOT / "cases" / "grains_on_shell" / "case_reduced.yaml"
    d = yaml.safe_load(case.read_text())
    d["structures"][0]["supports"][0] = {"box": [[0.5, 0.5, 0.5], [0.6, 0.6, 0.6]], "fix": "all"}
    with pytest.raises(ConfigError) as exc:
        Assembly(parse_scene(d), case.parent, tmp_path)
    assert exc.value.path == "structures[0].supports[0].box", (exc.value.path, str(exc.value))
    assert "holds no node of shell 'chute'" in str(exc.value)
