# SPDX-License-Identifier: GPL-3.0-or-later
"""Stability limits: checks before a run and blow-up detection while it goes.

Before the run (:func:`check_scene`, no engine): limits that the LIGGGHTS adapter's
:mod:`~gipsy_liggghts.timestep` (Rayleigh time, Hertz duration, the penalty limit
omega dt <= 0.5) does not cover:

* **Overlap at impact.** A sphere of mass m hitting a much heavier structure at speed v through a
  linear spring k overlaps at most v sqrt(m / k); through a Hertz contact
  (15 m v^2 / (16 E* sqrt(R)))^(2/5). Beyond ``max_overlap`` (default 0.5) of the particle radius
  the contact model is outside its range (the force stays linear while the bodies would be
  crushed) and on a beam the particle may pass between contact spheres: an error that names the
  overlap, the limit and the stiffness (or speed) that would respect it.
* **Travel per DEM step.** A particle faster than ``max_travel`` (default 0.2) of its radius per DEM
  step can jump over a thin contact zone: an error with the dt that would respect it.

While the run goes (:class:`RunMonitor`, called by :class:`gipsy_cosim.run.Simulation` after each
step): non-finite particle states, penetration of a particle into a beam's contact sphere beyond
``max_overlap`` of its radius, and energy growth: the energy the scheme injected (``injected`` of
the energy audit) beyond ``max_growth`` of the energy the system can have (its mechanical energy at
the first frame plus the magnitude of the external work so far; where the audit is incomplete (a
path-following structure books no work of its loads), the gap between the structure's and the DEM's
books of the interface work against the larger of them and the peak particle kinetic energy). Case
6.1 injects 0.054 %; a rod 8000x lighter than the paper's injects 64 % in 0.4 ms and is stopped. From
``warn_growth`` (3 %) of that energy a warning is said once on stderr; past ``max_growth`` (25 %)
the run stops; both are :class:`Limits` fields, set from a scene by ``coupling.monitor:
{warn_growth, max_growth}``. The message names the interface whose two books of the work differ
most, and the advice names only what the scene does not use already: iterations, then IQN-ILS, then
a smaller step. It raises :class:`~gipsy_cosim.errors.DivergenceError` saying what happened, when,
and what to change; the run's ``finally`` closes ``results.h5`` with every frame written so far (the
last good output).
The decision is reduced over all ranks, so that every rank stops together.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError, DivergenceError
from gipsy_cosim.geometry import sphere_mass
from gipsy_cosim.scene import Beam

__all__ = ["Limits", "check_scene", "impact_overlap", "RunMonitor"]


@dataclass(frozen=True)
class Limits:
    """Thresholds of the stability checks (fractions of the particle radius, of the energy)."""

    max_overlap: float = 0.5  # overlap / particle radius, at impact (pre-run) and during the run
    max_travel: float = 0.2  # distance per DEM step / particle radius
    max_growth: float = 0.25  # injected energy / (initial mechanical energy + |external work|): stop
    warn_growth: float = 0.03  # the same ratio: say so once (stderr, rank 0) and go on


def _advice(sim: Any) -> str:
    """What to change, naming only what the scene does not use already."""
    c = sim.scene.coupling
    if c.iterations == 1:
        return "use coupling.iterations > 1 with relaxation: iqn-ils (or a smaller time.dt)"
    if c.relaxation.method != "iqn-ils":
        return f"use coupling.relaxation: iqn-ils (this scene iterates with {c.relaxation.method!r})"
    bad = sim.coupling.unconverged_steps
    if bad:
        return (
            f"{bad} of {sim.coupling.step_index} steps did not converge in {c.iterations} iterations: "
            "raise coupling.iterations or reduce time.dt"
        )
    return "reduce time.dt"


def _where(sim: Any) -> str:
    """The interface the energy books point at: the structure whose two books differ most.

    The structure books ``F . du`` of the loads it was given, the DEM the work of its contact
    forces on the moving surface; where they differ, the staggering created (or destroyed) the
    difference at that interface.
    """
    books = getattr(getattr(sim, "audit", None), "interfaces", None) or {}
    gaps = {n: abs(ws - wd) for n, (ws, wd) in books.items() if math.isfinite(ws - wd)}
    if not gaps:
        return ""
    name = max(gaps, key=lambda n: gaps[n])
    ws, wd = books[name]
    return (
        f" at the interface of structure {name!r} (the structure books {ws:.3g} J of interface work, "
        f"the DEM {wd:.3g} J)"
    )


def _speed(scene: Any) -> float:
    """The fastest speed a particle can reach: its initial speed plus free fall across the domain."""
    d = scene.dem
    v = [math.sqrt(sum(c * c for c in p.velocity)) for p in d.particles]
    lo, hi = d.domain
    g = math.sqrt(sum(c * c for c in d.gravity))
    return max(v + [0.0]) + math.sqrt(2.0 * g * max(b - a for a, b in zip(lo, hi, strict=True)))


def _min_radius(p: Any) -> float:
    return p.radius if p.radius is not None else p.distribution.min


def impact_overlap(mass: float, speed: float, contact: Any, young_eff: float, r_eff: float) -> float:
    """Largest overlap of an elastic impact on a much heavier body [m] (penalty or Hertz)."""
    if contact.model == "penalty":
        return speed * math.sqrt(mass / contact.stiffness)
    return (15.0 * mass * speed**2 / (16.0 * young_eff * math.sqrt(r_eff))) ** 0.4


def check_scene(scene: Any, limits: Limits | None = None) -> None:
    """Raise :class:`ConfigError` if a particle-structure impact is outside the stable range."""
    lim = limits or Limits()
    if scene.dem is None or not scene.structures:
        return
    speed = _speed(scene)
    if speed <= 0.0:
        return
    for j, p in enumerate(scene.dem.particles):
        r = _min_radius(p)
        mat = scene.dem.materials[p.material]
        mass = sphere_mass(mat.density, r)
        travel = speed * scene.dem_dt
        if travel > lim.max_travel * r:
            raise ConfigError(
                f"given DEM dt = {scene.dem_dt:.3g} s, a particle of radius {r:.3g} m at {speed:.3g} m/s "
                f"moves {travel:.3g} m per step, more than {lim.max_travel:g} of its radius (it can jump "
                f"through a contact); expected dt <= {lim.max_travel * r / speed:.3g} s or more "
                "coupling.substeps",
                "time.dt",
            )
        for st in scene.structures:
            c = scene.contact_for(p.material, st.name)
            if c is None:
                continue
            m_s = st.material
            y_eff = 1.0 / ((1 - mat.poisson**2) / mat.young + (1 - m_s.poisson**2) / m_s.young)
            r_s = (st.contact_radius if isinstance(st, Beam) else 0.0) or math.inf
            r_eff = 1.0 / (1.0 / r + (0.0 if math.isinf(r_s) else 1.0 / r_s))
            delta = impact_overlap(mass, speed, c, y_eff, r_eff)
            if delta <= lim.max_overlap * r:
                continue
            k_ci = scene.contact.index(c)
            if c.model == "penalty":
                k_min = mass * (speed / (lim.max_overlap * r)) ** 2
                fix = f"expected stiffness >= {k_min:.3g} N/m (with dt resolving it) or a lower speed"
            else:
                fix = "expected stiffer materials or a lower speed"
            raise ConfigError(
                f"given contact[{k_ci}] ({c.model}) between {p.material!r} and {st.name!r}: a particle "
                f"of radius {r:.3g} m and mass {mass:.3g} kg at {speed:.3g} m/s would overlap "
                f"{delta:.3g} m = {delta / r:.2f} of its radius, beyond the limit {lim.max_overlap:g} "
                f"(dem.particles[{j}]); {fix}",
                f"contact[{k_ci}]",
            )


def _all_static(sim: Any) -> bool:
    """Whether the scene has structures and all of them step in load, not in time."""
    sts = getattr(getattr(sim, "scene", None), "structures", None) or []
    return bool(sts) and all(st.integrator.scheme == "static" for st in sts)


class RunMonitor:
    """Blow-up detection while a run goes: call ``monitor(sim, step, frame)`` after each step."""

    def __init__(self, limits: Limits | None = None, every: int = 5) -> None:
        """Set the thresholds; the particle checks run every ``every`` steps and at each frame.

        Every step would cost a gather of all particles (and, on several ranks, an allgather)
        per step: 75 us of case 6.1's 0.6 ms step. A blow-up is still caught within ``every``
        steps, and a penetration that lasts that long (case 6.1's impact lasts 31 steps).
        """
        self.lim = limits or Limits()
        self.every = max(1, int(every))
        self.energy_scale = 0.0
        self.kinetic_peak = 0.0
        self.checks = 0
        self.warning: str | None = None  # the first energy growth past warn_growth, said once
        self.warned = False

    def __call__(self, sim: Any, step: int, frame: bool) -> None:
        """Check the state after coupling step ``step`` (collective); raise on a blow-up."""
        if not frame and step % self.every:
            return  # the same decision on every rank: no collective is skipped on one alone
        problem = self._problem(sim, frame)
        self.checks += 1
        if sim.comm is not None and sim.comm.size > 1:
            problems = sim.comm.allgather(problem)
            problem = next((p for p in problems if p), None)
        if problem:
            t = sim.coupling.time
            raise DivergenceError(
                f"run stopped at step {step} (t = {t:.6g} s): {problem}; results.h5 keeps "
                "every frame written up to here (the last good output)",
                step=step,
            )
        if self.warning is not None and not self.warned:
            self.warned = True
            if sim.comm is None or sim.comm.rank == 0:
                print(
                    f"warning: at step {step} (t = {sim.coupling.time:.6g} s) {self.warning}{_where(sim)}; "
                    f"{_advice(sim)} "
                    f"(the run stops past {self.lim.max_growth:g})",
                    file=sys.stderr,
                    flush=True,
                )

    def _problem(self, sim: Any, frame: bool) -> str | None:
        f = sim.particle_frame()
        if f is not None:
            keys = ("position", "radius", "velocity")
            pos, rad, vel = (np.asarray(getattr(f.raw, k), dtype=float) for k in keys)
            if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
                return (
                    "a particle position or velocity is not finite (NaN/inf); reduce time.dt "
                    "(or raise coupling.substeps) and check the contact stiffness"
                )
            msg = self._penetration(sim, pos, rad)
            if msg:
                return msg
        if frame:
            growth = self._energy(sim.last_energy, static=_all_static(sim))
            return None if growth is None else f"{growth}{_where(sim)}; {_advice(sim)}"
        return None

    def _penetration(self, sim: Any, pos: np.ndarray, rad: np.ndarray) -> str | None:
        for link in sim.coupling.links:
            if link.contact_radius <= 0.0 or pos.shape[0] == 0:
                continue  # shells: contact with triangles, the engine's own business
            x = sim.coupling.buffers[link.name].x1
            d = np.linalg.norm(pos[:, None, :] - x[None, :, :], axis=2)
            over = (rad[:, None] + link.contact_radius - d) / rad[:, None]
            worst = float(np.max(over))
            if worst > self.lim.max_overlap:
                return (
                    f"a particle penetrates structure {link.name!r} by {worst:.2f} of its radius (limit "
                    f"{self.lim.max_overlap:g}): the contact is too soft for the impact or dt too large; "
                    "raise the contact stiffness or reduce time.dt"
                )
        return None

    def _energy(self, e: dict[str, float] | None, static: bool = False) -> str | None:
        """Energy growth, from the audit of the last frame (see :mod:`gipsy_cosim.energy`).

        ``static``: every structure steps in load (``integrator.scheme: static``). Its books sum
        the load's work by the trapezoidal rule over each load step, so on a nonlinear path their
        ``injected`` is that rule's error (21 % of the work after one 0.1 P_max step of the pinched
        semi-cylinder, tests/shell/test_shell_sze2004.py), not energy from the coupling: only the
        interface books are judged.
        """
        if not e:
            return None
        if static:
            return self._interface(e)
        terms = ("kinetic_particles", "kinetic_structures", "strain", "contact", "dissipated")
        mech = sum(e.get(k, math.nan) for k in terms)
        ext, inj = e.get("external_work", math.nan), e.get("injected", math.nan)
        if not (math.isfinite(mech) and math.isfinite(ext) and math.isfinite(inj)):
            # The audit is incomplete (e.g. an arc-length structure books no load work): judge the interface
            # alone. The structure's and the DEM's books of the interface work differ only by what
            # the staggering creates or destroys there.
            return self._interface(e)
        # injected = total - total(t=0), total = mechanical + dissipated - external work
        e0 = mech - ext - inj
        self.energy_scale = e0 + abs(ext)
        if self.energy_scale <= 0.0:
            return None
        if inj > self.lim.max_growth * self.energy_scale:
            return (
                f"the coupling injected {inj:.3g} J, more than {self.lim.max_growth:g} of the energy "
                f"{self.energy_scale:.3g} J (initial + external work): energy growth, the staggered "
                "scheme is unstable here (e.g. a structure much lighter than the particles)"
            )
        if inj > self.lim.warn_growth * self.energy_scale and self.warning is None:
            self.warning = (
                f"the coupling has injected {inj:.3g} J, {100 * inj / self.energy_scale:.1f} % of the "
                f"energy {self.energy_scale:.3g} J (warning from {100 * self.lim.warn_growth:g} %)"
            )
        return None

    def _interface(self, e: dict[str, float]) -> str | None:
        """Energy created at the interface: |W_structure - W_dem| against the energy scale.

        The scale is the larger of the two books of the interface work and of the largest particle
        kinetic energy seen so far; the latter does not grow with an instability of the structure.
        """
        w_s, w_d = e.get("interface_work", math.nan), e.get("interface_work_dem", math.nan)
        kin = e.get("kinetic_particles", math.nan)
        if not (math.isfinite(w_s) and math.isfinite(w_d)):
            return None
        if math.isfinite(kin):
            self.kinetic_peak = max(self.kinetic_peak, kin)
        scale = max(abs(w_s), abs(w_d), self.kinetic_peak)
        gap = abs(w_s - w_d)
        if scale > 0.0 and gap > self.lim.max_growth * scale:
            return (
                f"the structure and the DEM disagree by {gap:.3g} J on the interface work (structure "
                f"{w_s:.3g} J, DEM {w_d:.3g} J), more than {self.lim.max_growth:g} of the energy scale "
                f"{scale:.3g} J: energy created at the interface, the staggered scheme is unstable here"
            )
        return None
