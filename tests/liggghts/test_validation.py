# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input is refused in Python, with "given X, expected Y", before anything reaches LIGGGHTS."""

from __future__ import annotations

import numpy as np
import pytest

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.packing import pack_positions
from gipsy_liggghts.shells import split_p2
from gipsy_liggghts.spec import (
    BeamSurface,
    BoxRegion,
    Contact,
    ContactRule,
    Material,
    Pack,
    Particle,
    PlaneWall,
    ShellSurface,
)
from gipsy_liggghts.timestep import check_timestep
from tests.support.liggghts_specs import sphere_spec

OUT = "/nonexistent/out"  # validation only: nothing is written


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Material(-1.0, 0.3, 2500, 0.5, 0.5), "young: given -1.0, expected a number > 0"),
        (lambda: Material(1e7, 0.6, 2500, 0.5, 0.5), "poisson: given 0.6, expected a number in"),
        (
            lambda: Material(1e7, 0.3, 2500, 0.05, 0.5),
            "restitution: given 0.05, expected a number in (0.05, 1.0]",
        ),
        (lambda: Contact("penalty"), "stiffness: given nothing for a penalty contact, expected kn > 0"),
        (lambda: Contact("hertz", stiffness=1e5), "expected none (Hertz takes stiffness"),
        (lambda: Contact("linear"), "model: given 'linear', expected 'hertz' or 'penalty'"),
        (lambda: Particle("glass", 0.01, (0, 0)), "position: given (0, 0), expected 3 finite numbers"),
        (lambda: Particle("glass", float("nan"), (0, 0, 0)), "radius: given nan, expected a finite number"),
        (
            lambda: PlaneWall("floor; shell rm -rf /", "z", 0.1, "glass"),
            "name: given 'floor; shell rm -rf /', expected a name",
        ),
        (
            lambda: sphere_spec(OUT, particles=[Particle("sand", 0.01, (0.5, 0.5, 0.5))]),
            "given material 'sand', expected one of ['glass']",
        ),
        (
            lambda: sphere_spec(OUT, particles=[Particle("glass", 0.01, (0.995, 0.5, 0.5))]),
            "expected a sphere inside the domain",
        ),
        (
            lambda: sphere_spec(OUT, walls=[PlaneWall("floor", "z", 1.5, "glass")]),
            "walls[0].position: given 1.5, expected a value",
        ),
        (lambda: ShellSurface("s", np.zeros((3, 3)), [[0, 1, 2]], "glass"), "degenerate triangle"),
        (
            lambda: ShellSurface("s", np.eye(3), [[0, 1, 3]], "glass"),
            "given node indices 0..3, expected 0..2",
        ),
        (
            lambda: BeamSurface("rod", 0.01, 3, "glass", positions=np.zeros((2, 3))),
            "given 2 centres, expected count = 3",
        ),
    ],
)
def test_bad_values_are_refused(make, message):
    with pytest.raises(ConfigError) as info:
        make()
    assert message in str(info.value), str(info.value)


def test_one_pair_law_for_particles_and_beams():
    beam = BeamSurface("rod", 0.01, 3, "glass", positions=[[0.2, 0.5, 0.5], [0.3, 0.5, 0.5], [0.4, 0.5, 0.5]])
    two = [Particle("glass", 0.01, (0.5, 0.5, 0.5)), Particle("glass", 0.01, (0.6, 0.6, 0.6))]
    rule = ContactRule(("glass", "rod"), Contact("penalty", stiffness=1e5))
    with pytest.raises(ConfigError, match="one contact model for all particle-particle and particle-beam"):
        sphere_spec(OUT, particles=two, beams=[beam], contacts=[rule])
    # one particle: no particle-particle pair
    sphere_spec(OUT, particles=two[:1], beams=[beam], contacts=[rule])


def test_pack_larger_than_its_region_is_refused():
    pack = Pack("glass", 1000, BoxRegion((0.1, 0.1, 0.1), (0.2, 0.2, 0.2)), radius=0.01)
    with pytest.raises(ConfigError, match=r"count: given 1000, expected at most \d+ spheres"):
        pack_positions(pack)
    x, r = pack_positions(Pack("glass", 50, BoxRegion((0.1, 0.1, 0.1), (0.3, 0.3, 0.3)), radius=0.01, seed=3))
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(50)
    assert d.min() >= 2 * 0.01 and np.all((x >= 0.11) & (x <= 0.29))  # no overlap, inside


def test_penalty_time_step_limit_names_the_limit_and_the_fix():
    # m = 2500 * 4/3 pi 0.01^3 = 1.05e-2 kg; k = 1.41e7: 0.5 sqrt(m / k) = 1.36e-5 s (omega dt <= 0.5)
    s = sphere_spec(
        OUT,
        dt=2e-4,
        walls=[PlaneWall("floor", "z", 0.1, "glass")],
        contacts=[ContactRule(("glass", "floor"), Contact("penalty", stiffness=1.41e7))],
    )
    with pytest.raises(ConfigError) as info:
        check_timestep(s)
    msg = str(info.value)
    assert "dt = 0.0002 s exceeds the contact limit 1.36e-05 s for penalty 1.41e+07 N/m" in msg, msg
    assert "use dt <=" in msg


def test_no_limit_is_said_that_dt_does_not_exceed():
    """Every message is 'dt = X s exceeds ... Y s' with X > Y; a speed beyond floating point
    (|v| = inf) gives no 'contact duration 0 s at inf m/s'."""
    import re
    import warnings

    floor = [PlaneWall("floor", "z", 0.1, "glass")]
    fast = [Particle("glass", 0.01, (0.5, 0.5, 0.5), (1e308, 1e308, 0.0))]
    for dt, parts in ((3e-4, None), (1e-6, fast)):
        extra = {"particles": parts} if parts else {}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_timestep(sphere_spec(OUT, dt=dt, walls=floor, **extra))
        for w in caught:
            text = str(w.message)
            m = re.match(r"dt = (\S+) s exceeds (?:the [A-Za-z ]+?) (\S+) s", text)
            assert m and float(m.group(1)) > float(m.group(2)), text
            assert " 0 s" not in text and "inf m/s" not in text, text


def test_rayleigh_limit_and_warning():
    floor = [PlaneWall("floor", "z", 0.1, "glass")]  # a Hertz contact it can make
    with pytest.raises(ConfigError, match="exceeds the Rayleigh time"):
        check_timestep(sphere_spec(OUT, dt=1e-2, walls=floor))
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_timestep(sphere_spec(OUT, dt=3e-4, walls=floor))  # Rayleigh time of this sphere: 8.7e-4 s
    texts = [str(w.message) for w in caught]
    assert any("20 % of the Rayleigh time" in t for t in texts), texts
    assert any("Hertz contact duration" in t for t in texts), texts  # 1.7e-3 s at 4.4 m/s: 6 steps
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_timestep(sphere_spec(OUT, dt=1e-2))  # alone in its box, it touches nothing
    assert not caught, [str(w.message) for w in caught]


def test_p2_split_keeps_orientation_and_nodes():
    tri6 = np.array([[0, 1, 2, 3, 4, 5]])
    x = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    sub = split_p2(tri6)
    assert sub.shape == (4, 3) and set(sub.ravel()) == set(range(6))
    n = np.cross(x[sub[:, 1]] - x[sub[:, 0]], x[sub[:, 2]] - x[sub[:, 0]])
    assert np.allclose(n, [0, 0, 1.0])  # each sub-triangle: area 1/2 of the parent's 2, same normal


@pytest.mark.parametrize("arrangement", ["random", "lattice"])
def test_pack_arrangements(arrangement):
    """``random`` (the default) leaves no two spheres on one vertical line; ``lattice`` stacks them
    in columns of spacing 2 r (1 + gap). Both: inside the region, no overlap, decided by the seed."""
    box = BoxRegion((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    pack = Pack("glass", 100, box, radius=0.005, seed=9, arrangement=arrangement)
    x, r = pack_positions(pack)
    assert np.array_equal(x, pack_positions(pack)[0])
    assert np.all((x - 0.005 >= -1e-12) & (x + 0.005 <= 0.1 + 1e-12))
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(len(x))
    assert d.min() >= 0.01 - 1e-12
    horizontal = np.linalg.norm(x[:, None, :2] - x[None, :, :2], axis=2) + np.eye(len(x))
    if arrangement == "lattice":
        assert np.sum(horizontal < 1e-9) > 0  # stacked exactly (the trap)
        assert np.allclose(np.diff(np.unique(np.round(x[:, 2], 9))), 0.01 * 1.05)  # layers 2 r (1 + gap)
    else:
        assert horizontal.min() > 1e-6  # no two on one vertical line (a measure-zero event)
        assert Pack("glass", 1, box, radius=0.005).arrangement.value == "random"  # the default


@pytest.mark.parametrize(("arrangement", "count"), [("random", 15), ("lattice", 40)])
def test_cylinder_pack_is_inside_and_deterministic(arrangement, count):
    from gipsy_liggghts.spec import CylinderRegion

    reg = CylinderRegion("z", (0.5, 0.5, 0.0), 0.1, 0.2, 0.4)
    pack = Pack(
        "glass", count, reg, radii=(0.01, 0.015), fractions=(0.5, 0.5), seed=4, arrangement=arrangement
    )
    x, r = pack_positions(pack)
    x2, r2 = pack_positions(pack)
    assert np.array_equal(x, x2) and np.array_equal(r, r2)  # the seed decides
    rho = np.hypot(x[:, 0] - 0.5, x[:, 1] - 0.5)
    assert np.all(rho + r <= 0.1 + 1e-12) and np.all(x[:, 2] - r >= 0.2) and np.all(x[:, 2] + r <= 0.4)
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(count)
    assert np.all(d >= r[:, None] + r[None] - 1e-12)  # no overlaps
    assert set(np.round(r, 6)) == {0.01, 0.015}


@pytest.mark.parametrize("folder", ["/tmp/out dir", "/tmp/out#x", "/tmp/$HOME", "/tmp/a'b", "/tmp/a&b"])
def test_output_folder_that_liggghts_would_parse_is_refused(folder):
    # The output folder appears inside generated 'fix mesh/surface file ...' commands.
    with pytest.raises(ConfigError, match="output_dir: given .* expected a path of letters"):
        sphere_spec(folder)
