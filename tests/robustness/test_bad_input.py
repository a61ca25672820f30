# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input that is not a scene's text: special files, ``--set`` and ``--restart`` values, scale, defects.

Through the real command line in subprocesses (the YAML and numeric classes are scenes of the
corpus, :mod:`tests.robustness.test_bad_scenes`). Each case must end with exit code 2 and one
clear line, before anything reads a special file (a FIFO or ``/proc/self/mem`` would hang or fail
when read; the subprocess timeout turns a hang into a failure).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.robustness._cli import CASE, ROOT, clean_env, gipsy

CORPUS = Path(__file__).parent / "bad_scenes"
SHELL = CORPUS / "mesh_corrupt.yaml"  # a shell on a mesh file (corrupt.msh)
STL = CORPUS / "stl_corrupt.yaml"  # a wall on an STL file (corrupt.stl)


def _one_line(r: subprocess.CompletedProcess, command: str, fragment: str) -> str:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    assert len(lines) == 1, r.stderr[-2000:]
    assert lines[0].startswith(f"gipsy {command}: error: "), lines[0]
    assert fragment in lines[0], f"{fragment!r} not in {lines[0]!r}"
    return lines[0]


def _special(kind: str, tmp: Path) -> tuple[Path, str]:
    """A path of ``kind`` and the fragment its refusal must hold."""
    if kind == "proc_mem":
        return Path("/proc/self/mem"), "a file of the kernel"
    if kind == "proc_pagemap":
        return Path("/proc/self/pagemap"), "a file of the kernel"
    if kind == "link_to_proc_mem":
        link = tmp / "innocent.yaml"
        link.symlink_to("/proc/self/mem")
        return link, "a file of the kernel"
    if kind == "fifo":
        fifo = tmp / "pipe.yaml"
        os.mkfifo(fifo)
        return fifo, "a FIFO"
    if kind == "directory":
        d = tmp / "folder.yaml"
        d.mkdir()
        return d, "a directory"
    if kind == "huge":
        big = tmp / "huge.yaml"
        with open(big, "wb") as fh:  # 1 GiB, sparse: no disk used
            fh.truncate(2**30)
        return big, "expected a"
    raise AssertionError(kind)


KINDS = ["proc_mem", "proc_pagemap", "link_to_proc_mem", "fifo", "directory", "huge"]


@pytest.mark.parametrize("kind", KINDS)
def test_a_scene_that_is_not_a_regular_file_is_refused_before_reading(kind, tmp_path):
    path, fragment = _special(kind, tmp_path)
    line = _one_line(gipsy("validate", str(path), timeout=60), "validate", fragment)
    assert line.startswith("gipsy validate: error: scene: "), line


@pytest.mark.parametrize("kind", KINDS)
def test_a_shell_mesh_that_is_not_a_regular_file_is_refused(kind, tmp_path):
    path, fragment = _special(kind, tmp_path)
    scene = tmp_path / "shell.yaml"
    scene.write_text(SHELL.read_text().replace("mesh: corrupt.msh", f"mesh: {path}"))
    line = _one_line(gipsy("validate", str(scene), timeout=60), "validate", fragment)
    assert "structures[0].mesh: " in line, line


@pytest.mark.parametrize("kind", ["link_to_proc_mem", "fifo"])
def test_an_stl_wall_that_is_not_a_regular_file_is_refused(kind, tmp_path):
    path, fragment = _special(kind, tmp_path)
    scene = tmp_path / "wall.yaml"
    scene.write_text(STL.read_text().replace("mesh: corrupt.stl", f"mesh: {path}"))
    assert f"mesh: {path}" in scene.read_text()
    line = _one_line(gipsy("validate", str(scene), timeout=60), "validate", fragment)
    assert "dem.walls[0].mesh: " in line, line


def test_a_set_value_never_loses_its_tail_at_a_hash(tmp_path):
    # YAML would read 'time.end=0.02 # was 0.01' as 0.02 and drop the rest without a word
    line = _one_line(
        gipsy("validate", str(CASE), "--set", "time.end=0.02 # was 0.01", timeout=60), "validate", "comment"
    )
    assert line.startswith("gipsy validate: error: --set time.end: given '0.02 # was 0.01'"), line
    # a '#' that YAML keeps (no space before it, or inside quotes) is part of the value
    for value in ("[a#b]", "['a # b']"):
        r = gipsy("validate", str(CASE), "--set", f"study.set={value}", timeout=60)
        assert r.returncode == 0, r.stderr


def test_a_set_value_is_read_by_the_scene_rules():
    _one_line(
        gipsy("validate", str(CASE), "--set", "structures.0.elements.count=0x10", timeout=60),
        "validate",
        "--set structures.0.elements.count: given '0x10', a hexadecimal integer",
    )


def test_restart_from_an_empty_name_is_refused(tmp_path):
    out = tmp_path / "out"
    r = gipsy("run", str(CASE), "--restart", "", "--out", str(out), timeout=60)
    _one_line(r, "run", "--restart: given an empty name")
    assert not out.exists()


def _large_scene(path: Path, n: int, overlap: bool) -> None:
    """``n`` single particles on a lattice of spacing 2.5 r (plus, if asked, one overlapping the first)."""
    m = round(n ** (1 / 3)) + 1
    r, h = 0.004, 0.01
    lines = [
        "name: many",
        "time: {dt: 1.0e-6, end: 1.0e-5}",
        "dem:",
        f"  domain: [[0, 0, 0], [{(m + 1) * h}, {(m + 1) * h}, {(m + 1) * h}]]",
        "  materials:",
        "    glass: {young: 1.0e8, poisson: 0.25, density: 2500.0}",
        "  particles:",
    ]
    k = 0
    for i in range(m):
        for j in range(m):
            for q in range(m):
                if k < n:
                    p = f"[{h * (i + 1):.3f}, {h * (j + 1):.3f}, {h * (q + 1):.3f}]"
                    lines.append(f"  - {{material: glass, radius: {r}, position: {p}}}")
                    k += 1
    if overlap:  # 0.005 m from particle 0, closer than 2 r = 0.008 m
        lines.append(f"  - {{material: glass, radius: {r}, position: [0.015, 0.01, 0.01]}}")
    path.write_text("\n".join(lines) + "\n")


def test_the_overlap_check_scales_to_100000_particles(tmp_path):
    # the former check compared every pair: 5e9 pairs here (validate did not finish at 500 000)
    n = 100_000
    bad, good = tmp_path / "overlap.yaml", tmp_path / "apart.yaml"
    _large_scene(bad, n, overlap=True)
    _large_scene(good, n, overlap=False)
    _one_line(
        gipsy("validate", str(bad), timeout=600),
        "validate",
        f"dem.particles[{n}].position: given [0.015, 0.01, 0.01], overlapping dem.particles[0]; "
        "expected a centre distance >= 0.008 m",
    )
    r = gipsy("validate", str(good), timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"{n} particle entries" in r.stdout, r.stdout


def test_a_huge_sparse_pack_is_placed_without_building_its_lattice():
    # ten particles of radius 0.1 mm in a 16 m box with a 1 m skin: 2e14 lattice sites (27.9 GiB
    # before); the bins (0.5 m) are within LIGGGHTS' limit, so only the time step may refuse it
    box = "[[-8, -8, 0.001], [8, 8, 15.99]]"
    sets = [
        "dem.domain=[[-8.5, -8.5, 0], [8.5, 8.5, 16]]",
        "dem.skin=1.0",
        "dem.particles.0.radius=1e-4",
        "dem.particles.0.count=10",
        f"dem.particles.0.region.box={box}",
        "dem.particles.1.radius=1e-4",
        "dem.particles.1.count=10",
        f"dem.particles.1.region.box={box}",
        "time.dt=1e-9",
        "time.end=1e-8",
        "output.every=1e-9",
    ]
    scene = Path(__file__).parent / "scenes" / "pile.yaml"
    r = gipsy("validate", str(scene), *[a for s in sets for a in ("--set", s)], timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "2 particle entries" in r.stdout, r.stdout


_DEFECT = (
    "import sys, gipsy_cosim.scene as s\n"
    "def broken(*a, **k):\n"
    "    raise KeyError('a defect')\n"
    "s.load_scene = broken\n"
    "from gipsy_cosim.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


@pytest.mark.parametrize("command", ["validate", "run"])
def test_an_internal_error_is_one_line_and_debug_shows_the_traceback(command, tmp_path):
    def cli(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-c", _DEFECT, command, str(CASE), *args],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=ROOT,
            env=clean_env(),
        )

    r = cli("--out", str(tmp_path / "out")) if command == "run" else cli()
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1, r.stderr
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith(f"gipsy {command}: internal error: KeyError: 'a defect'"), lines[0]
    assert "run with --debug for the traceback" in lines[0], lines[0]
    r = cli("--debug")
    assert r.returncode == 1, r.stderr
    assert "Traceback (most recent call last)" in r.stderr and "KeyError: 'a defect'" in r.stderr, r.stderr


def test_a_file_name_cannot_forge_lines_or_drive_the_terminal(tmp_path):
    name = tmp_path / "case\nok: all good\x1b[2J.yaml"
    name.write_text(CASE.read_text())
    r = gipsy("validate", str(name), timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].isprintable(), lines
    assert "case\\x0aok: all good\\x1b[2J.yaml: valid scene" in lines[0], lines[0]
    r = gipsy("validate", str(tmp_path / "absent\n\x1b[2J.yaml"), timeout=60)
    line = _one_line(r, "validate", "expected an existing scene file")
    assert line.isprintable(), line
