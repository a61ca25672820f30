# SPDX-License-Identifier: GPL-3.0-or-later
"""Particle inflow and outflow: inlets that insert spheres, outlets and the domain boundary that remove them.

Why not LIGGGHTS' own ``fix insert/rate/region`` / ``fix insert/stream``: their random state
cannot be restored. ``FixInsert::restart`` (fix_insert.cpp, LIGGGHTS 3.8) re-seeds its generator
with the saved state plus the rank and the particle distribution and templates keep generators
of their own that are not saved, so a restarted run would insert other spheres than the
continuous one. Here every insertion is a pure function of the inlet's seed and the batch
number, computed identically on every rank, so a restart repeats the continuous run, and the
atoms are created with the tags given (:file:`helper/flows.cpp`), so ids stay unique.

An inlet inserts batches. Its insertion volume is its box, or the layer one lattice cell thick
(cells of edge s = 2 r_max (1 + gap) + r_max / 2, the packs' random arrangement) on the normal's
side of its disc or rectangle. A batch puts spheres in distinct cells of that volume, each moved
at random inside its cell (so no two overlap), leaves out the cells that an existing particle
reaches into (so none overlaps a particle already there), and is inserted with the inlet's
velocity. The next batch comes one period P later, the time the spheres need at that velocity to
clear the volume: P = s / v_n for a face, min_k L_k / |v_k| for a box. Batches happen at the
start of a coupling step: the first at or after ``start`` and then at the first step at least P
after the last one, until ``stop``. Each brings the count up to rate x (the next batch's time -
start), or, with ``mass_rate``, as many of the inlet's next spheres as keep the mass at most
mass_rate x that time (each tag's radius is drawn from the distribution beforehand); the last
brings it to rate x (stop - start). So the count inserted by time t is rate x (t - start) to
within one batch, and exactly rate x (stop - start) at the end, unless particles block cells.

Tags: each inlet has a range reserved after the scene's particles and the beam spheres, as
many as it can insert; results.h5 holds every reserved id (NaN while a particle is absent).

Outlets: at the start of every coupling step the particles whose centres are in an outlet box are
removed; the domain boundary removes the particles that leave the box during a run (LIGGGHTS'
lost atoms). Both are booked: count and mass, and for the energy books the kinetic and gravity
energy that the inlets bring and the outlets take (what leaves by the boundary is not known).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import sphere_mass
from gipsy_liggghts.spec import BoxRegion, CylinderRegion, _finite, _name, _positive, _vec3

__all__ = ["InletSpec", "OutletSpec", "Flows", "GAP", "inlet_cell"]

GAP = 0.05  # the packs' default gap: cells of 2 r_max (1 + gap) + r_max / 2
_CAPACITY_SAFETY = 1  # one more sphere per batch than rate x period (a batch may cover a longer time)


def inlet_cell(r_max: float) -> float:
    """Edge of an inlet's lattice cells [m] (the packs' random arrangement)."""
    return 2.0 * r_max * (1.0 + GAP) + 0.5 * r_max


@dataclass(frozen=True, eq=False)
class InletSpec:
    """A validated inlet (see the module docstring); ``where`` its YAML path for errors."""

    material: str
    region: BoxRegion | CylinderRegion  # the insertion volume
    radii: tuple[float, ...]
    fractions: tuple[float, ...]
    density: float
    velocity: tuple[float, float, float]
    start: float
    stop: float
    period: float  # P [s]
    seed: int
    rate: float | None = None  # particles per second
    mass_rate: float | None = None  # kg per second
    where: str = "dem.inlets[0]"
    tag_radius: np.ndarray = field(init=False, repr=False)  # radius of each reserved tag (in order)
    cum_mass: np.ndarray = field(init=False, repr=False)
    sites: np.ndarray = field(init=False, repr=False)  # cell centres of the insertion volume

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "material", _name("material", self.material))
        set_(self, "velocity", _vec3("velocity", self.velocity))
        for k in ("density", "period"):
            set_(self, k, _positive(k, getattr(self, k)))
        for k in ("start", "stop"):
            set_(self, k, _finite(k, getattr(self, k)))
        if (self.rate is None) == (self.mass_rate is None):
            raise ConfigError("given both or neither of rate and mass_rate, expected exactly one", self.where)
        r = np.asarray(self.radii, dtype=float)
        f = np.asarray(self.fractions, dtype=float)
        span = self.stop - self.start
        m = sphere_mass(self.density, r)
        if self.rate is not None:
            count = int(math.floor(self.rate * span + 1e-9))
        else:
            count = int(math.ceil(self.mass_rate * span / float(m.min()))) + 1  # type: ignore[operator]
        rng = np.random.default_rng([self.seed, 0])
        tag_r = rng.choice(r, size=count, p=f) if count else np.zeros(0)
        cum = np.cumsum(sphere_mass(self.density, tag_r))
        if self.mass_rate is not None:  # the tags that fit into the inlet's total mass
            count = int(np.searchsorted(cum, self.mass_rate * span * (1 + 1e-12), side="right"))
            tag_r, cum = tag_r[:count], cum[:count]
        tag_r.setflags(write=False)
        cum.setflags(write=False)
        set_(self, "tag_radius", tag_r)
        set_(self, "cum_mass", cum)
        set_(self, "sites", _sites(self.region, inlet_cell(self.radius_max)))

    @property
    def radius_max(self) -> float:
        """The largest radius [m]."""
        return max(self.radii)

    @property
    def count(self) -> int:
        """The most particles this inlet inserts (its reserved tags)."""
        return len(self.tag_radius)

    @property
    def mean_mass(self) -> float:
        """The mean mass of its spheres [kg]."""
        return float(np.dot(self.fractions, sphere_mass(self.density, np.asarray(self.radii))))

    def target(self, t: float) -> int:
        """How many particles should be in by time ``t`` (capped by ``stop``)."""
        tau = min(t, self.stop) - self.start
        if tau <= 0:
            return 0
        if t >= self.stop:
            return self.count
        if self.rate is not None:
            return min(self.count, int(math.floor(self.rate * tau + 1e-9)))
        return int(np.searchsorted(self.cum_mass, self.mass_rate * tau * (1 + 1e-12), side="right"))


def _sites(region: BoxRegion | CylinderRegion, s: float) -> np.ndarray:
    """Centres of the cells of edge ``s`` whose whole cell lies in the region."""
    lo, hi = region.bounds()
    reach = s / 2
    axes = [np.arange(lo[k] + reach, hi[k] - reach + 1e-9 * s, s) for k in range(3)]
    if any(a.size == 0 for a in axes):
        return np.zeros((0, 3))
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    inside = reach * (math.sqrt(2.0) if isinstance(region, CylinderRegion) else 1.0)
    return grid[region.contains(grid, inside * (1.0 - 1e-12))]


@dataclass(frozen=True)
class OutletSpec:
    """An outlet box [lo, hi]."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]


# ---------------------------------------------------------------------------------------- runtime


@dataclass
class _InletBook:
    inserted: int = 0  # particles inserted (the next tag is first + inserted)
    batch: int = 0  # batches made
    next_time: float = 0.0  # the earliest time of the next batch [s]
    mass: float = 0.0  # mass inserted [kg]
    blocked: int = 0  # cells left out of batches because a particle was there


class Flows:
    """The inlets and outlets of one engine, with their books (all ranks hold the same)."""

    def __init__(self, inlets: tuple, outlets: tuple, first_tag: int, ptype: dict[str, int],
                 gravity: np.ndarray, reach: float) -> None:
        """``first_tag``: the first tag after the scene's particles and beam spheres; ``reach``: r_max."""
        self.inlets = tuple(inlets)
        self.outlets = tuple(outlets)
        self.first = []
        t = first_tag
        for inlet in self.inlets:
            self.first.append(t)
            t += inlet.count
        self.end_tag = t  # one past the last reserved tag
        self.ptype = ptype
        self.gravity = np.asarray(gravity, dtype=float)
        self.reach = float(reach)  # the largest radius of any particle
        self.books = [_InletBook(next_time=i.start) for i in self.inlets]
        self.out_count = np.zeros(len(self.outlets) + 1)  # per outlet, then the boundary
        self.out_mass = np.zeros(len(self.outlets) + 1)
        self.energy_in = 0.0  # kinetic energy brought in [J]
        self.energy_out = 0.0  # kinetic energy taken out by outlets [J]
        self.potential_net = 0.0  # gravity potential brought in minus taken out [J]
        self._before = np.zeros(2)
        # the outlets' boxes and the helper's answer, made once (one call per coupling step)
        self._boxes = np.array([[*o.lo, *o.hi] for o in self.outlets], dtype=float).reshape(-1, 6)
        self._out = np.zeros(6 * len(self.outlets) + 2)
        self._sums = np.zeros(2)
        self.drag_law: tuple[int, float] = (0, 0.0)  # 1 linear, 2 quadratic; coefficient

    def drag(self, v: np.ndarray) -> np.ndarray:
        """The drag force on spheres of velocity ``v`` (n, 3) [N] (:mod:`~gipsy_liggghts.spec`'s laws)."""
        law, c = self.drag_law
        if law == 1:
            return -c * v
        if law == 2:
            return -c * np.linalg.norm(v, axis=1)[:, None] * v
        return np.zeros_like(v)

    @property
    def active(self) -> bool:
        """Whether there is any inlet or outlet."""
        return bool(self.inlets or self.outlets)

    def tags(self) -> np.ndarray:
        """The tags inserted so far (some may have left since)."""
        parts = [np.arange(f, f + b.inserted) for f, b in zip(self.first, self.books, strict=True)]
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    def reserved(self) -> tuple[np.ndarray, np.ndarray]:
        """(tags, radii) of every particle the inlets can insert."""
        if not self.inlets:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        tags = np.arange(self.first[0], self.end_tag)
        return tags, np.concatenate([i.tag_radius for i in self.inlets])

    # ------------------------------------------------------------------ a coupling step
    def before(self, lmp: Any, t: float, dt: float) -> bool:
        """Remove what is in the outlets, insert the batches due at ``t``; whether atoms changed."""
        out = self._out
        lmp.helper.gh_remove_in_boxes(lmp.handle, b"particles", len(self.outlets), self._boxes.ctypes.data,
                                      out.ctypes.data)
        per = out[:-2].reshape(-1, 6)
        changed = bool(per[:, 0].any())
        if changed:
            self.out_count[:-1] += per[:, 0]
            self.out_mass[:-1] += per[:, 1]
            self.energy_out += float(per[:, 2].sum())
            self.potential_net += float(np.dot(self.gravity, per[:, 3:6].sum(axis=0)))
        inserted = False
        for i, inlet in enumerate(self.inlets):
            inserted |= self._batch(lmp, i, inlet, t, dt)
        # what is in the domain as the run starts (counted again after an insertion: exact sums)
        self._before = group_sums(lmp) if inserted else out[-2:].copy()
        return changed or inserted

    def after(self, lmp: Any) -> None:
        """Book what the domain boundary removed during the run."""
        now = self._sums
        lmp.helper.gh_group_sums(lmp.handle, b"particles", now.ctypes.data)
        self.out_count[-1] += self._before[0] - now[0]
        self.out_mass[-1] += self._before[1] - now[1]

    def _batch(self, lmp: Any, i: int, inlet: InletSpec, t: float, dt: float) -> bool:
        b = self.books[i]
        eps = 1e-9 * dt
        if t < b.next_time - eps or t >= inlet.stop - eps or b.inserted >= inlet.count:
            return False
        steps = max(1, math.ceil(inlet.period / dt - 1e-9))
        t_next = t + steps * dt
        want = inlet.target(t_next if t_next < inlet.stop - eps else inlet.stop) - b.inserted
        b.next_time = t_next
        k = b.batch
        b.batch += 1
        if want <= 0:
            return False
        rng = np.random.default_rng([inlet.seed, 1, k])
        sites = inlet.sites
        order = rng.permutation(len(sites))
        s = inlet_cell(inlet.radius_max)
        pad = s / 2 + self.reach
        near = atoms_in_box(lmp, sites.min(axis=0) - pad, sites.max(axis=0) + pad)
        free = np.ones(len(sites), dtype=bool)
        if len(near):  # a cell is blocked when a particle reaches into it (distance to the cube < r)
            d = np.abs(sites[:, None, :] - near[None, :, :3]) - s / 2
            dist = np.linalg.norm(np.maximum(d, 0.0), axis=2)
            free = ~np.any(dist < near[None, :, 3], axis=1)
        cand = order[free[order]]
        n = min(want, len(cand))
        b.blocked += int(np.count_nonzero(~free))
        if n <= 0:
            return False
        x0 = sites[cand[:n]]
        tags = np.arange(self.first[i] + b.inserted, self.first[i] + b.inserted + n)
        r = inlet.tag_radius[b.inserted : b.inserted + n]
        x = x0 + rng.uniform(-1.0, 1.0, size=x0.shape) * (s / 2 - r)[:, None]
        m = sphere_mass(inlet.density, r)
        v = np.tile(np.asarray(inlet.velocity), (n, 1))
        # the force of the step before for Verlet's first half-kick: gravity and drag (no contact)
        f = m[:, None] * self.gravity[None, :] + self.drag(v)
        made = create_atoms(lmp, tags, np.full(n, self.ptype[inlet.material]), x, v, r, m, f)
        if made != n:
            raise ConfigError(
                f"given an insertion volume from which LIGGGHTS took {made} of {n} spheres, expected all "
                "(each centre inside the domain)",
                inlet.where,
            )
        b.inserted += n
        b.mass += float(m.sum())
        self.energy_in += float(0.5 * m.sum() * np.dot(inlet.velocity, inlet.velocity))
        self.potential_net += float(-np.sum(m * (x @ self.gravity)))
        return True

    # ------------------------------------------------------------------ books and state
    def figures(self) -> dict[str, np.ndarray]:
        """The books: ``in_count``, ``in_mass`` per inlet; ``out_count``, ``out_mass`` (outlets, boundary)."""
        return {
            "in_count": np.array([b.inserted for b in self.books], dtype=float),
            "in_mass": np.array([b.mass for b in self.books], dtype=float),
            "out_count": self.out_count.copy(),
            "out_mass": self.out_mass.copy(),
        }

    def save(self) -> dict[str, np.ndarray]:
        """The books as arrays (a checkpoint)."""
        ib = np.array(
            [[b.inserted, b.batch, b.next_time, b.mass, b.blocked] for b in self.books], dtype=float
        ).reshape(-1, 5)
        return {
            "reserved": np.array([self.end_tag]),
            "inlets": ib,
            "out_count": self.out_count.copy(),
            "out_mass": self.out_mass.copy(),
            "energy": np.array([self.energy_in, self.energy_out, self.potential_net]),
        }

    def restore(self, st: dict[str, np.ndarray]) -> None:
        """Take the books of :meth:`save` (a snapshot of the same inlets: the same reserved tags)."""
        if "reserved" in st and int(np.asarray(st["reserved"])[0]) != self.end_tag:
            raise ConfigError(
                f"given a snapshot whose inlets reserved ids up to {int(np.asarray(st['reserved'])[0]) - 1}, "
                f"expected the same inlets as this run's (ids up to {self.end_tag - 1}): an inlet's count "
                "follows from its rate, start and stop, and stop defaults to time.end; give "
                "dem.inlets[i].stop explicitly to continue a run with a later time.end",
                "dem.inlets",
            )
        for b, row in zip(self.books, np.asarray(st["inlets"]), strict=True):
            b.inserted, b.batch, b.next_time, b.mass, b.blocked = (
                int(row[0]), int(row[1]), float(row[2]), float(row[3]), int(row[4])
            )
        self.out_count = np.array(st["out_count"], dtype=float)
        self.out_mass = np.array(st["out_mass"], dtype=float)
        self.energy_in, self.energy_out, self.potential_net = (float(x) for x in st["energy"])


# ---------------------------------------------------------------------------------------- helper calls


def _c(a: np.ndarray, dtype: type) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=dtype)


def create_atoms(lmp: Any, tags: np.ndarray, types: np.ndarray, x: np.ndarray, v: np.ndarray,
                 radius: np.ndarray, mass: np.ndarray, f: np.ndarray | None = None) -> int:
    """Create spheres with these tags in group ``particles`` (collective); the number created.

    ``f``: each one's force of the step before (Verlet's first half-kick), default zero.
    """
    f = np.zeros((len(tags), 3)) if f is None else f
    arrs = [_c(tags, np.intc), _c(types, np.intc), *(_c(a, float) for a in (x, v, radius, mass, f))]
    ptrs = [a.ctypes.data for a in arrs]
    return int(lmp.helper.gh_create_atoms(lmp.handle, len(tags), *ptrs, b"particles"))


def remove_tags(lmp: Any, tags: np.ndarray) -> int:
    """Remove the atoms of these tags (collective); how many were there."""
    t = _c(tags, np.intc)
    return int(lmp.helper.gh_remove_tags(lmp.handle, len(t), t.ctypes.data))


def group_sums(lmp: Any) -> np.ndarray:
    """(count, mass) of group ``particles`` (collective)."""
    out = np.zeros(2)
    lmp.helper.gh_group_sums(lmp.handle, b"particles", out.ctypes.data)
    return out


def atoms_in_box(lmp: Any, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(n, 4) centres and radii of the particles with centre in [lo, hi], in tag order (collective)."""
    lo_a, hi_a = _c(lo, float), _c(hi, float)
    cap = 64
    while True:
        buf = np.zeros((cap, 4))
        n = int(lmp.helper.gh_atoms_in_box(lmp.handle, b"particles", lo_a.ctypes.data, hi_a.ctypes.data,
                                           cap, buf.ctypes.data))
        if n <= cap:
            return buf[:n]
        cap = n


def _primes_from(start: int, n: int) -> list[int]:
    out, k = [], start
    while len(out) < n:
        if k > 1 and all(k % d for d in range(2, int(k**0.5) + 1)):
            out.append(k)
        k += 1
    return out


def template_commands(inlets: tuple, ptype: dict[str, int]) -> list[str]:
    """LIGGGHTS' own declaration of the inlets' spheres (types, radii, densities).

    One ``particletemplate/sphere`` per inlet radius and a ``particledistribution/discrete`` over them.
    Nothing is inserted through them (no ``fix insert``); they tell LIGGGHTS which atom types the
    run will hold, which it checks at set-up (``Properties::max_type``: the types must start from
    1, counted over the atoms and the fixes that declare types), so a scene whose particles all
    come from inlets sets up. Every value is a validated number; the seeds are fixed primes.
    """
    if not inlets:
        return []
    entries = [(ptype[i.material], r, i.density) for i in inlets for r in i.radii]
    seeds = _primes_from(15485863, len(entries) + 1)
    cmds, ids = [], []
    for k, (t, r, rho) in enumerate(entries):
        vol = 4.0 / 3.0 * math.pi * r**3
        ids.append(f"gipsy_pt{k}")
        cmds.append(
            f"fix gipsy_pt{k} all particletemplate/sphere {seeds[k]} atom_type {int(t)} volume_limit "
            f"{min(1e-12, 0.5 * vol)!r} density constant {float(rho)!r} radius constant {float(r)!r}"
        )
    weights = " ".join(f"{tid} {1.0 / len(ids)!r}" for tid in ids)
    cmds.append(f"fix gipsy_pd all particledistribution/discrete {seeds[-1]} {len(ids)} {weights}")
    return cmds
