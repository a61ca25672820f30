# SPDX-License-Identifier: GPL-3.0-or-later
"""No cost for physics the scene does not have: what ``gipsy run``'s builder builds, by structure.

Each test builds a scene with :func:`gipsy_cosim.run.build` (the real engines) and inspects what
was built: the participants, the LIGGGHTS input it generated (``input.liggghts``), and the calls
into the engine (a spy that records, then calls the real method). Every "absent" check has a
counterpart scene where the physics is present and the same check sees it, so none can pass by
looking at nothing. benchmarks/bench_absent_physics.py measures what this saves.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from gipsy_cosim.run import build
from gipsy_cosim.scene import parse_scene
from gipsy_liggghts import binding

pytestmark = pytest.mark.engine
ROOT = Path(__file__).resolve().parents[2]
PILE = ROOT / "tests" / "robustness" / "scenes" / "pile.yaml"
ROD = ROOT / "cases" / "rod_impact" / "case.yaml"


@pytest.fixture
def calls(monkeypatch):
    """Record every LIGGGHTS instance, drag and beam/shell registration the builder makes."""
    seen: dict[str, list] = {"open": [], "drag": [], "beam": [], "shell": []}
    names = {"__init__": "open", "set_drag": "drag", "add_beam": "beam", "add_shell": "shell"}
    for name, key in names.items():
        real = getattr(binding.Liggghts, name)

        def spy(self, *a, _real=real, _key=key, **k):
            seen[_key].append(a)
            return _real(self, *a, **k)

        monkeypatch.setattr(binding.Liggghts, name, spy)
    return seen


def _build(d: dict, base: Path, out: Path):
    sim = build(parse_scene(d), yaml.safe_dump(d), out, base)
    return sim


def _lines(out: Path) -> list[str]:
    text = (out / "input.liggghts").read_text()
    return [ln for ln in text.splitlines() if not ln.startswith("create_atoms")]


def _particles_only(gravity: bool, drag: bool, wall: bool) -> dict:
    d = yaml.safe_load(PILE.read_text())
    d["dem"]["gravity"] = [0.0, 0.0, -9.81] if gravity else [0.0, 0.0, 0.0]
    if drag:
        d["dem"]["drag"] = {"law": "linear", "coefficient": 1.0e-3}
    if not wall:
        d["dem"]["walls"] = []
    return d


def test_particles_only_builds_no_structure_no_gravity_no_drag_no_walls(tmp_path, calls):
    sim = _build(_particles_only(False, False, False), PILE.parent, tmp_path / "bare")
    try:
        assert sim.structures == [] and sim.dem is not None
        lines = _lines(tmp_path / "bare")
        assert not [ln for ln in lines if "gravity" in ln or "wall/gran" in ln or "mesh/surface" in ln], lines
        assert calls["drag"] == [] and calls["beam"] == [] and calls["shell"] == []
        assert len(calls["open"]) == 1
    finally:
        sim.finalize()
    # the same scene with gravity, drag and the floor: each is built
    sim = _build(_particles_only(True, True, True), PILE.parent, tmp_path / "full")
    try:
        lines = _lines(tmp_path / "full")
        assert sum("fix gipsy_gravity particles gravity" in ln for ln in lines) == 1, lines
        assert sum("wall/gran" in ln and "primitive" in ln for ln in lines) == 1, lines
        assert len(calls["drag"]) == 1
    finally:
        sim.finalize()


def test_structures_only_builds_no_dem_engine(tmp_path, calls):
    d = yaml.safe_load(ROD.read_text())
    del d["dem"], d["contact"]
    d["structures"][0]["loads"] = [{"at": "end", "force": [-100.0, 0.0, 0.0]}]
    d["time"]["end"] = 1.0e-5
    out = tmp_path / "rod"
    sim = _build(d, ROD.parent, out)
    try:
        assert sim.dem is None and calls["open"] == []
        assert [lk.name for lk in sim.coupling.links] == ["rod"]
        sim.run()
    finally:
        sim.finalize()
    files = sorted(p.name for p in out.iterdir())
    assert "results.h5" in files and not {"input.liggghts", "log.liggghts", "screen.txt"} & set(files), files


def test_frictionless_rod_impact_exchanges_no_spins_and_no_moments(tmp_path, calls):
    """Case 6.1: no friction, so no rotations are exchanged, no gravity, no drag, no mesh walls."""
    d = yaml.safe_load(ROD.read_text())
    sim = _build(d, ROD.parent, tmp_path / "frictionless")
    try:
        (link,) = sim.coupling.links
        assert link.rotations is False
        assert len(calls["beam"]) == 1 and calls["drag"] == [] and calls["shell"] == []
        lines = _lines(tmp_path / "frictionless")
        assert not [ln for ln in lines if "gravity" in ln or "mesh/surface" in ln], lines
    finally:
        sim.finalize()
    d["dem"]["materials"]["particle"]["friction"] = 0.3
    d["contact"][0]["friction"] = 0.3
    sim = _build(d, ROD.parent, tmp_path / "friction")
    try:
        assert sim.coupling.links[0].rotations is True
    finally:
        sim.finalize()
