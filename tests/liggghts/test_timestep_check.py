# SPDX-License-Identifier: GPL-3.0-or-later
"""The DEM time-step check (gipsy_liggghts.timestep), as ``gipsy validate`` says it.

Only contacts that can occur are checked; a message is said only for a limit dt exceeds, and it
names that limit's value, the margin, the pair and the YAML path. The limits are recomputed here
from their closed forms (Rayleigh time, pi sqrt(m/k) / 10, 0.5 sqrt(m/k)).
"""

from __future__ import annotations

import math
import re

import pytest
import yaml

from gipsy_cosim.geometry import sphere_mass
from tests.support.processes import gipsy

R, RHO, E, NU = 0.005, 2500.0, 1e7, 0.3
KN = 1e4


def rayleigh(r: float = R, young: float = E) -> float:
    g = young / (2 * (1 + NU))
    return math.pi * r * math.sqrt(RHO / g) / (0.1631 * NU + 0.8766)


def _scene(dt: float, n: int = 1, model: str = "penalty", young: float = E) -> dict:
    parts = [
        {"material": "glass", "radius": R, "position": [0.0, 0.03 * k - 0.03, R + 1e-4]} for k in range(n)
    ]
    contact = [{"between": ["glass", "glass"], "model": "penalty", "stiffness": KN}] if n > 1 else []
    wall = {"between": ["glass", "plate"], "model": model} | ({"stiffness": KN} if model == "penalty" else {})
    return {
        "name": "dt_check",
        "time": {"dt": dt, "end": 10 * dt},
        "output": {"every": dt, "paraview": False},
        "dem": {
            "domain": [[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]],
            "gravity": [0.0, 0.0, -9.81],
            "materials": {
                "glass": {"young": young, "poisson": NU, "density": RHO},
                "plate": {"young": E, "poisson": NU, "density": RHO},
            },
            "particles": parts,
            "walls": [{"plane": True, "point": [0, 0, 0], "normal": [0, 0, 1], "material": "plate"}],
        },
        "contact": [wall, *contact],
    }


def _validate(tmp_path, scene: dict):
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    res = gipsy("validate", str(path))
    return res.returncode, [s for s in res.stderr.splitlines() if "dt = " in s]


def _said_limits(lines: list[str]) -> list[tuple[float, float]]:
    """(dt, limit) of every 'dt = X s exceeds ... Y s' line."""
    out = []
    for s in lines:
        m = re.search(r"dt = ([0-9.e+-]+) s exceeds (?:the [A-Za-z ]+?|the limit) ([0-9.e+-]+) s", s)
        assert m, f"not of the form 'dt = X s exceeds ... Y s': {s}"
        out.append((float(m.group(1)), float(m.group(2))))
    return out


@pytest.mark.engine
def test_one_particle_with_a_penalty_wall_gets_no_hertz_check(tmp_path):
    """dt = 2 Rayleigh times: no error, since no Hertz contact can occur (one particle)."""
    m = sphere_mass(RHO, R)
    dt = 2 * rayleigh(young=1e9)  # 8.6e-5 s, inside the penalty limit 0.5 sqrt(m/k) = 1.8e-4 s
    assert dt < 0.5 * math.sqrt(m / KN)
    code, lines = _validate(tmp_path, _scene(dt, young=1e9))
    assert code == 0, lines
    assert not any("Rayleigh" in s or "Hertz" in s for s in lines), lines
    # and the penalty contact is resolved (pi sqrt(m/k) / 10 = 1.1e-4 s > dt: no warning either)
    assert dt < math.pi * math.sqrt(m / KN) / 10 and not lines, lines


@pytest.mark.engine
def test_rayleigh_error_names_the_pair_the_limit_and_the_path(tmp_path):
    dt = 2 * rayleigh()
    code, lines = _validate(tmp_path, _scene(dt, model="hertz"))
    assert code == 2, lines
    (line,) = lines
    ((said_dt, limit),) = _said_limits(lines)
    assert math.isclose(limit, rayleigh(), rel_tol=2e-3), (limit, rayleigh())  # 3 digits printed
    assert said_dt > limit and "by a factor 2" in line, line
    assert "(glass-dem.walls[0], dem.materials.glass)" in line, line
    assert line.startswith("gipsy validate: error: time.dt:"), line


@pytest.mark.engine
def test_warnings_name_the_limit_they_exceed(tmp_path):
    """Between 20 % of the Rayleigh time and it: a warning that says the 20 % limit (not 'above
    the Rayleigh time.), with the margin, pair and path."""
    t_r = rayleigh()
    dt = 0.3 * t_r
    code, lines = _validate(tmp_path, _scene(dt, model="hertz"))
    assert code == 0, lines
    said = _said_limits(lines)
    assert all(d > lim for d, lim in said), lines  # never 'exceeds' a limit it does not exceed
    ray = [s for s in lines if "Rayleigh" in s]
    assert len(ray) == 1 and f"the limit {0.2 * t_r:.3g} s = 20 % of the Rayleigh time {t_r:.3g} s" in ray[0]
    assert "by 50 %" in ray[0] and "glass-dem.walls[0], dem.materials.glass" in ray[0], ray[0]


@pytest.mark.engine
def test_penalty_pair_warning_and_error_between_particles(tmp_path):
    """Two particles: the particle-particle penalty (m/2) is checked, named by its contact entry."""
    m2 = sphere_mass(RHO, R) / 2
    soft, hard = math.pi * math.sqrt(m2 / KN) / 10, 0.5 * math.sqrt(m2 / KN)
    assert soft < hard
    code, lines = _validate(tmp_path, _scene(0.5 * (soft + hard), n=2))
    assert code == 0, lines
    (line,) = [s for s in lines if "glass-glass" in s]
    ((dt, limit),) = _said_limits([line])
    assert math.isclose(limit, soft, rel_tol=2e-3) and dt > limit, line
    assert "(glass-glass, contact[1])" in line and "exceeds the contact limit" not in line, line
    code, lines = _validate(tmp_path, _scene(1.2 * hard, n=2))
    assert code == 2, lines
    assert f"exceeds the contact limit {hard:.3g} s" in lines[0] and "by 20 %" in lines[0], lines
    assert "(glass-glass, contact[1])" in lines[0], lines
