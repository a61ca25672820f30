# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene format: the case files validate, and bad scenes give one clear error each."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.scene import apply_overrides, load_scene, parse_scene

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
BASE = yaml.safe_load(CASE.read_text())


def test_case_6_1_is_valid_and_has_the_papers_numbers():
    scene, _ = load_scene(CASE)
    p = scene.dem.particles[0]
    m = scene.dem.materials[p.material]
    assert (p.radius, m.density, m.young, m.poisson, p.velocity) == (
        0.01,
        1300.0,
        1e10,
        0.45,
        (-60.0, 0.0, 0.0),
    )
    rod = scene.structure("rod")
    assert (rod.section.radius, rod.material.density, rod.material.young, rod.material.poisson) == (
        0.025,
        8000.0,
        2.1e11,
        0.3,
    )
    assert (rod.elements.count, rod.elements.nodes) == (10, 3)
    assert rod.supports[0].dofs() == ("ux", "uy", "uz", "rx", "ry", "rz")
    assert (scene.time.dt, scene.time.end, scene.n_steps) == (2e-6, 0.01, 5000)
    assert scene.contact_for("particle", "rod").stiffness == 1.41e7


def test_overrides_by_index_and_name():
    d = apply_overrides(
        copy.deepcopy(BASE),
        [
            "structures.rod.elements.count=4",
            "coupling.substeps=2",
            "structures.0.model=linear",
            "time.end=1e-4",
        ],
    )
    s = parse_scene(d)
    assert s.structures[0].elements.count == 4 and s.structures[0].model == "linear"
    assert s.coupling.substeps == 2 and s.n_steps == 50


def _set(path, value):
    def f(d):
        node = d
        *head, last = path
        for k in head:
            node = node[k]
        node[last] = value

    return f


def _drop(path):
    def f(d):
        node = d
        *head, last = path
        for k in head:
            node = node[k]
        del node[last]

    return f


P0 = ("dem", "particles", 0)
S0 = ("structures", 0)
# (id, mutation, expected YAML path, fragments the message must contain)
BAD = [
    (
        "unknown-top",
        _set(("coupling", "substep"), 2),
        "coupling.substep",
        ["unknown key", "did you mean 'substeps'"],
    ),
    ("unknown-nested", _set((*S0, "sectoin"), {}), "structures[0].sectoin", ["did you mean 'section'"]),
    ("missing-time", _drop(("time",)), "time", ["missing"]),
    ("negative-dt", _set(("time", "dt"), -1.0), "time.dt", ["given -1", "> 0"]),
    ("string-dt", _set(("time", "dt"), "fast"), "time.dt", ["given 'fast'", "a number"]),
    ("end-not-multiple", _set(("time", "end"), 0.0100001), "time.end", ["multiple of dt"]),
    ("bad-kind", _set((*S0, "kind"), "plate"), "structures[0].kind", ["given 'plate'", "'beam'", "'shell'"]),
    ("bad-nodes", _set((*S0, "elements", "nodes"), 4), "structures[0].elements.nodes", ["given 4", "2 or 3"]),
    ("float-count", _set((*S0, "elements", "count"), 2.5), "structures[0].elements.count", ["an integer"]),
    ("bad-shape", _set((*S0, "section", "shape"), "hexagon"), "structures[0].section.shape", ["'circle'"]),
    (
        "unknown-material",
        _set((*P0, "material"), "partcle"),
        "dem.particles[0].material",
        ["given 'partcle'", "did you mean 'particle'"],
    ),
    (
        "particle-outside",
        _set((*P0, "position"), [1.0, 0.0, 0.45]),
        "dem.particles[0].position",
        ["inside dem.domain"],
    ),
    ("short-vector", _set((*P0, "velocity"), [1.0, 2.0]), "dem.particles[0].velocity", ["3 numbers"]),
    (
        "unknown-structure",
        _set(("contact", 0, "between"), ["particle", "road"]),
        "contact[0].between[1]",
        ["given 'road'", "did you mean 'rod'"],
    ),
    (
        "bad-contact-model",
        _set(("contact", 0, "model"), "hooke"),
        "contact[0].model",
        ["'hertz'", "'penalty'"],
    ),
    ("penalty-no-stiffness", _drop(("contact", 0, "stiffness")), "contact[0]", ["stiffness in N/m"]),
    ("no-contact-entry", _set(("contact",), []), "contact", ["no contact between material 'particle'"]),
    (
        "static-beam-with-damping",
        lambda d: d["structures"][0].update(integrator={"scheme": "static"}, damping={"stiffness": 1e-4}),
        "structures[0].damping",
        ["stiffness 0.0001) with integrator.scheme static", "expected no damping"],
    ),
    (
        "poisson-too-large",
        _set(("dem", "materials", "particle", "poisson"), 0.7),
        "dem.materials.particle.poisson",
        ["given 0.7", "< 0.5"],
    ),
    ("injection-name", _set(("name",), "x; run 100"), "name", ["given 'x; run 100'", "letters, digits"]),
    (
        "injection-material-key",
        lambda d: d["dem"]["materials"].update({"shell rm": d["dem"]["materials"]["particle"]}),
        "dem.materials.shell rm",
        ["letters, digits"],
    ),
    (
        "bad-relaxation",
        _set(("coupling", "relaxation"), "aitkin"),
        "coupling.relaxation.method",
        ["'aitken'"],
    ),
    ("output-not-multiple", _set(("output", "every"), 3e-6), "output.every", ["multiple of dt"]),
    (
        "two-places",
        _set((*S0, "supports", 0, "box"), [[0, 0, 0], [1, 1, 1]]),
        "structures[0].supports[0]",
        ["exactly one of at, box, group"],
    ),
    (
        "rod-outside-domain",
        _set((*S0, "geometry", "end"), [0.0, 0.0, 5.0]),
        "structures[0].geometry",
        ["inside dem.domain"],
    ),
    ("inverted-domain", _set(("dem", "domain"), [[0, 0, 0], [-1, 1, 1]]), "dem.domain", ["min < max"]),
    ("zero-substeps", _set(("coupling", "substeps"), 0), "coupling.substeps", ["given 0", ">= 1"]),
    ("dem-without-particles", _set(("dem", "particles"), []), "dem.particles", ["given no particles"]),
    (
        "particle-inside-rod",
        _set((*P0, "position"), [0.03, 0.0, 0.45]),
        "dem.particles[0].position",
        ["from the axis of structure 'rod'", ">= 0.035 m"],
    ),
    (
        "end-of-step-with-substeps",
        lambda d: d["coupling"].update(dem_loads="end_of_step", substeps=2),
        "coupling.dem_loads",
        ["end_of_step with 2 sub-steps"],
    ),
    (
        "bad-fix",
        _set((*S0, "supports", 0, "fix"), "everything"),
        "structures[0].supports[0].fix",
        ["expected all, translations, rotations"],
    ),
    (
        "bad-dof",
        _set((*S0, "supports", 0, "fix"), ["ux", "ww"]),
        "structures[0].supports[0].fix",
        ["given ['ux', 'ww']", "ux, uy, uz, rx, ry, rz"],
    ),
    ("bool-for-number", _set(("time", "dt"), True), "time.dt", ["given true", "a number"]),
    (
        "bool-for-count",
        _set((*S0, "elements", "count"), True),
        "structures[0].elements.count",
        ["given true"],
    ),
    (
        "unknown-region",
        lambda d: d["dem"]["particles"].append(
            {"material": "particle", "radius": 0.01, "count": 5, "region": {"sphere": 1.0}}
        ),
        "dem.particles[1].region.sphere",
        ["unknown key 'sphere'"],
    ),
    (
        "wall-mesh-not-a-string",
        _set(("dem", "walls"), [{"mesh": 3}]),
        "dem.walls[0].mesh",
        ["given 3", "a string"],
    ),
]


@pytest.mark.parametrize("case", BAD, ids=[b[0] for b in BAD])
def test_bad_scene(case):
    _, mutate, path, fragments = case
    d = copy.deepcopy(BASE)
    mutate(d)
    with pytest.raises(ConfigError) as info:
        parse_scene(d)
    msg = str(info.value)
    assert info.value.path == path, msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    assert "\n" not in msg and "Traceback" not in msg


def test_dt_over_the_contact_limit_is_refused_by_validate(tmp_path):
    """The penalty limit is the DEM adapter's (gipsy_liggghts.timestep), checked by `gipsy validate`."""
    from gipsy_cosim.assembly import Assembly

    d = copy.deepcopy(BASE)
    d["time"].update(dt=2e-5, end=0.01)
    d["output"].update(every=2e-5)
    scene = parse_scene(d)
    with pytest.raises(ConfigError) as info:
        Assembly(scene, CASE.parent, tmp_path)
    msg = str(info.value)
    assert info.value.path == "time.dt", msg
    for frag in ["exceeds the contact limit 9.83e-06 s", "1.41e+07 N/m", "coupling.substeps"]:
        assert frag in msg, f"{frag!r} not in {msg!r}"


def test_at_least_fifteen_bad_scenes():
    assert len(BAD) >= 15


def test_yaml_syntax_error_names_the_line(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("name: x\ntime: {dt: 1e-3, end: [\n")
    with pytest.raises(ConfigError, match=r"YAML syntax error at line \d+"):
        load_scene(f)


def test_missing_file_and_missing_mesh(tmp_path):
    with pytest.raises(ConfigError, match="expected an existing scene file"):
        load_scene(tmp_path / "nope.yaml")
    d = {
        "name": "s",
        "time": {"dt": 1e-3, "end": 1e-2},
        "structures": [
            {
                "name": "p",
                "kind": "shell",
                "mesh": "absent.msh",
                "thickness": 1e-3,
                "material": {"young": 7e10, "poisson": 0.3, "density": 2700},
            }
        ],
    }
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError, match="expected an existing mesh file") as info:
        load_scene(f)
    assert info.value.path == "structures[0].mesh"


def test_bad_override():
    with pytest.raises(ConfigError, match="expected key.path=value"):
        apply_overrides({}, ["time.dt"])
    with pytest.raises(ConfigError, match="expected a list index or the name"):
        apply_overrides(copy.deepcopy(BASE), ["structures.road.model=linear"])
