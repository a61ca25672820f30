# SPDX-License-Identifier: GPL-3.0-or-later
"""The corpus of bad scenes (bad_scenes/*.yaml) through the real command line, in subprocesses.

Each file says why it is bad (first comment line) and, in ``# expect: FRAGMENT``, a fragment of
the one error message it must give. ``gipsy validate`` must refuse every one with exit code 2
(ConfigError) and exactly one line on stderr: no traceback, no LIGGGHTS text, no engine started.
The scenes whose badness only the adapters can see (files, positions, time steps, injected
commands) also go through ``gipsy run``, which must refuse them the same way and create nothing.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.robustness._cli import gipsy

CORPUS = Path(__file__).parent / "bad_scenes"
FILES = sorted(CORPUS.glob("*.yaml"))
RUN_TOO = ("inject_", "mesh_", "stl_", "particle", "pack_", "dt_", "beam_", "shell_", "num_", "domain_bins")
CATEGORIES = {  # prefix -> what the issue asks the corpus to cover
    "type_": "wrong types",
    ("neg_", "zero_", "poisson_", "restitution_"): "negative or zero physical values",
    ("unknown_", "typo_", "missing_", "empty_", "contact_unknown"): "unknown keys and missing sections",
    ("mesh_", "stl_"): "mesh files absent or corrupt",
    ("particle", "pack_"): "particles overlapping or outside the domain",
    ("beam_", "shell_outside"): "structures outside the DEM box",
    ("dt_", "output_not", "substeps_"): "dt beyond its limits",
    "inject_": "strings that would inject LIGGGHTS commands",
    "yaml_": "YAML read differently by other readers: duplicate keys, YAML 1.1 numbers, depth, alias bombs",
    "quote_": "keys that would forge lines or drive the terminal when printed",
    "num_": "numeric extremes and the limits of derived counts (steps, frames, elements, bins)",
}


def _expect(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("# expect:"):
            return line.split(":", 1)[1].strip()
    raise AssertionError(f"{path.name}: no '# expect:' line")


def _assert_one_clear_error(r, command: str, fragment: str) -> None:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr and "ERROR" not in r.stderr, r.stderr[-2000:]
    assert len(lines) == 1, f"expected one line, got {len(lines)}:\n{r.stderr[-2000:]}"
    assert lines[0].startswith(f"gipsy {command}: error: "), lines[0]
    assert lines[0].isprintable(), lines[0]  # no control character reaches the terminal
    assert len(lines[0]) <= 2100, len(lines[0])
    assert fragment in lines[0], f"{fragment!r} not in {lines[0]!r}"
    assert r.stdout.strip() == "", r.stdout


def test_the_corpus_covers_the_issue():
    assert len(FILES) >= 40, len(FILES)
    for prefixes, what in CATEGORIES.items():
        n = sum(f.name.startswith(prefixes) for f in FILES)
        assert n >= 2, f"{what}: {n} scene(s)"


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_validate_refuses_a_bad_scene(path):
    _assert_one_clear_error(gipsy("validate", str(path), timeout=120), "validate", _expect(path))


@pytest.mark.parametrize(
    "path", [f for f in FILES if f.name.startswith(RUN_TOO)], ids=lambda f: f.stem
)
def test_run_refuses_a_bad_scene_before_any_engine(path, tmp_path):
    out = tmp_path / "out"
    r = gipsy("run", str(path), "--out", str(out), timeout=120)
    _assert_one_clear_error(r, "run", _expect(path))
    assert not out.exists()  # nothing built, nothing written
