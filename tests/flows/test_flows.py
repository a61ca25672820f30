# SPDX-License-Identifier: GPL-3.0-or-later
"""Particle inflow and outflow through the real LIGGGHTS (dem.inlets, dem.outlets; marked mpi: 1 and 2 ranks).

Each test runs the scene in this process on every rank of the world communicator (serially, or
under ``mpirun -n 2`` with particles created on both ranks) and checks an independent reference:

* the count inserted is rate x time (a count: the inlet's schedule, not read from the engine);
* mass in - mass out (outlets + boundary) - mass in the domain = 0, the last from the particles
  present in results.h5 (finite rows) and their radii, ``density 4/3 pi r^3``;
* newly inserted spheres overlap neither each other, nor the particles there, nor a wall;
* a sphere falling freely from rest reaches the outlet at t* = sqrt(2 h / g) (velocity Verlet is
  exact for a constant force, so the step is the first t_k >= t*) and is removed at the next step.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tests.paraview.vtkhdf_read import check_layout, steps
from tests.support.results import run_and_read

SCENE = Path(__file__).parent / "scenes" / "inflow.yaml"
RATE, RADIUS, DENSITY, SPEED, DT = 2000.0, 0.002, 2500.0, 2.0, 2.0e-5
MASS = DENSITY * 4.0 / 3.0 * math.pi * RADIUS**3
# the inlet's period: one lattice cell 2 r (1 + 0.05) + r / 2 (+1e-9) at the inlet speed
PERIOD = (2 * RADIUS * 1.05 + 0.5 * RADIUS) * (1 + 1e-9) / SPEED


def _run(out: Path, comm, overrides: dict | list | None = None, source=SCENE) -> dict[str, np.ndarray]:
    """Run the scene here on every rank; results.h5's datasets (read by rank 0, sent to all)."""
    return run_and_read(source, overrides, out, comm)


def _present(r: dict) -> np.ndarray:
    return np.all(np.isfinite(r["particles/position"]), axis=2)  # (frames, ids)


@pytest.mark.engine
@pytest.mark.mpi
def test_inserted_count_is_rate_times_time(tmp_out, comm):
    r = _run(tmp_out / "count", comm, {"time.end": 0.03, "dem.outlets": []})  # none leaves
    t = r["time"]
    n = r["flows/inlets/count_total"][:, 0]
    # exact at the end (stop = time.end): floor(rate x 0.03 s) = 60
    assert n[-1] == math.floor(RATE * 0.03 + 1e-9) == 60
    # on the way: each batch brings the count to rate x (the next batch's time): never behind
    # rate x t, never ahead of it by more than one period and one step
    assert np.all(n >= np.floor(RATE * t + 1e-9))
    assert np.all(n <= np.floor(RATE * (t + PERIOD + DT) + 1e-9))
    # the mass in is the count's mass (every sphere of radius 2 mm): 1e-12 relative (sum round-off)
    assert abs(r["flows/inlets/mass_total"][-1, 0] - 60 * MASS) <= 1e-12 * 60 * MASS
    # results.h5 holds the 60 reserved ids; a frame shows those inserted by then
    assert r["particles/id"].shape == (60,) and np.array_equal(_present(r).sum(axis=1), n)
    assert np.array_equal(r["flows/particles"], n)
    # the energy the stream brings in is booked as external work: a free stream (velocity Verlet
    # exact under gravity, each new sphere starting with its weight as the last step's force)
    # injects nothing but round-off; 1e-9 of the kinetic energy (observed ~1e-13)
    inj, ke = r["energy/injected"], r["energy/kinetic_particles"]
    print(f"free stream: injected {np.abs(inj).max():.3g} J of {ke.max():.3g} J kinetic")
    assert np.abs(inj).max() <= 1e-9 * ke.max()
    # the ParaView series holds the same varying set per frame, by id (rank 0 wrote it)
    if comm.rank == 0:
        series = tmp_out / "count" / "paraview" / "particles.vtkhdf"
        assert check_layout(series) == len(t)
        for k, st in enumerate(steps(series)):
            ids = r["particles/id"][_present(r)[k]]
            assert np.array_equal(np.sort(st.point_data["id"]), ids), k
            assert np.array_equal(st.points, r["particles/position"][k][_present(r)[k]]) or len(ids) == 0


@pytest.mark.engine
@pytest.mark.mpi
def test_mass_balance_with_outlet_and_boundary(tmp_out, comm):
    # 0.06 s: the first spheres reach the outlet at z = 0.04 after ~0.021 s
    r = _run(tmp_out / "balance", comm, {"time.end": 0.06})
    out_total = r["flows/outlets/count_total"][:, 0]
    assert out_total[-1] >= 40, "the outlet removed spheres"
    present = _present(r)
    radii = r["particles/radius"]
    mass_here = (present * (DENSITY * 4.0 / 3.0 * math.pi * radii**3)).sum(axis=1)
    m_in = r["flows/inlets/mass_total"][:, 0]
    m_out = r["flows/outlets/mass_total"][:, 0] + r["flows/boundary/mass_total"]
    # 1e-12 of the mass in: sums of a hundred masses of 8e-5 kg (round-off 1e-16 each)
    assert np.abs(m_in - m_out - mass_here).max() <= 1e-12 * m_in[-1]
    c_in = r["flows/inlets/count_total"][:, 0]
    c_out = out_total + r["flows/boundary/count_total"]
    assert np.array_equal(c_in - c_out, present.sum(axis=1))
    # the per-interval rows add up to the totals
    assert np.array_equal(np.cumsum(r["flows/outlets/count"][:, 0]), out_total)
    assert math.floor(RATE * 0.06 + 1e-9) == c_in[-1] == 120


@pytest.mark.engine
@pytest.mark.mpi
def test_inserted_spheres_overlap_nothing(tmp_out, comm):
    # every step a frame; a side wall at x = -0.025 (normal +x), 5 mm from the insertion volume
    wall = {"plane": True, "point": [-0.025, 0.0, 0.0], "normal": [1.0, 0.0, 0.0], "material": "glass"}
    sets = {"time.end": 0.012, "output.every": DT, "output.paraview": "none", "dem.walls": [wall]}
    r = _run(tmp_out / "overlap", comm, sets)
    x, present, rad = r["particles/position"], _present(r), r["particles/radius"]
    first = np.argmax(present, axis=0)  # the frame each id appears in (one step after its insertion)
    seen = present.any(axis=0)
    assert seen.sum() == math.floor(RATE * 0.012 + 1e-9)
    worst = np.inf
    for k in np.unique(first[seen]):
        new = np.flatnonzero(seen & (first == k))
        here = np.flatnonzero(present[k])
        d = np.linalg.norm(x[k][new][:, None, :] - x[k][here][None, :, :], axis=2)
        gap = d - (rad[new, None] + rad[None, here])
        gap[new[:, None] == here[None, :]] = np.inf
        worst = min(worst, float(gap.min()))
        # the wall: centre at least one radius from its plane, on its particle side
        assert np.all(x[k, new, 0] - (-0.025) >= rad[new])
    print(f"smallest gap of a new sphere to another: {worst:.3g} m")
    # 0 allowed to round-off (1e-12 m): the cells keep spheres apart by at least r / 4 + the gap
    assert worst >= -1e-12


@pytest.mark.engine
@pytest.mark.mpi
def test_free_fall_into_outlet_at_closed_form_time(tmp_out, comm):
    z0, top, g = 0.042, 0.04, 9.81  # t* = 20.19 ms: step 1010 of 20 us (t* / dt = 1009.6)
    scene = {
        "name": "drop",
        "time": {"dt": DT, "end": 0.0206},
        "output": {"every": DT, "paraview": "none"},
        "dem": {
            "domain": [[-0.03, -0.03, 0.0], [0.03, 0.03, 0.1]],
            "gravity": [0.0, 0.0, -g],
            "materials": {"glass": {"young": 1.0e7, "poisson": 0.25, "density": DENSITY}},
            "particles": [{"material": "glass", "radius": RADIUS, "position": [0.0, 0.0, z0]}],
            "outlets": [{"box": [[-0.03, -0.03, 0.0], [0.03, 0.03, top]]}],
        },
    }
    r = _run(tmp_out / "drop", comm, source=scene)
    t_star = math.sqrt(2 * (z0 - top) / g)
    k = math.ceil(t_star / DT)  # the first step whose end has the centre in the outlet
    assert 0.05 < t_star / DT - (k - 1) < 0.95, "t* not too close to a step (round-off)"
    t, z = r["time"], r["particles/position"][:, 0, 2]
    ik = int(np.flatnonzero(np.isclose(t, k * DT, rtol=0, atol=1e-3 * DT))[0])
    assert z[ik - 1] > top >= z[ik]  # crossed during step k (frame ik is its end)
    # the frame values follow x = z0 - g t^2 / 2 (Verlet's exact answer): 1e-12 m
    assert abs(z[ik] - (z0 - 0.5 * g * t[ik] ** 2)) <= 1e-12
    count = r["flows/outlets/count_total"][:, 0]
    assert count[ik] == 0 and count[ik + 1] == 1  # removed at the start of step k + 1
    assert np.isnan(z[ik + 1]) and abs(r["flows/outlets/mass_total"][-1, 0] - MASS) <= 1e-15
    assert r["flows/boundary/count_total"][-1] == 0
    # without the outlet, the domain's floor removes it (LIGGGHTS' lost atoms), counted too
    scene["dem"]["particles"][0]["position"] = [0.0, 0.0, 0.0025]  # leaves z = 0 after 22.6 ms
    scene["dem"]["outlets"] = [{"box": [[0.02, 0.02, 0.09], [0.03, 0.03, 0.1]]}]  # out of its way
    scene["time"]["end"], scene["output"]["every"] = 0.03, 0.01
    r = _run(tmp_out / "floor", comm, source=scene)
    assert r["flows/boundary/count_total"][-1] == 1
    assert abs(r["flows/boundary/mass_total"][-1] - MASS) <= 1e-15
    assert np.isnan(r["particles/position"][-1, 0, 2])


@pytest.mark.engine
@pytest.mark.mpi
def test_mass_rate_inserts_mass_rate_times_time(tmp_out, comm):
    import yaml

    scene = yaml.safe_load(SCENE.read_text())
    inlet = scene["dem"]["inlets"][0]
    inlet.pop("rate")
    inlet.pop("radius")
    inlet.update(mass_rate=0.1, distribution={"min": 0.0015, "max": 0.002})
    scene["time"]["end"], scene["dem"]["outlets"] = 0.03, []
    r = _run(tmp_out / "mass", comm, source=scene)
    m = r["flows/inlets/mass_total"][:, 0]
    # the inlet's spheres (radii drawn beforehand) are taken while the mass stays at most
    # mass_rate x (stop - start) = 3 g: at the end short of it by less than the heaviest sphere
    assert 0.1 * 0.03 - MASS < m[-1] <= 0.1 * 0.03 * (1 + 1e-12)
    # independent: the mass of the spheres present (radii from results.h5) is the mass in
    present = _present(r)
    here = (present * (DENSITY * 4.0 / 3.0 * math.pi * r["particles/radius"] ** 3)).sum(axis=1)
    assert np.abs(here - m).max() <= 1e-12 * m[-1]
    assert len(np.unique(r["particles/radius"])) > 1  # the distribution's five radii
