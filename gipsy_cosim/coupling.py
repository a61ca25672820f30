# SPDX-License-Identifier: GPL-3.0-or-later
"""The staggered coupling manager (the paper's scheme, section 5).

One coupling step from t_n to t_n + H:

1. Each structure advances by H with the particles frozen: it receives the interface load its
   buffer holds (the DEM's time-averaged contact force and moment, *on the structure*), solves,
   and its new surface positions, velocities (and spins, for beams) go into its buffer.
2. The DEM advances by H with the structures frozen, in ``substeps`` sub-steps h = H / substeps.
   Before each sub-step the surfaces are set to the state linearly interpolated between t_n and
   t_n + H at the sub-step's end (the DEM evaluates contact forces at the end of its step). The
   averaged contact loads of the sub-steps are accumulated into the buffers. A DEM engine that
   interpolates written surfaces over its own steps (``dem_interpolates``, LIGGGHTS' adapter)
   gets the end state once and one ``advance(H)``: the same positions at every DEM step, with one
   exchange per coupling step instead of one per DEM step.

Without iterations the structure gets the load of the previous DEM interval (the paper's explicit
staggering, one step of lag). With ``iterations > 1`` the step is repeated from saved states (DEM
and structures, in memory) until the interface force converges,
``|F_k+1 - F_k| <= tolerance * max(|F_k|, largest committed |F|)``, with constant or Aitken
under-relaxation or IQN-ILS (:mod:`gipsy_cosim.acceleration`; it also requires the surfaces' end
positions to settle, and its history is reset when the set of loaded points changes); the converged
step is the implicit (iterated) solution.

Explicit relaxation (``iterations`` 1 with a constant relaxation factor w): the structure gets
``F_app,n+1 = F_app,n + w (F_dem,n - F_app,n)``, one relaxed fixed-point pass per step instead of
the plain lagged load. For particles resting on a lighter structure through stiff contacts (an
added mass m_a on a structure of mass m_s), the plain lag is unstable at any step size once
m_a > 2 m_s: the load answers the last interval's acceleration, L_n+1 = -m_a (a_n-1 + a_n) / 2, and
the roots of the recursion grow as sqrt(m_a / 2 m_s) per step. Relaxed, the product of the roots is
w m_a / (2 m_s): stable for w < 2 m_s / m_a, at the price of a lag of the load with time constant
about H (1 - w) / w; its mean is unchanged. Forces only: beam moments pass unrelaxed.
(tests/coupling/test_added_mass.py.)

A structure out of every particle's reach and at rest is not solved (it "sleeps"); it wakes as soon
as a particle enters its inflated bounding box.

Multirate (opt-in, ``step(max_steps=k)`` with ``multirate > 1``): when no contact load is on any
structure (this interval's and the last one's) and no particle can reach any structure's inflated
bounding box within k steps (travel ``safety (|v| + g k H) k H`` for the particles, ``safety |v_s| k H``
for the surface), the structures take ONE step of k H and the DEM advances k H in its own steps
with the structures frozen: a free vibration between impacts is not resolved at the contact's step.
Otherwise the step is the single coupling step above, unchanged.

Structure–structure contact (beams touching beams, :mod:`gipsy_cosim.structure_contact`) is
evaluated after the structures' solve over the step just solved, at the DEM's sub-step midpoints,
and joins the DEM's load in the interface buffers: lagged by one step without iterations, part of
the fixed point with them (the contact's friction springs are restored at each iteration). It
needs no DEM; with it no multirate macro-step is taken, and the structures it pairs do not sleep.

Engines are :class:`gipsy_cosim.protocol.Participant`. The DEM returns forces on the structures
(protocol convention); a DEM adapter that returns forces on particles is wrapped with
``dem_force_sign=-1``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from gipsy_cosim.acceleration import make_relaxation
from gipsy_cosim.bound_exchange import BoundDem, can_bind
from gipsy_cosim.bound_structure import BoundStructures
from gipsy_cosim.errors import DivergenceError
from gipsy_cosim.exchange import InterfaceBuffer
from gipsy_cosim.fused import FusedSteps, make_fused
from gipsy_cosim.protocol import Participant
from gipsy_cosim.structure_contact import StructureContact
from gipsy_cosim.timing import StageTimers

__all__ = ["CouplingOptions", "StructureLink", "StepReport", "StaggeredCoupling"]

# the reductions behind ndarray.max / min / any, without their Python wrappers (the per-step tests
# of the sleep decision and the commit run on arrays of a few points)
_max, _min, _any, _sum = np.maximum.reduce, np.minimum.reduce, np.logical_or.reduce, np.add.reduce


@dataclass(frozen=True)
class CouplingOptions:
    """Settings of the staggered scheme (``coupling`` section of a scene)."""

    substeps: int = 1
    iterations: int = 1
    tolerance: float = 1e-6
    relaxation: str = "none"  # none | constant | aitken | iqn-ils
    factor: float = 0.5
    max_factor: float = 1.0
    reuse: int = 8  # IQN-ILS: past steps whose columns are reused
    qn_filter: str = "QR2"  # IQN-ILS: QR1 | QR2 | none
    qn_epsilon: float = 1e-2  # IQN-ILS: the filter's limit
    predictor: str = "none"  # first iterate of a step: none (the last DEM load) | linear
    sleep: bool = True
    rest_velocity: float = 1e-10  # [m/s] below this a structure counts as at rest
    dem_interpolates: bool = False  # the DEM moves surfaces linearly to the written state itself
    multirate: int = 1  # largest macro-step, in coupling steps (1: off)
    multirate_safety: float = 2.0  # factor on the reach distances of the multirate test
    gravity: float = 0.0  # |g| of the DEM [m/s^2], for the multirate reach test


@dataclass
class StructureLink:
    """A structure participant as the manager sees it.

    Attributes:
        participant: the structure engine; its coupling mesh is called ``name``.
        rotations: the surface has spins and takes moments (beams).
        contact_radius: radius of the contact spheres (beams) or 0 (shells) [m].
        loaded_until: the structure has time-dependent loads until this time [s] (inf: always;
            0: none, or only constant loads such as gravity which it has settled under).
        needs_first_solve: constant loads exist, so it must be solved before it may sleep.
        mean_loads: the structure takes the written load as the mean over its step
            (``interface_loads == "mean"``, gipsy_dolfinx.mean_loads), not as its end value; the
            structure's book of the interface work follows (``F . du`` instead of the trapezoid).
    """

    participant: Participant
    name: str
    rotations: bool = False
    contact_radius: float = 0.0
    loaded_until: float = 0.0
    needs_first_solve: bool = False
    mean_loads: bool = False
    solves: int = 0
    asleep: bool = False


@dataclass
class StepReport:
    """What one coupling step did."""

    iterations: int = 1
    residual: float = 0.0
    converged: bool = True
    solved: dict[str, bool] = field(default_factory=dict)
    steps: int = 1  # coupling steps taken (k > 1: one multirate macro-step)


class StaggeredCoupling:
    """Runs the staggered scheme between one DEM participant and any number of structures."""

    def __init__(
        self,
        dem: Participant | None,
        structures: list[StructureLink],
        dt: float,
        options: CouplingOptions | None = None,
        timers: StageTimers | None = None,
        particles: Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
        dem_force_sign: float = 1.0,
        structure_contact: StructureContact | None = None,
    ) -> None:
        """Set up the manager.

        Args:
            dem: the DEM engine, or None for a structures-only scene.
            structures: the structures.
            dt: the coupling step H [s].
            options: the scheme's settings.
            timers: stage timers to charge.
            particles: returns (positions (n,3), radii (n,), velocities (n,3)) of all particles,
                for the reach test of sleeping structures; None disables sleeping.
            dem_force_sign: +1 if the DEM returns forces on the structure (the protocol), -1 if on
                the particles.
            structure_contact: contact between structures (beams), or None.
        """
        self.dem = dem
        self.links = structures
        self.dt = float(dt)
        self.opt = options or CouplingOptions()
        self.timers = timers or StageTimers()
        self.particles = particles
        self.sign = float(dem_force_sign)
        self.contact = structure_contact
        self.buffers = {s.name: InterfaceBuffer(s.name, 0, s.rotations) for s in structures}
        self.time = 0.0
        self.step_index = 0
        self.iterations_total = 0
        self.unconverged_steps = 0
        self.last = StepReport()
        self._force_scale = 0.0  # largest committed interface force norm: the residual's floor
        self.macro_steps = 0  # multirate macro-steps taken
        self.macro_contacts = 0  # macro-steps after which a contact load appeared (reach test missed)
        o = self.opt
        self.relaxation = make_relaxation(
            o.relaxation, o.factor, o.max_factor, o.reuse, o.qn_filter, o.qn_epsilon
        )
        self.qn_resets = 0  # quasi-Newton histories dropped: the contact set or the solved set changed
        self._disp_scale = 0.0  # largest surface displacement so far: the displacement residual's scale
        self._x_ref: dict[str, np.ndarray] = {}  # the initial surfaces
        self._qn_key: tuple | None = None  # (solved structures, contact set) of the last iterated step
        self._force_prev: dict[str, np.ndarray] = {}  # last step's DEM load, for the linear predictor
        self._bound: BoundDem | bool | None = None  # the bound exchange (False: the DEM has none)
        self._bound_st: BoundStructures | None = None  # the structures' bound arrays
        self.chunk: FusedSteps | bool | None = None  # the chunked step (gipsy_cosim.fused; False: never)
        self._chunk_wait = 0  # steps to take one by one before the next try of a chunk
        self._initialized = False

    # ------------------------------------------------------------------ set-up
    def initialize(self) -> None:
        """Read each structure's initial surface into its buffer and give it to the DEM."""
        t = self.timers
        for link in self.links:
            p = link.participant
            with t("exchange"):
                x = p.read(link.name, "surface_position")
                v = p.read(link.name, "surface_velocity")
                w = p.read(link.name, "surface_angular_velocity") if link.rotations else None
            buf = InterfaceBuffer(link.name, x.shape[0], link.rotations)
            buf.set_start(x, v, w)
            self._x_ref[link.name] = x.copy()
            self.buffers[link.name] = buf
            if self.dem is not None:
                with t("exchange"):
                    self._write_surface(link, x, v, w)
        self._initialized = True

    # ------------------------------------------------------------------ helpers
    def _write_surface(self, link: StructureLink, x: np.ndarray, v: np.ndarray, w: np.ndarray | None) -> None:
        assert self.dem is not None
        self.dem.write(link.name, "surface_position", x)
        self.dem.write(link.name, "surface_velocity", v)
        if link.rotations and w is not None:
            self.dem.write(link.name, "surface_angular_velocity", w)

    def _max_particle_reach(self) -> tuple[np.ndarray, np.ndarray] | None:
        if self.particles is None:
            return None
        pos, rad, vel = self.particles()
        return pos, rad + np.linalg.norm(vel, axis=1) * self.dt * 2.0

    @staticmethod
    def _near_box(pos: np.ndarray, r: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Whether any sphere (pos, r) touches the box [lo, hi] inflated by r per axis."""
        return bool(np.any(np.all((pos >= lo - r[:, None]) & (pos <= hi + r[:, None]), axis=1)))

    def _macro_ratio(self, k: int) -> int:
        """The macro-step allowed now: k if nothing can touch any structure in k steps, else 1."""
        if k <= 1 or self.dem is None or self.particles is None or not self.links or self.contact is not None:
            return 1
        for link in self.links:
            buf = self.buffers[link.name]
            if self.time < link.loaded_until:
                return 1
            if (
                float(np.max(np.abs(buf.force), initial=0.0)) != 0.0
                or float(np.max(np.abs(buf.moment), initial=0.0)) != 0.0
                or float(np.max(np.abs(buf.applied_prev), initial=0.0)) != 0.0
            ):
                return 1
        pos, rad, vel = self.particles()
        if pos.shape[0] == 0:
            return k
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
            return 1
        big = k * self.dt
        c = self.opt.multirate_safety
        travel = c * (np.linalg.norm(vel, axis=1) + self.opt.gravity * big) * big
        for link in self.links:
            buf = self.buffers[link.name]
            sweep = c * float(np.max(np.linalg.norm(buf.v1, axis=1), initial=0.0)) * big
            lo = buf.x1.min(axis=0) - link.contact_radius - sweep
            hi = buf.x1.max(axis=0) + link.contact_radius + sweep
            if self._near_box(pos, rad + travel, lo, hi):
                return 1
        return k

    def _update_sleep(self) -> None:
        """Decide which structures sleep this step.

        A structure in a structure contact never sleeps: the other may strike it within a step,
        and a frozen structure would not take its share of that step's contact impulse.
        """
        links = self.links
        if not self.opt.sleep:
            for link in links:
                link.asleep = False
            return
        reach = None
        touching = () if self.contact is None else {links[k].name for k in self.contact.members}
        rv = self.opt.rest_velocity
        now = self.time
        buffers = self.buffers
        for link in links:
            if (link.needs_first_solve and link.solves == 0) or now < link.loaded_until or (
                touching and link.name in touching
            ):
                link.asleep = False
                continue
            buf = buffers[link.name]
            # no load now or last step, and every |v| at most rest_velocity (NaN: not at rest);
            # scalar reductions on the small arrays, the one that fails most often (a moving
            # structure) first
            if buf.n != 0:
                v1 = buf.v1
                if not (
                    _max(v1, None) <= rv
                    and -_min(v1, None) <= rv
                    and not _any(buf.force, None)
                    and not _any(buf.applied_prev, None)
                ):
                    link.asleep = False
                    continue
            if self.dem is None:
                link.asleep = True
                continue
            if self.particles is None:
                link.asleep = False
                continue
            if reach is None:
                reach = self._max_particle_reach()
            pos, r = reach
            if pos.shape[0] == 0:
                link.asleep = True
                continue
            lo = buf.x1.min(axis=0) - link.contact_radius
            hi = buf.x1.max(axis=0) + link.contact_radius
            link.asleep = not self._near_box(pos, r, lo, hi)

    # ------------------------------------------------------------------ the step
    def _solve_structures(
        self, active: list[StructureLink], forces: dict[str, np.ndarray], dt: float | None = None
    ) -> None:
        t = self.timers
        dt = self.dt if dt is None else dt
        bound = self._bound_st
        if bound is None or not bound.current(self):
            bound = self._bound_st = BoundStructures(self)
        for link in active:
            if bound.solve(self, link, forces[link.name], dt):  # one call (gipsy_cosim.bound_structure)
                continue
            p = link.participant
            buf = self.buffers[link.name]
            with t("exchange"):
                p.write(link.name, "contact_force", forces[link.name])
                if link.rotations:
                    p.write(link.name, "contact_moment", buf.moment)
            with t("structure"):
                p.advance(dt)
            with t("exchange"):
                x = p.read(link.name, "surface_position")
                v = p.read(link.name, "surface_velocity")
                w = p.read(link.name, "surface_angular_velocity") if link.rotations else None
            buf.set_end(x, v, w)

    def _advance_dem(self, active: list[StructureLink], k: int = 1) -> None:
        t = self.timers
        m = 1 if self.opt.dem_interpolates else self.opt.substeps * k
        h = self.dt * k / m if k > 1 else self.dt / m
        if m == 1 and self._bound is not False:  # one advance: through the bound arrays if it can
            if self._bound is None or not self._bound.current(self):
                self._bound = BoundDem(self) if can_bind(self.dem) else False
            if self._bound:
                self._bound.advance(self, active, h, k)
                return
        for buf in self.buffers.values():
            buf.clear_accumulator()
        # The surfaces move linearly from x0 to x1 over the step, so that is their velocity for the
        # DEM (contact damping, friction and the DEM's book of the interface work); for a
        # trapezoidal (Newmark 1/4, 1/2) structure it is (v0 + v1) / 2 exactly.
        vel = {lk.name: self.buffers[lk.name].chord_velocity(self.dt * k) for lk in active}
        for j in range(1, m + 1):
            alpha = j / m
            for link in active:
                buf = self.buffers[link.name]
                v = vel[link.name]
                if j < m:
                    with t("coupling"):
                        x, _, w = buf.at(alpha)
                else:  # the end state, as the structure gave it
                    x, w = buf.x1, buf.w1
                with t("exchange"):
                    self._write_surface(link, x, v, w if link.rotations else None)
            with t("dem"):
                self.dem.advance(h)
            for link in self.links:
                with t("exchange"):
                    f = self.dem.read(link.name, "contact_force")
                    mo = self.dem.read(link.name, "contact_moment") if link.rotations else None
                with t("coupling"):
                    mo = None if mo is None else self.sign * mo
                    self.buffers[link.name].accumulate(self.sign * f, mo, 1.0 / m)

    def _contact_stage(self) -> None:
        """Add the structures' contact over the step just solved to the interface buffers.

        Evaluated at the middle of each of ``substeps`` sub-steps, on the surfaces linearly
        interpolated over the step (as the DEM sees them), with the chord velocity; each
        sub-step's forces count 1 / substeps of the step's mean load. The midpoint rule makes the
        step's mean load, impulse and work second order in the sub-step (at the sub-steps' ends,
        as the DEM evaluates, the audit's error of the crossing beams fell only 1.98x per halving).
        """
        c = self.contact
        assert c is not None
        m = self.opt.substeps
        links = [self.links[i] for i in c.members]
        bufs = [self.buffers[lk.name] for lk in links]
        v = np.concatenate([b.chord_velocity(self.dt) for b in bufs])
        for j in range(1, m + 1):
            states = [b.at((j - 0.5) / m) for b in bufs]
            x = np.concatenate([st[0] for st in states])
            w = np.concatenate([st[2] for st in states]) if c.friction else None
            f, mo = c.evaluate(x, v, w, self.dt / m)
            for b, lk, fk, mk in zip(bufs, links, c.split(f), c.split(mo), strict=True):
                b.accumulate(fk, mk if lk.rotations else None, 1.0 / m)

    def step(self, max_steps: int = 1) -> StepReport:
        """Advance the coupled system by one coupling step H, or by k <= ``max_steps`` steps.

        ``max_steps > 1`` (and ``multirate > 1`` in the options) allows one multirate macro-step of
        k = min(max_steps, multirate) coupling steps when the reach test passes; the report's
        ``steps`` says how many steps were taken.

        The whole step is timed as ``coupling`` (the manager), with the engines' calls and the
        exchanges as their own stages inside it (exclusive): one timer around the manager's work
        instead of one per piece of it, and nothing of it left untimed.
        """
        if not self._initialized:
            self.initialize()
        with self.timers("coupling"):
            return self._step(max_steps)

    def _step(self, max_steps: int) -> StepReport:
        t = self.timers
        k = min(int(max_steps), self.opt.multirate)
        if k > 1:
            with t("coupling"):
                k = self._macro_ratio(k)
            if k > 1:
                return self._macro_step(k)
        active = self._wake_or_freeze()
        coupled = (self.dem is not None or self.contact is not None) and bool(active)
        iterate = self.opt.iterations > 1 and coupled
        if not iterate and (not coupled or self.opt.relaxation != "constant"):
            return self._plain_step(active)
        report = StepReport(solved={link.name: not link.asleep for link in self.links})
        applied = {name: buf.force.copy() for name, buf in self.buffers.items()}
        if iterate and self.opt.predictor == "linear":
            for name, prev in self._force_prev.items():  # 2 F_n - F_n-1
                applied[name] = 2.0 * applied[name] - prev
        if coupled and not iterate and self.opt.relaxation == "constant":
            # explicit relaxation: one relaxed fixed-point pass per step, from the load applied
            # last step (see the module docstring)
            w = self.opt.factor
            for name, buf in self.buffers.items():
                applied[name] = buf.applied_prev + w * (buf.force - buf.applied_prev)
        if iterate:
            with t("coupling"):
                dem_state = None if self.dem is None else self.dem.save_state()
                sc_state = None if self.contact is None else self.contact.save_state()
                st_states = {link.name: link.participant.save_state() for link in active}
            self.relaxation.start()
            qn = self.opt.relaxation == "iqn-ils"
            x_prev: np.ndarray | None = None
        for k in range(self.opt.iterations if iterate else 1):
            if k > 0:
                with t("coupling"):
                    if self.dem is not None:
                        self.dem.restore_state(dem_state)
                    if self.contact is not None:
                        self.contact.restore_state(sc_state)
                    for link in active:
                        link.participant.restore_state(st_states[link.name])
            self._solve_structures(active, applied)
            if self.dem is not None:
                self._advance_dem(active)
            if self.contact is not None:
                with t("coupling"):
                    if self.dem is None:
                        for buf in self.buffers.values():
                            buf.clear_accumulator()
                    self._contact_stage()
            report.iterations = k + 1
            if not iterate:
                break
            with t("coupling"):
                new = np.concatenate([self.buffers[lk.name].acc_force.ravel() for lk in active])
                old = np.concatenate([applied[lk.name].ravel() for lk in active])
                r = new - old
                # relative to the load applied (floored by the committed loads: a diverging iterate
                # must not make later residuals look small); the DEM's answer when both are zero
                scale = max(float(np.linalg.norm(old)), self._force_scale) or float(np.linalg.norm(new))
                res = float(np.linalg.norm(r)) / scale if scale > 0.0 else 0.0
                if not np.isfinite(res):
                    raise DivergenceError(
                        f"coupling step {self.step_index + 1}: the interface force is not finite",
                        step=self.step_index + 1,
                    )
                if qn:  # IQN-ILS: the interface displacement must settle too; a contact switch resets
                    res = max(res, self._displacement_change(active, x_prev, res))
                    x_prev = np.concatenate([self.buffers[lk.name].x1.ravel() for lk in active])
                    self._qn_contacts(active, k)
                report.residual = res
                if res <= self.opt.tolerance:
                    report.converged = True
                    break
                report.converged = False
                if k == self.opt.iterations - 1:
                    break
                upd = self.relaxation.next_input(old, r)
                off = 0
                for lk in active:
                    n = applied[lk.name].size
                    applied[lk.name] = upd[off : off + n].reshape(-1, 3)
                    off += n
        self._commit(applied, 1, False)
        if iterate:
            new = np.concatenate([self.buffers[lk.name].force.ravel() for lk in active])
            self._force_scale = max(self._force_scale, float(np.linalg.norm(new)))
        self.iterations_total += report.iterations
        self.unconverged_steps += int(not report.converged)
        self.step_index += 1
        self.time = self.step_index * self.dt
        self.last = report
        return report

    def _plain_step(self, active: list[StructureLink]) -> StepReport:
        """The explicit staggered step (no iterations, no relaxation): what :meth:`_step` does then.

        The common case, without the tests and the loop of the iterated step that cannot fire.
        """
        report = StepReport(solved={link.name: not link.asleep for link in self.links})
        applied = {name: buf.force.copy() for name, buf in self.buffers.items()}
        self._solve_structures(active, applied)
        if self.dem is not None:
            self._advance_dem(active)
        if self.contact is not None:
            with self.timers("coupling"):
                if self.dem is None:
                    for buf in self.buffers.values():
                        buf.clear_accumulator()
                self._contact_stage()
        self._commit(applied, 1, False)
        self.iterations_total += 1
        self.step_index = i = self.step_index + 1
        self.time = i * self.dt
        self.last = report
        return report

    def steps(self, k: int) -> int:
        """Up to ``k`` plain staggered steps in one compiled chunk (:mod:`gipsy_cosim.fused`), else one step.

        Returns the steps taken; after a chunk, ``chunk.rows`` of them (0: the one step was
        :meth:`step`'s) with their resultant forces in ``chunk.totals``. The same states as k
        calls of :meth:`step`, bit for bit.
        """
        if not self._initialized:
            self.initialize()
        f = self.chunk
        if k > 1 and f is not False and self._chunk_wait <= 0:
            if f is None or not f.current(self):
                f = self.chunk = make_fused(self)
            if f:
                done = f.run(self, k)
                if done:
                    self.last = StepReport(solved={link.name: True for link in self.links})
                    return done
            self._chunk_wait = 16  # not now (a structure at rest, a log to open, not bound yet)
        self._chunk_wait -= 1
        if f:
            f.rows = 0
        self.step()
        return 1

    def free_steps(self, k: int) -> StepReport:
        """Take k coupling steps with nothing to couple (no structure, no structure contact): one DEM advance.

        What k calls of :meth:`step` do then, in one engine call (:mod:`gipsy_cosim.free_run`).
        """
        if self.contact is not None or self.dem is None:
            raise ValueError("internal: free_steps() with structures to couple")
        if not self._initialized:
            self.initialize()
        if self.links:  # every structure asleep, nothing in reach for k steps: a macro-step solves none
            with self.timers("coupling"):
                return self._macro_step(k)
        with self.timers("dem"):
            self.dem.advance(k * self.dt)
        self.iterations_total += k
        self.step_index += k
        self.time = self.step_index * self.dt
        self.last = StepReport(steps=k)
        return self.last

    def asleep_for(self, k: int) -> int:
        """K if every structure sleeps now and nothing can reach one within k steps, else 1."""
        if not self.links or self.contact is not None or self.particles is None:
            return 1
        if self._initialized and not all(link.asleep for link in self.links):
            return 1  # one awake last step: step as usual (no reach test on the hot path)
        if not self._initialized:
            self.initialize()
        with self.timers("coupling"):
            self._update_sleep()
            if not all(link.asleep for link in self.links):
                return 1
            return self._macro_ratio(k)

    def _wake_or_freeze(self) -> list[StructureLink]:
        """Decide who sleeps this step; a sleeping structure's surface stays where it is, at rest.

        Returns the structures to solve. (Called inside the step's ``coupling`` timer.)
        """
        self._update_sleep()
        active = []
        for link in self.links:
            if link.asleep:
                buf = self.buffers[link.name]
                buf.x1[...] = buf.x0
                buf.v1.fill(0.0)
            else:
                active.append(link)
        return active

    def _macro_step(self, k: int) -> StepReport:
        """One multirate macro-step of k coupling steps (no contact load, nothing within reach)."""
        t = self.timers
        active = self._wake_or_freeze()
        report = StepReport(solved={link.name: not link.asleep for link in self.links}, steps=k)
        applied = {name: buf.force.copy() for name, buf in self.buffers.items()}
        self._solve_structures(active, applied, dt=k * self.dt)
        self._advance_dem(active, k)
        with t("coupling"):
            hit = self._commit(applied, k)
        self.macro_steps += 1
        self.macro_contacts += int(hit)
        self.iterations_total += k
        self.step_index += k
        self.time = self.step_index * self.dt
        self.last = report
        return report

    def _displacement_change(
        self, active: list[StructureLink], x_prev: np.ndarray | None, res: float
    ) -> float:
        """The change of the surfaces' end positions since the last iteration.

        Relative to the largest displacement from the initial surfaces seen so far (positions are
        absolute coordinates: a step's increment alone can be below their rounding). On a step's
        first iteration there is nothing to compare with: 0 if the load residual ``res`` is exactly
        0 (the structure got exactly the load the DEM answers, e.g. no contact), else inf.
        """
        x1 = np.concatenate([self.buffers[lk.name].x1.ravel() for lk in active])
        u = np.concatenate([(self.buffers[lk.name].x1 - self._x_ref[lk.name]).ravel() for lk in active])
        scale = max(self._disp_scale, float(np.linalg.norm(u)))
        if x_prev is None:
            return 0.0 if res == 0.0 else math.inf
        # a change below the rounding of the coordinates themselves is no change
        rounding = 64.0 * np.finfo(float).eps * float(np.max(np.abs(x1), initial=0.0)) * math.sqrt(x1.size)
        change = max(float(np.linalg.norm(x1 - x_prev)) - rounding, 0.0)
        return 0.0 if change == 0.0 else (change / scale if scale > 0.0 else math.inf)

    def _qn_contacts(self, active: list[StructureLink], k: int) -> None:
        """Drop quasi-Newton history when the contact set or the solved structures changed.

        The contact set is the set of coupling points with a load. When the solved structures
        change, the interface vector itself changes: everything goes. When the contact set changes,
        the interface map is another one than the past steps': their columns go, and this step's
        secants stay. They sample the map the iterates now move on, switches included; dropping them
        too would leave only constant relaxation wherever a contact patch moves across nodes every
        iteration (a ball on a plate: 85 drops in 35 steps and unconverged steps at a mass ratio of
        7, tests/coupling/test_heavy_on_light.py).
        """
        solved = tuple(lk.name for lk in active)
        contacts = tuple(np.any(self.buffers[lk.name].acc_force != 0.0, axis=1).tobytes() for lk in active)
        if self._qn_key is not None:
            if solved != self._qn_key[0]:
                self.relaxation.reset()
                self.qn_resets += 1
            elif contacts != self._qn_key[1] and self.relaxation.forget_past():
                self.qn_resets += 1
        self._qn_key = (solved, contacts)

    def _commit(self, applied: dict[str, np.ndarray], k: int, hit_wanted: bool = True) -> bool:
        """End the step of ``k`` coupling steps: check, book the applied loads, keep the DEM's new ones.

        Returns whether any structure now carries a contact load (a multirate macro-step's miss;
        with ``hit_wanted`` False, False: a single step does not ask).
        """
        hit = False
        opt = self.opt
        iqn = opt.relaxation == "iqn-ils"
        linear = opt.predictor == "linear"
        exchanged = self.dem is not None or self.contact is not None
        buffers = self.buffers
        for link in self.links:
            name = link.name
            buf = buffers[name]
            acc = buf.acc_force
            # finite: one sum each (a NaN or inf makes it non-finite; only then the full test,
            # which also rules out an overflow of the sum of finite values)
            if not math.isfinite(float(_sum(acc, None)) + float(_sum(buf.x1, None))) and not (
                np.isfinite(acc).all() and np.isfinite(buf.x1).all()
            ):
                first, last = self.step_index + 1, self.step_index + k
                when = (
                    f"coupling step {first} (t = {first * self.dt:.6g} s)"
                    if k == 1
                    else f"coupling steps {first}..{last}"
                )
                raise DivergenceError(
                    f"{when}: structure {name!r} got a non-finite contact force or surface position; "
                    "the last output frame is the last good state",
                    step=last,
                )
            asleep = link.asleep
            if asleep:
                applied[name] = buf.applied_prev.copy()
            if iqn and name in self._x_ref:
                u = float(np.linalg.norm(buf.x1 - self._x_ref[name]))
                self._disp_scale = max(self._disp_scale, u)
            buf.commit_step(applied[name], mean=link.mean_loads)
            if exchanged:
                if linear:
                    self._force_prev[name] = buf.force.copy()
                np.copyto(buf.force, acc)
                np.copyto(buf.moment, buf.acc_moment)
                if hit_wanted and not hit:
                    hit = bool(_any(acc, None))  # finite here: any() is "a value != 0"
            if not asleep:
                link.solves += 1
        return hit

    # ------------------------------------------------------------------ checkpoints
    def save_state(self) -> dict:
        """The manager's own state (buffers, counters, sleep flags), for checkpoints and restarts."""
        bufs = {}
        for name, b in self.buffers.items():
            bufs[name] = {
                k: getattr(b, k).copy()
                for k in ("x0", "x1", "v0", "v1", "w0", "w1", "force", "moment", "applied_prev")
            } | {"work": b.work}
        links = {lk.name: {"solves": lk.solves, "asleep": lk.asleep} for lk in self.links}
        return {
            "step": self.step_index,
            "iterations_total": self.iterations_total,
            "unconverged_steps": self.unconverged_steps,
            "force_scale": self._force_scale,
            "disp_scale": self._disp_scale,
            "qn_resets": self.qn_resets,
            "force_prev": {k: v.copy() for k, v in self._force_prev.items()},
            "qn_key": self._qn_key,
            # its attributes, as data (IQN-ILS keeps columns across steps)
            "relaxation": copy.deepcopy(vars(self.relaxation)),
            "buffers": bufs,
            "links": links,
        } | ({} if self.contact is None else {"structure_contact": self.contact.save_state()})

    def restore_state(self, state: dict) -> None:
        """Return to :meth:`save_state` (the engines restore their own states)."""
        self.step_index = int(state["step"])
        self.time = self.step_index * self.dt
        self.iterations_total = int(state["iterations_total"])
        self.unconverged_steps = int(state["unconverged_steps"])
        self._force_scale = float(state["force_scale"])
        self._disp_scale = float(state.get("disp_scale", 0.0))
        self.qn_resets = int(state.get("qn_resets", 0))
        self._force_prev = {k: np.array(v) for k, v in state.get("force_prev", {}).items()}
        self._qn_key = state.get("qn_key")
        if "relaxation" in state:
            self.relaxation.__dict__.update(copy.deepcopy(state["relaxation"]))
        for name, d in state["buffers"].items():
            b = self.buffers[name]
            for k, v in d.items():
                if k == "work":
                    b.work = float(v)
                else:
                    getattr(b, k)[...] = v
        if self.contact is not None and "structure_contact" in state:
            self.contact.restore_state(state["structure_contact"])
        for lk in self.links:
            lk.solves = int(state["links"][lk.name]["solves"])
            lk.asleep = bool(state["links"][lk.name]["asleep"])
        self._initialized = True

    # ------------------------------------------------------------------ audit
    def interface_work(self) -> dict[str, float]:
        """Work of the interface loads on each structure so far [J] (structure side of the audit)."""
        return {name: buf.work for name, buf in self.buffers.items()}

    def contact_figures(self) -> tuple[int, float]:
        """Coupling points with a contact load now, and the largest |total force| of a structure [N].

        From the exchange buffers: no engine call, no communication.
        """
        loaded = sum(int(np.count_nonzero(np.any(b.force != 0.0, axis=1))) for b in self.buffers.values())
        force = max((float(np.linalg.norm(b.total_force)) for b in self.buffers.values()), default=0.0)
        return loaded, force

    def total_contact_force(self, name: str) -> np.ndarray:
        """Resultant of the latest DEM contact force on a structure [N]."""
        return self.buffers[name].total_force.copy()
