# SPDX-License-Identifier: GPL-3.0-or-later
"""Stability at the extremes: each case gives a correct answer or stops with the limit and the fix.

The scene is paper case 6.1 (cases/rod_impact/case.yaml) with ``--set`` overrides. Runs with the
real engines use the linear rod over a short window and are checked against the independent
modal-superposition reference (tests/coupling/beam_reference.py, exact in time). Blow-up during a
run is provoked with the analytic stand-ins (tests/coupling/fakes.py): a structure much lighter
than the particle makes the explicit staggering unstable (added-mass instability), which no
pre-run check can rule out.

Shell thickness down to L/t = 1e4 (locking): tests/studies/test_shell_thin.py. Rotations beyond
2 pi are tested statically by the beam engineer
(tests/beam/test_beam_static.py::test_end_moment_rolls_the_cantilever_into_circles, two full
turns); no coupled roll-up check was added.
"""

from __future__ import annotations

import copy
import math
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "coupling"))
from beam_reference import particle_on_rod  # noqa: E402
from fakes import PenaltyDem, SpringMass  # noqa: E402

from gipsy_cosim import stability  # noqa: E402
from gipsy_cosim.assembly import Assembly, Engines  # noqa: E402
from gipsy_cosim.cli import main as gipsy  # noqa: E402
from gipsy_cosim.coupling import StructureLink  # noqa: E402
from gipsy_cosim.errors import ConfigError, DivergenceError  # noqa: E402
from gipsy_cosim.run import Simulation  # noqa: E402
from gipsy_cosim.scene import load_scene, parse_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "rod_impact" / "case.yaml"
PLATE = ROOT / "tests" / "coupling" / "scenes" / "drop_on_plate.yaml"
K_PAPER = 1.41e7
M_P = 1300.0 * 4.0 / 3.0 * math.pi * 0.01**3  # 5.45e-3 kg
OMEGA = math.sqrt(K_PAPER / M_P)
DT_RESOLVE = 0.5 / OMEGA  # the penalty limit (omega dt <= 0.5, gipsy_liggghts.timestep), 9.83e-6 s
DT_STABLE = 2.0 / OMEGA  # the explicit (Verlet) stability limit 2 sqrt(m/k), 3.93e-5 s


def _msg(overrides: list[str], case: Path = CASE) -> str:
    """The ConfigError message of a scene that must be refused before any engine starts.

    The checks of ``gipsy validate``: the scene's, the adapters' plans (the DEM time-step limits)
    and the stability limits (:func:`gipsy_cosim.stability.check_scene`, run last by the assembly).
    """
    with pytest.raises(ConfigError) as exc:
        scene, _ = load_scene(case, overrides)
        Assembly(scene, case.parent, case.parent / "unused_out")
    return str(exc.value)


# ----------------------------------------------------------------------------- refused before the run
def test_stiffness_x1e3_is_refused_with_the_limit_and_the_fix():
    m = _msg([f"contact.0.stiffness={K_PAPER * 1e3}"])
    assert "exceeds the contact limit 3.11e-07 s for penalty 1.41e+10 N/m" in m, m
    assert "coupling.substeps" in m, m


def test_stiffness_x1e_3_is_refused_by_the_impact_overlap():
    # 60 m/s through 1.41e4 N/m: overlap v sqrt(m/k) = 37 mm, 3.7 particle radii (it would pass
    # between the rod's contact spheres).
    m = _msg([f"contact.0.stiffness={K_PAPER * 1e-3}"])
    assert "would overlap 0.0373 m = 3.73 of its radius, beyond the limit 0.5" in m, m
    assert "expected stiffness >= 7.84e+05 N/m" in m, m  # m v^2 / (0.5 r)^2


def test_speed_x10_is_refused_by_the_impact_overlap():
    m = _msg(["dem.particles.0.velocity=[-600.0, 0.0, 0.0]"])
    assert "at 600 m/s would overlap 0.0118 m = 1.18 of its radius" in m, m
    assert "expected stiffness >= 7.84e+07 N/m" in m, m


def test_refused_scene_exits_before_any_engine(tmp_path, capsys):
    code = gipsy(["run", str(CASE), "--out", str(tmp_path), "--set", f"contact.0.stiffness={K_PAPER * 1e-3}"])
    assert code == ConfigError.exit_code
    assert "beyond the limit 0.5" in capsys.readouterr().err
    assert not (tmp_path / "results.h5").exists()  # refused before the engines and the output
    assert (
        gipsy(["validate", str(CASE), "--set", f"contact.0.stiffness={K_PAPER * 1e-3}"])
        == ConfigError.exit_code
    )
    assert "beyond the limit 0.5" in capsys.readouterr().err


@pytest.mark.parametrize("factor", [0.5, 1.0, 2.0])
def test_dt_at_multiples_of_the_dem_stability_limit_is_refused(factor):
    # The DEM adapter asks omega dt <= 0.5, four times inside the Verlet stability limit omega dt < 2, so
    # 0.5x, 1x and 2x that limit are all refused, with the limit and the fix in the message.
    dt = factor * DT_STABLE
    m = _msg([f"time.dt={dt!r}", f"time.end={100 * dt!r}", f"output.every={dt!r}"])
    assert "exceeds the contact limit 9.83e-06 s" in m and "use dt <= 9.83e-06 s" in m, m
    assert "coupling.substeps" in m, m


def test_travel_per_step_limit():
    # 600 m/s with a stiff enough contact and dt = 3.6e-6 s inside its penalty limit (3.69e-6 s):
    # 2.16 mm per step, more than 0.2 radius.
    m = _msg(
        [
            "dem.particles.0.velocity=[-600.0, 0.0, 0.0]",
            "contact.0.stiffness=1.0e8",
            "time.dt=3.6e-6",
            "time.end=3.6e-4",
            "output.every=3.6e-6",
        ]
    )
    assert "moves 0.00216 m per step, more than 0.2 of its radius" in m, m
    assert "expected dt <= 3.33e-06 s" in m, m


@pytest.mark.parametrize(
    ("override", "path"),
    [
        ("structures.rod.material.density=0", "structures[0].material.density"),
        ("structures.rod.material.young=0", "structures[0].material.young"),
        ("structures.rod.section.radius=0", "structures[0].section.radius"),
        ("dem.particles.0.radius=0", "dem.particles[0].radius"),
        ("dem.materials.particle.density=0", "dem.materials.particle.density"),
    ],
)
def test_zero_mass_or_size_is_a_validation_error(override, path):
    with pytest.raises(ConfigError) as exc:
        load_scene(CASE, [override])
    assert exc.value.path == path, (exc.value.path, str(exc.value))
    assert "given 0" in str(exc.value), str(exc.value)


def test_zero_shell_thickness_is_a_validation_error():
    with pytest.raises(ConfigError) as exc:
        load_scene(PLATE, ["structures.0.thickness=0"])
    assert exc.value.path == "structures[0].thickness", (exc.value.path, str(exc.value))


def test_particle_starting_inside_the_rod_is_refused():
    with pytest.raises(ConfigError) as exc:
        load_scene(CASE, ["dem.particles.0.position=[0.02, 0.0, 0.45]"])
    assert exc.value.path == "dem.particles[0].position"
    assert "expected a start outside its contact surface (distance >= 0.035 m)" in str(exc.value)


# ----------------------------------------------------------------------------- correct answers
def _run_rod(tmp: Path, overrides: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from gipsy_cosim.study import run_one

    path = run_one(CASE, ["structures.rod.model=linear", *overrides], tmp)
    with h5py.File(path, "r") as f:
        return f["time"][()], f["particles/velocity"][:, 0, 0], f["structures/rod/displacement"][()]


def _tip(u: np.ndarray, x0: np.ndarray) -> np.ndarray:
    return u[:, int(np.argmax(x0[:, 2])), 0]


@pytest.mark.engine
@pytest.mark.parametrize("factor", [0.5, 1.0])
def test_dt_at_and_below_the_contact_limit_gives_the_reference_rebound(tmp_path, factor):
    dt = factor * DT_RESOLVE * (1.0 - 1e-9)  # "at the limit": just inside it (round-off)
    n = round(3.0e-4 / dt)
    t, vp, _ = _run_rod(tmp_path, [f"time.dt={dt!r}", f"time.end={n * dt!r}", f"output.every={dt!r}"])
    ref = particle_on_rod(t, m=M_P, r=0.01, x0=0.040, v0=-60.0, k=K_PAPER)
    err = abs(vp[-1] - ref["vp"][-1]) / abs(ref["vp"][-1])
    # Observed 0.80 % at 0.5x and 0.18 % at 1x: not monotonic, because where inside a step the
    # contact (8.5 and 6.3 steps long here) ends jitters the rebound speed by up to ~1 %
    # (cases/rod_impact/README.md). Bound 2 %: above that jitter, far below the ~100 % of a particle
    # that passes through the rod or gains speed.
    assert err < 0.02, f"dt = {dt:.3g} s: rebound {vp[-1]:.4f} m/s, reference {ref['vp'][-1]:.4f} m/s"


@pytest.mark.engine
def test_speed_x10_with_the_suggested_stiffness_gives_the_reference(tmp_path):
    k = 1.0e8  # >= the 7.84e7 N/m the refusal suggests; dt = 2e-6 s resolves it (limit 3.7e-6 s)
    t, vp, u = _run_rod(
        tmp_path,
        ["dem.particles.0.velocity=[-600.0, 0.0, 0.0]", f"contact.0.stiffness={k}", "time.end=3.0e-4"],
    )
    ref = particle_on_rod(t, m=M_P, r=0.01, x0=0.040, v0=-600.0, k=k)
    err_v = abs(vp[-1] - ref["vp"][-1]) / abs(ref["vp"][-1])
    with h5py.File(tmp_path / "results.h5", "r") as f:
        x0 = f["structures/rod/reference_position"][()]
    tip = _tip(u, x0)
    err_tip = np.max(np.abs(tip - ref["tip"])) / np.max(np.abs(ref["tip"]))
    # Observed 0.43 % rebound and 2.7 % tip history over 0.3 ms; the paper's own setting (60 m/s,
    # 1.41e7 N/m) over the same window gives 0.06 % and 2.6 %: the fix keeps the paper's accuracy.
    # The contact lasts 11.6 steps here (31 at the paper's speed), hence the larger rebound error.
    # Bounds 1 % and 5 %: about twice the observed values.
    assert err_v < 0.01, (vp[-1], ref["vp"][-1])
    assert err_tip < 0.05, err_tip


# ----------------------------------------------------------------------------- blow-up while running
BASE = yaml.safe_load(CASE.read_text())
R_S, K_S = 0.025, 2.0e6


def _fake_sim(out: Path, mass: float, stiffness: float = K_PAPER, dem_cls: type = PenaltyDem) -> Simulation:
    """Case 6.1's scene with the analytic stand-ins: a spring-mass 'rod' of ``mass`` kg."""
    d = copy.deepcopy(BASE)
    d["time"]["end"] = 3e-4
    d["output"] = {"dir": "x", "every": 2e-5, "paraview": False}
    scene = parse_scene(d)
    st = SpringMass("rod", mass, K_S, (0.0, 0.0, 0.45), R_S)
    dem = dem_cls(M_P, 0.01, [(0.037, 0, 0.45)], [(-60.0, 0, 0)], stiffness)
    dem.add_surface("rod", R_S, 1)
    dem.initialize()
    link = StructureLink(st, "rod", contact_radius=R_S)
    engines = Engines(dem, [st], [link])
    return Simulation(scene, yaml.safe_dump(d), out, engines, monitor=stability.RunMonitor())


def _frames(out: Path) -> tuple[np.ndarray, np.ndarray]:
    with h5py.File(out / "results.h5", "r") as f:  # readable: the run closed it
        return f["time"][()], f["energy/injected"][()]


def test_energy_growth_stops_the_run_and_keeps_the_last_good_output(tmp_path):
    # A 0.3 g structure against the 5.4 g particle: the lagged load pumps energy in (x12 by step 65
    # without the monitor).
    sim = _fake_sim(tmp_path, mass=3e-4)
    with pytest.raises(
        DivergenceError, match=r"the coupling injected .* J, more than 0.25 of the energy"
    ) as exc:
        sim.run()
    assert "results.h5 keeps every frame" in str(exc.value)
    t, injected = _frames(tmp_path)
    assert exc.value.step < sim.scene.n_steps and len(t) == exc.value.step // 10 + 1
    # the stop comes at the first frame past the threshold: the frame before is below it
    e0 = 0.5 * M_P * 60.0**2
    assert injected[-2] < 0.25 * sim.monitor.energy_scale < injected[-1], (
        injected / e0,
        sim.monitor.energy_scale,
    )


@pytest.mark.parametrize("long_runs", [False, True])
def test_stable_run_is_not_stopped(tmp_path, long_runs):
    sim = _fake_sim(tmp_path, mass=0.05)  # the coupling tests' structure: 4 % injected, no stop
    if not long_runs:
        sim._free.possible = lambda: False  # step by step (gipsy_cosim.free_run off)
    sim.run()
    n, out = sim.scene.n_steps, sim.scene.output_every
    frames = sum(1 for i in range(1, n + 1) if i % out == 0 or i == n)
    # checked every monitor.every steps and at every frame; a long run (the structure asleep and
    # out of reach, nothing to couple) is checked at its end, which is a frame or a multiple of
    # monitor.every: fewer checks, never fewer than the frames
    want = sum(1 for i in range(1, n + 1) if i % sim.monitor.every == 0 or i % out == 0 or i == n)
    if long_runs:
        runs, checks = sim._free.runs, sim.monitor.checks
        assert runs > 0 and frames <= checks < want, (runs, checks)
    else:
        assert sim.monitor.checks == want and 0 < want < n
    assert len(_frames(tmp_path)[0]) == 16


class _NanDem(PenaltyDem):
    """Goes non-finite after 25 steps (as a DEM blow-up would)."""

    def advance(self, h: float) -> None:
        super().advance(h)
        if self.steps == 25:
            self.v[0, 0] = np.nan


def test_nan_stops_the_run(tmp_path):
    sim = _fake_sim(tmp_path, mass=0.05, dem_cls=_NanDem)
    with pytest.raises(DivergenceError, match="step 25 .*not finite") as exc:
        sim.run()
    assert exc.value.step == 25
    t, _ = _frames(tmp_path)
    assert np.allclose(t, 2e-5 * np.arange(3))  # frames at steps 0, 10, 20: all before the NaN


def test_penetration_stops_the_run(tmp_path):
    # A contact 1000x softer than the paper's, built without the pre-run check: the particle sinks
    # past half its radius into the contact sphere.
    sim = _fake_sim(tmp_path, mass=0.05, stiffness=K_PAPER * 1e-3)
    deep = r"penetrates structure 'rod' by 0\.[5-9]\d of its radius"
    with pytest.raises(DivergenceError, match=deep) as exc:
        sim.run()
    # it stops at the first check past 0.5 r: the gap closes at 60 m/s from 2 mm, 0.5 r deeper
    # takes (0.002 + 0.005) / 60 = 117 us at most (the soft spring hardly slows it): step 59,
    # and the monitor looks every `every` (5) steps: step <= 63
    assert exc.value.step <= 59 + sim.monitor.every - 1, exc.value.step


@pytest.mark.engine
@pytest.mark.parametrize("limits", [None, (0.1, 0.4)], ids=["default", "scene_limits"])
def test_real_light_rod_blow_up_is_stopped(tmp_path, capsys, limits):
    # The paper's rod with density 1 kg/m^3 (0.98 g, against the 5.4 g particle): the explicit
    # staggering's added-mass instability, with the real engines. No pre-run check catches it.
    # The scene's coupling.monitor sets where the run monitor warns and stops (default 3 %, 25 %).
    from gipsy_cosim.study import run_one

    warn, stop = limits or (0.03, 0.25)
    extra = [] if limits is None else [
        f"coupling.monitor.warn_growth={warn}", f"coupling.monitor.max_growth={stop}"
    ]
    with pytest.raises(DivergenceError, match="energy growth") as exc:
        run_one(
            CASE,
            ["structures.rod.model=linear", "structures.rod.material.density=1", "time.end=4e-4", *extra],
            tmp_path,
        )
    step = exc.value.step
    assert 40 < step < 200, step  # after the contact starts (step 42), before the end
    assert "at the interface of structure 'rod'" in str(exc.value)  # the interface is named
    with h5py.File(tmp_path / "results.h5", "r") as f:  # closed cleanly, readable
        t, inj = f["time"][()], f["energy/injected"][()]
        u = f["structures/rod/displacement"][()]
    assert len(t) == step + 1 and np.all(np.isfinite(u))  # one frame per step, up to the stop
    e0 = 0.5 * M_P * 60.0**2
    assert inj[-2] < stop * e0 < inj[-1], inj[-3:] / e0  # stopped at the first frame past the limit
    err = capsys.readouterr().err
    assert f"warning from {100 * warn:g} %" in err, err  # said once, from the scene's level


def test_interface_gap_stops_a_run_whose_energy_audit_is_incomplete():
    """With 'injected' NaN (an incomplete audit) the monitor judges |W_structure - W_dem| against
    the larger of the two books and the peak particle kinetic energy so far: a stop just past
    max_growth of that scale, none just below, and the peak is remembered when the particles stop."""
    lim = stability.Limits()
    nan = float("nan")

    def frame(kin, w_s, w_d, injected=nan):
        return {"kinetic_particles": kin, "kinetic_structures": 0.0, "strain": 0.0, "contact": nan,
                "dissipated": nan, "external_work": nan, "injected": injected,
                "interface_work": w_s, "interface_work_dem": w_d}

    below, above = (1 - 1e-3) * lim.max_growth, (1 + 1e-3) * lim.max_growth
    mon = stability.RunMonitor()
    assert mon._energy(frame(1.0, 0.1, 0.1)) is None  # the books agree
    assert mon._energy(frame(1.0, 0.1, 0.1 + below)) is None  # the peak kinetic energy (1 J) is the scale
    msg = mon._energy(frame(0.0, 0.1, 0.1 + above))  # particles at rest: the peak still counts
    assert msg and f"disagree by {above:.3g} J" in msg, msg
    mon = stability.RunMonitor()  # no kinetic energy: the larger book (2 J) is the scale
    assert mon._energy(frame(0.0, 2.0, 2.0 * (1 - below))) is None
    assert mon._energy(frame(0.0, 2.0, 2.0 * (1 - above)))
    # a complete audit (injected finite) is judged by 'injected', not by the interface books
    complete = frame(1.0, 0.0, 10.0, injected=0.0) | {"contact": 0.0, "dissipated": 0.0, "external_work": 0.0}
    assert stability.RunMonitor()._energy(complete) is None
    # static structures: 'injected' is the trapezoidal rule's error on the load work, not judged;
    # the interface books still are
    quadrature = complete | {"kinetic_particles": 0.0, "interface_work": 0.0, "interface_work_dem": 0.0,
                             "strain": 1.8, "external_work": 1.3, "injected": 0.5}  # 0.5 J of 1.3 J
    assert stability.RunMonitor()._energy(quadrature) is not None
    assert stability.RunMonitor()._energy(quadrature, static=True) is None
    assert stability.RunMonitor()._energy(frame(0.0, 2.0, 2.0 * (1 - above)), static=True)


def test_growth_is_said_early_and_the_advice_names_what_the_scene_lacks(tmp_path, capsys):
    """4 % injected (the coupling tests' structure): a warning from 3 %, no stop; a stop names IQN-ILS
    when the scene iterates with Aitken already, and iterations when it does not iterate."""
    sim = _fake_sim(tmp_path / "warn", mass=0.05)
    sim.run()
    err = capsys.readouterr().err
    assert err.count("warning:") == 1 and "% of the energy" in err and "(warning from 3 %)" in err, err
    assert "use coupling.iterations > 1 with relaxation: iqn-ils" in err, err
    from types import SimpleNamespace as NS

    from gipsy_cosim.stability import _advice

    def advice(method: str, unconverged: int = 0) -> str:
        coupling = NS(iterations=10, relaxation=NS(method=method))
        sim = NS(scene=NS(coupling=coupling), coupling=NS(unconverged_steps=unconverged, step_index=50))
        return _advice(sim)

    assert "use coupling.relaxation: iqn-ils (this scene iterates with 'aitken')" in advice("aitken")
    assert advice("iqn-ils") == "reduce time.dt"
    assert advice("iqn-ils", 3).startswith("3 of 50 steps did not converge in 10 iterations")
