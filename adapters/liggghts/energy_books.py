# SPDX-License-Identifier: GPL-3.0-or-later
"""The DEM's energy books: what :meth:`LiggghtsEngine.energy` reports beyond the kinetic energy.

The helper (``helper/energy.cpp``) keeps, from LIGGGHTS' own contact lists and step forces:

* the elastic energy stored in the contacts now [J]: Hertz ``U = 2/5 F delta = 8/15 Y* sqrt(R*)
  delta^(5/2)`` (F = 4/3 Y* sqrt(R*) delta^(3/2), LIGGGHTS' ``model hertz``; R* = R for a wall),
  penalty ``U = 1/2 k_n delta^2`` (``model hooke/stiffness``), for particle-particle,
  particle-beam sphere and particle-wall contacts (planes, STL walls, shells); with cohesion
  (``cohesion sjkr``) also its negative energy ``-k_c * integral of A``
  (``helper/cohesion_energy.cpp``);
* the work of the contact forces on the particles, of the drag, and of the moving walls (F . v_wall
  over their contacts), each summed step by step with the trapezoidal rule.

Here, with the particles' heights: the work of gravity on the particles, ``sum m g . (x - x_0)``.
The contact dissipation is what the contact forces took out of the mechanical energy:

    dissipated = -(U - U_0) - W_contact(particles) - W_contact(structures) + W_walls - W_drag

(W_contact(structures): the work of the contact forces on each beam and shell, ``work_<name>``).
For elastic contacts (restitution 1, no friction) it is the DEM step's own energy error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gipsy_liggghts.binding import Liggghts
from gipsy_liggghts.script import (
    Layout,
    _pair_table,
    _wall_model,
    is_primitive,
    mesh_surfaces,
    pair_model,
)
from gipsy_liggghts.spec import ContactModel, LiggghtsSpec, ShellSurface
from gipsy_liggghts.wall_motion import moves

__all__ = ["EnergyBooks", "law_tables"]

_LAW = {ContactModel.HERTZ: 1, ContactModel.PENALTY: 2}


def law_tables(spec: LiggghtsSpec, layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """Energy coefficients by type pair, (ntypes + 1)^2 (row and column 0 unused).

    Hertz: 8/15 Y*, Y* = 1 / ((1 - nu_i^2) / E_i + (1 - nu_j^2) / E_j) (LIGGGHTS' mixing);
    penalty: 1/2 k_n, with the k_n LIGGGHTS is given (the largest penalty stiffness for a pair
    that is not a penalty contact, as :func:`~gipsy_liggghts.script.setup_commands` writes it).
    """
    n = layout.ntypes
    names = {t: k for k, t in layout.ptype.items()} | {t: k for k, t in layout.stype.items()}
    table = _pair_table(spec, layout)
    ks = [float(c.stiffness) for (c, _, _, _) in table.values() if c.model is ContactModel.PENALTY]
    kmax = max(ks) if ks else 0.0
    hertz, penalty = np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1))
    for i in range(1, n + 1):
        for j in range(1, n + 1):
            a, b = spec.material_of(names[i]), spec.material_of(names[j])
            y = 1.0 / ((1.0 - a.poisson**2) / a.young + (1.0 - b.poisson**2) / b.young)
            hertz[i, j] = 8.0 / 15.0 * y
            c = table[(min(i, j), max(i, j))][0]
            penalty[i, j] = 0.5 * (float(c.stiffness) if c.model is ContactModel.PENALTY else kmax)
    return hertz, penalty


def cohesion_table(spec: LiggghtsSpec, layout: Layout) -> np.ndarray:
    """The cohesion energy densities k_c by type pair, (ntypes + 1)^2 (row and column 0 unused)."""
    n = layout.ntypes
    out = np.zeros((n + 1, n + 1))
    for (i, j), (c, _, _, _) in _pair_table(spec, layout).items():
        out[i, j] = out[j, i] = c.cohesion
    return out


@dataclass
class EnergyBooks:
    """The engine side of the books: the initial contact energy and the particles' initial heights."""

    u0: float = 0.0  # contact energy at initialize() [J]
    v0: float = 0.0  # gravity potential -sum m g . x at initialize() [J]

    @staticmethod
    def switch_on(lmp: Liggghts, spec: LiggghtsSpec, layout: Layout) -> None:
        """Register the laws and the wall fixes with the helper (after its fix exists, before setup)."""
        hertz, penalty = law_tables(spec, layout)
        g = np.array(spec.gravity, dtype=float)
        lmp.energy_setup("particles", g, _LAW[pair_model(spec)], hertz, penalty)
        cohesion = cohesion_table(spec, layout)
        if cohesion.any():
            lmp.energy_cohesion(cohesion)
        for k, w in enumerate(spec.walls):
            if is_primitive(w):
                lmp.energy_wall(f"gp{k}", False, _LAW[_wall_model(spec, w.name)], layout.stype[w.name], False)
        meshes = mesh_surfaces(spec)
        for s in meshes:  # one wall/gran fix for all meshes: one law
            # a belt's surface moves too (gipsy_liggghts.belts); a shell's belt: the helper books it
            zero = (0.0, 0.0, 0.0)
            moving = not isinstance(s, ShellSurface) and (moves(s) or any(getattr(s, "belt_velocity", zero)))
            law = _LAW[_wall_model(spec, meshes[0].name)]
            lmp.energy_wall(layout.mesh_ids[s.name], True, law, layout.stype[s.name], moving)

    def start(self, lmp: Liggghts, potential: float) -> None:
        """Take the initial contact energy and gravity potential (collective)."""
        e = lmp.energy()
        self.u0, self.v0 = float(e[0] + e[1]), potential

    def terms(self, lmp: Liggghts, potential: float, structure_work: float) -> dict[str, float]:
        """The terms now [J] (collective).

        ``contact`` (and its parts), ``gravity_work``, ``moving_wall_work``, ``external_work``,
        ``dissipated``.
        """
        u_pair, u_wall, w_contact, w_drag, w_walls = (float(x) for x in lmp.energy())
        u = u_pair + u_wall
        w_gravity = self.v0 - potential
        return {
            "contact": u,
            "contact_pairs": u_pair,
            "contact_walls": u_wall,
            "gravity_work": w_gravity,
            "moving_wall_work": w_walls,
            "external_work": w_gravity + w_walls,
            "dissipated": -(u - self.u0) - w_contact - structure_work + w_walls - w_drag,
        }


def potential(gravity: np.ndarray, mass: np.ndarray, position: np.ndarray) -> float:
    """Gravity potential of particles, ``-sum m g . x`` [J] (vectorised)."""
    return float(-np.sum(mass * (position @ np.asarray(gravity, dtype=float))))
