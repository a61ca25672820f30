# SPDX-License-Identifier: GPL-3.0-or-later
"""The energy audit of a coupled run: every term of the balance, and what the coupling injected.

Terms [J] (NaN where a term is not known, rather than a wrong number):

* ``kinetic_particles``, ``kinetic_structures``, ``strain``: the energies now;
* ``contact``: the elastic energy stored in the contacts now (the DEM engine's books: Hertz
  ``2/5 F delta = 8/15 Y* sqrt(R*) delta^(5/2)``, penalty ``1/2 k delta^2``, every particle-particle,
  particle-structure and particle-wall contact);
* ``external_work``: the work done on the system from outside since the start: gravity on the
  particles (``sum m g . (x - x_0)``, from their heights) and on the structures, the structures'
  applied loads (end forces and moments, line loads, pressures, tractions, nodal loads: the
  structure's assembled load vector on its displacement increments, trapezoidal in time), and
  moving walls (F . v_wall over their contacts);
* ``dissipated``: the energy taken out by dissipative forces since the start: for the DEM, what
  the contact forces took out of the mechanical energy (minus their work on particles, structures
  and walls, minus the change of ``contact``; contact damping, friction, rolling friction) plus the
  drag's; for a structure, the work of its Rayleigh damping forces (trapezoidal on the increments).
  For elastic contacts the DEM's share is the size of the DEM step's own energy error;
* ``interface_work`` and ``interface_work_dem``: the interface work as the structure and the DEM
  book it; and ``injected``, the change of ``kinetic + strain + contact + dissipated -
  external_work`` since the first frame: what the staggered scheme put in (or took out). With
  every term booked it is the difference of the two books of the interface work plus the
  integrators' own energy errors (the DEM's Verlet step, the structure's scheme).

Contact between structures (:mod:`gipsy_cosim.structure_contact`) adds its elastic energy (overlaps
and friction springs) to ``contact`` and its damping and slip work to ``dissipated``;
``structure_contact_work`` is the work its forces did on the structures as it books it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gipsy_cosim.coupling import StaggeredCoupling
from gipsy_cosim.protocol import DemEngine, Structure
from gipsy_cosim.scene import Beam, Scene
from gipsy_cosim.scene.wall_motion import wall_motions
from gipsy_cosim.snapshot import ParticleFrame

__all__ = ["EnergyAudit", "TERMS"]

TERMS = ("kinetic_particles", "kinetic_structures", "strain", "contact", "external_work", "dissipated")


class EnergyAudit:
    """Books the energy of one run (see the module docstring); its state goes into checkpoints."""

    def __init__(
        self, scene: Scene, dem: DemEngine | None, structures: list[Structure], coupling: StaggeredCoupling
    ) -> None:
        self.scene, self.dem, self.structures, self.coupling = scene, dem, structures, coupling
        self.e0: float | None = None
        self.load_work: dict[str, list] = {}
        self.interfaces: dict[str, tuple[float, float]] = {}
        self._entry = {s.name: scene.structure(s.name) for s in structures}
        self._penalty: dict[str, float | None] = {}
        names = {s.name for s in structures}
        for s in structures:
            k = None
            for c in scene.contact:
                if s.name in c.between and c.model == "penalty" and c.between[0] not in names:
                    k = c.stiffness
            self._penalty[s.name] = k
        # what the scene fixes once: which NaN or zero a term without an engine's book gets
        self._elastic, self._unloaded = self._dem_elastic(), self._dem_unloaded()
        self._fixed = {name: (self._has_loads(st), st.damping.mass > 0 or st.damping.stiffness > 0)
                       for name, st in self._entry.items()}

    # ------------------------------------------------------------------ the balance
    def __call__(self, parts: ParticleFrame | None) -> dict[str, float]:
        """The terms now (collective: engines compute their energies)."""
        e: dict[str, float] = dict.fromkeys(TERMS, 0.0)
        if self.dem is not None:
            de = self.dem.energy(particles=None if parts is None else parts.raw)
            a = None if parts is None else parts.arrays
            if "kinetic" in de:
                e["kinetic_particles"] = float(de["kinetic"])
            elif "kinetic_translational" in de:
                ke_r = de.get("kinetic_rotational", 0.0)
                e["kinetic_particles"] = float(de["kinetic_translational"] + ke_r)
            elif a is not None:
                m = a["mass"]
                ke = 0.5 * np.nansum(m * np.sum(a["velocity"] ** 2, axis=1))
                ke += 0.5 * np.nansum(0.4 * m * a["radius"] ** 2 * np.sum(a["spin"] ** 2, axis=1))
                e["kinetic_particles"] = float(ke)
            else:
                e["kinetic_particles"] = math.nan
            walls = [v for k, v in de.items() if k.startswith("work_")]
            if "wall_work" in de:
                walls.append(de["wall_work"])
            e["interface_work_dem"] = float(sum(walls)) if walls else math.nan
            e["contact"] = float(de["contact"]) if "contact" in de else self._contact_energy(a)
            e["dissipated"] += float(de.get("dissipated", 0.0 if self._elastic else math.nan))
            e["external_work"] += float(de.get("external_work", 0.0 if self._unloaded else math.nan))
        for s in self.structures:
            se = s.energy()
            loaded, has_damping = self._fixed[s.name]
            e["kinetic_structures"] += float(se.get("kinetic", math.nan))
            e["strain"] += float(se.get("strain", math.nan))
            if "external_work" in se:
                e["external_work"] += float(se["external_work"])
            elif s.name in self.load_work:
                e["external_work"] += self.load_work[s.name][0]
            elif loaded:
                e["external_work"] = math.nan
            e["dissipated"] += float(se.get("dissipated", math.nan if has_damping else 0.0))
        sc = self.coupling.contact
        if sc is not None:
            bufs = self.coupling.buffers
            x = np.concatenate([bufs[self.coupling.links[k].name].x0 for k in sc.members])
            e["contact"] += sc.energy(x)
            e["dissipated"] += sc.books.dissipated
            e["structure_contact_work"] = sc.books.work
        works = self.coupling.interface_work()
        e["interface_work"] = float(sum(works.values()))
        dem_books = {} if self.dem is None else de
        #: each structure's interface work as the structure and as the DEM books it [J]
        self.interfaces = {n: (w, float(dem_books.get(f"work_{n}", math.nan))) for n, w in works.items()}
        total = (
            e["kinetic_particles"]
            + e["kinetic_structures"]
            + e["strain"]
            + e["contact"]
            + e["dissipated"]
            - e["external_work"]
        )
        if self.e0 is None:
            self.e0 = total
        e["injected"] = total - self.e0
        return e

    def _has_loads(self, st: Any) -> bool:
        d = self.scene.dem
        return bool(st.loads) or st.gravity_vector(d) is not None

    def _dem_elastic(self) -> bool:
        d = self.scene.dem
        return (
            d is not None
            and all(m.restitution == 1.0 for m in d.materials.values())
            and all(not c.damping and c.restitution in (None, 1.0) for c in self.scene.contact)
            and d.drag is None
        )

    def _dem_unloaded(self) -> bool:
        d = self.scene.dem
        return d is not None and not any(d.gravity) and all(not wall_motions(w) for w in d.walls)

    def _contact_energy(self, parts: dict[str, np.ndarray] | None) -> float:
        """Energy stored in particle-structure contacts [J] (NaN where not computable here).

        Zero for a structure without interface force; 1/2 k overlap^2 for penalty contacts with
        a beam's spheres. Particle-particle contacts are the engine's business: NaN with more than
        one particle.
        """
        if parts is None:
            return math.nan
        if len(parts["radius"]) > 1:
            return math.nan
        total = 0.0
        for link in self.coupling.links:
            buf = self.coupling.buffers[link.name]
            if not np.any(buf.force):
                continue
            k = self._penalty[link.name]
            if not isinstance(self._entry[link.name], Beam) or k is None:
                return math.nan
            d = np.linalg.norm(parts["position"][:, None, :] - buf.x0[None, :, :], axis=2)
            gap = parts["radius"][:, None] + link.contact_radius - d
            delta = np.maximum(np.nan_to_num(gap, nan=0.0), 0.0)
            total += 0.5 * k * float(np.sum(delta * delta))
        return total

    # ------------------------------------------------------------------ work of the loads
    def init_load_work(self) -> None:
        """Book the work of beam end forces for a structure that does not book its loads' work.

        For each such beam whose loads are all end forces (no moments; no gravity), the work is summed
        every step with the trapezoidal rule of the implicit integrators:
        ``(F(t_n) + F(t_n+1)) / 2 . (u_n+1 - u_n)`` at the loaded node. Other loads leave the
        external work NaN (the audit then reports NaN instead of a wrong number).
        """
        self.load_work = {}
        for s in self.structures:
            st = self._entry[s.name]
            if not isinstance(st, Beam) or not st.loads or "external_work" in s.energy():
                continue  # a structure that books its loads' work itself
            gravity = st.gravity_vector(self.scene.dem) is not None
            if gravity or any(ld.moment is not None or ld.force is None for ld in st.loads):
                continue
            x = s.read(s.name, "surface_position")
            self.load_work[s.name] = [0.0, x.copy(), _end_forces(st, 0.0)]

    def step_load_work(self, t: float) -> None:
        """Add the work of the end forces over the step that ended at ``t`` [s]."""
        for s in self.structures:
            book = self.load_work.get(s.name)
            if book is None:
                continue
            x = s.read(s.name, "surface_position")
            f = _end_forces(self._entry[s.name], t)
            du = x[[0, -1]] - book[1][[0, -1]]
            book[0] += float(np.sum(0.5 * (book[2] + f) * du))
            book[1], book[2] = x.copy(), f


def _end_forces(st: Beam, t: float) -> np.ndarray:
    f = np.zeros((2, 3))
    for ld in st.loads:
        r = 1.0 if ld.ramp is None else min(max(t, 0.0) / ld.ramp.until, 1.0)
        f[0 if ld.at == "start" else 1] += r * np.asarray(ld.force)
    return f
