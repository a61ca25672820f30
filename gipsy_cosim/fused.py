# SPDX-License-Identifier: GPL-3.0-or-later
"""The plain staggered step, k steps at a time in one compiled loop (issue 18: the manager's Python).

:meth:`StaggeredCoupling.steps <gipsy_cosim.coupling.StaggeredCoupling.steps>` takes up to k
coupling steps through :class:`FusedSteps` where the scene allows it, else one step of
:meth:`~gipsy_cosim.coupling.StaggeredCoupling.step`. Per coupling step the C loop
(:mod:`gipsy_cosim.fused_source`) does the manager's work, the exchanges and the DEM's one helper
call; Python is entered once per step for each structure's own solve (``FusedSurface.step``) and
once per chunk for the bookkeeping (counters, the engines' own records, the per-step history rows).

When it applies (checked per chunk; otherwise the step is the Python one, unchanged):

- the compiled library builds and its sums are numpy's (:mod:`gipsy_cosim.fused_lib`), and
  ``GIPSY_FUSED`` is not ``0``;
- a DEM that binds and offers ``fused_dem`` (LIGGGHTS on one rank, no inlets or outlets, no moving
  walls, no surface written by hand, no log to open or close within the chunk);
- every structure bound and offering ``fused_surface`` (beams on one rank);
- the plain staggered step: one iteration, no relaxation, no predictor, one DEM advance per step
  (``dem_interpolates`` or one sub-step), forces on the structures (``dem_force_sign`` +1), no
  structure contact, multirate off;
- every structure awake: a step at whose start a structure might sleep (at rest, unloaded) ends the
  chunk, and the manager's reach test decides it in Python.

Every value is the Python path's, bit for bit: the same operations in the same order (the sums
numpy's, checked at load). A non-finite contact force or surface position raises the
:class:`~gipsy_cosim.errors.DivergenceError` of the Python commit, naming the same step; the
steps before it are booked as done. Stage clocks: the time between the C phases is the
structures' (their solves), the point maps the exchange's, the helper call the DEM's; the rest of
the chunk is the manager's.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np

from gipsy_cosim.errors import DivergenceError
from gipsy_cosim.fused_lib import fused_enabled, fused_library
from gipsy_cosim.fused_parts import FusedSurface

StaggeredCoupling = Any  # gipsy_cosim.coupling.StaggeredCoupling, which imports this module

__all__ = ["FusedSteps", "fused_reason", "make_fused"]

_P, _I, _D = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
_STEP, _DONE, _PYTHON, _DIVERGED, _DEM_BAD = range(5)
#: most steps of one chunk (the per-step records of a chunk are kept until its end)
MAX_CHUNK = 1024


class _Link(ctypes.Structure):
    """``fused_link`` of the C source (every field 8 bytes, in the same order)."""

    _fields_ = [
        ("n", _I), ("rot", _I),
        *((k, _P) for k in ("x0", "x1", "v0", "v1", "w0", "w1", "force", "moment", "acc_force",
                            "acc_moment", "applied_prev", "applied", "chord", "dem_force", "dem_moment")),
        ("slot", _I), ("load_force", _P), ("load_moment", _P), ("scratch", _P), ("mean_in", _I),
        ("keep", _D), ("gamma", _D),
        *((k, _P) for k in ("d_ptr", "d_col", "d_val", "s_ptr", "s_col", "s_val", "disp", "vel",
                            "reference")),
        ("want_w", _I), ("mean_work", _I), ("work", _D), ("loaded_until", _D), ("needs_first", _I),
        ("solves", _I), ("rec_force", _P), ("rec_moment", _P), ("totals", _P),
    ]


class _Ctx(ctypes.Structure):
    """``fused_ctx`` of the C source."""

    _fields_ = [
        ("n_links", _I), ("links", _P), ("dem", _P), ("fix", _P), ("dem_steps", _I), ("interpolate", _I),
        ("end_of_step", _I), ("write", _P), ("box", _P), ("bad", _P), ("works", _P), ("work_acc", _P),
        ("n_slots", _I), ("log_every", _I), ("logging", _I), ("quiet_ok", _I), ("dem_count", _I),
        ("dem_time", _D), ("dem_dt", _D), ("dt", _D), ("step", _I), ("sleep_test", _I),
        ("rest_velocity", _D), ("k", _I), ("done", _I), ("failed_link", _I), ("quiet", _I),
        ("t_structure", _D), ("t_exchange", _D), ("t_dem", _D), ("mark", _D),
    ]


def _ptr(a: np.ndarray | None) -> int | None:
    return None if a is None else a.ctypes.data


def _fits(a: np.ndarray | None, shape: tuple[int, ...], dtype: Any = np.float64) -> bool:
    return a is not None and a.dtype == dtype and a.shape == shape and a.flags.c_contiguous


def fused_reason(c: StaggeredCoupling) -> str | None:
    """Why the coupling's steps cannot be chunked now (its settings and engines), or None."""
    o = c.opt
    if not fused_enabled():
        return "GIPSY_FUSED=0"
    if c.dem is None or not callable(getattr(c.dem, "fused_dem", None)):
        return "no DEM with a fused advance"
    if not c.links:
        return "no structure"
    if c.contact is not None:
        return "structure contact"
    if o.iterations != 1 or o.relaxation != "none" or o.predictor != "none":
        return "iterations, relaxation or a predictor"
    if not (o.dem_interpolates or o.substeps == 1):
        return "DEM sub-steps written one by one"
    if o.multirate > 1:
        return "multirate"
    if c.sign != 1.0:
        return "a DEM that returns forces on the particles"
    return None


class FusedSteps:
    """The C loop's context for one coupling's buffers and bindings (built once, checked per chunk)."""

    def __init__(self, c: StaggeredCoupling, lib: Any, surfaces: list[FusedSurface]) -> None:
        self._call = lib.fused_step
        self.bound_dem, self.bound_st = c._bound, c._bound_st
        self.surfaces = surfaces
        self.links = list(c.links)
        self.buffers = [c.buffers[lk.name] for lk in c.links]
        self._recorders = [getattr(lk.participant, "record_bound_steps", None) for lk in c.links]
        n_links = len(c.links)
        self._structs = (_Link * n_links)()
        self._keep: list[Any] = []
        self._cap = 0
        self.totals: list[np.ndarray] = []
        self._rec: list[tuple[np.ndarray | None, np.ndarray | None]] = []
        self._arrays: list[tuple[np.ndarray, np.ndarray] | None] = [None] * n_links
        for j, (link, buf, s) in enumerate(zip(c.links, self.buffers, surfaces, strict=True)):
            n = buf.n
            f = self.bound_st.force[link.name]
            chord, dem_f, dem_m = (self.bound_dem.vel[link.name], self.bound_dem.force[link.name],
                                   self.bound_dem.moment[link.name])
            shape = (n, 3)
            rot = bool(link.rotations)
            moment_ok = (s.load_moment is None) == (not rot) and (dem_m is None) == (not rot)
            if not (all(_fits(a, shape) for a in (f, chord, dem_f, s.load_force, s.reference)) and moment_ok
                    and (not rot or (_fits(dem_m, shape) and _fits(s.load_moment, shape)))):
                raise ValueError(f"{link.name}: arrays the C loop does not cover")
            if not (all(_fits(a, (3 * n + 1,), np.intc) for a in (s.d_ptr, s.s_ptr))
                    and all(a.dtype == np.intc and a.flags.c_contiguous for a in (s.d_col, s.s_col))
                    and all(a.dtype == np.float64 and a.flags.c_contiguous for a in (s.d_val, s.s_val))):
                raise ValueError(f"{link.name}: point maps the C loop does not cover")
            scratch = np.empty(shape)
            self._keep.append((f, chord, dem_f, dem_m, scratch, s))
            L = self._structs[j]
            L.n, L.rot = n, int(rot)
            for k in ("x0", "x1", "v0", "v1", "w0", "w1", "force", "moment", "acc_force", "acc_moment",
                      "applied_prev"):
                a = getattr(buf, k)
                if not _fits(a, shape):
                    raise ValueError(f"{link.name}.{k}: not a contiguous ({n}, 3) array")
                setattr(L, k, a.ctypes.data)
            L.applied, L.chord, L.dem_force, L.dem_moment = _ptr(f), _ptr(chord), _ptr(dem_f), _ptr(dem_m)
            L.load_force, L.load_moment, L.scratch = _ptr(s.load_force), _ptr(s.load_moment), _ptr(scratch)
            L.mean_in, L.keep, L.gamma = int(s.mean), s.keep, s.gamma
            for k in ("d_ptr", "d_col", "d_val", "s_ptr", "s_col", "s_val", "reference"):
                setattr(L, k, getattr(s, k).ctypes.data)
            L.want_w = int(rot)
            L.mean_work = int(link.mean_loads)
            L.needs_first = int(link.needs_first_solve)
        self.write = np.zeros(len(self.bound_dem.write), dtype=np.intc)
        self.work_acc = np.zeros(len(self.write))
        ctx = self._ctx = _Ctx()
        ctx.n_links = n_links
        ctx.links = ctypes.addressof(self._structs)
        ctx.write, ctx.work_acc, ctx.n_slots = _ptr(self.write), _ptr(self.work_acc), len(self.write)
        self._address = ctypes.addressof(ctx)
        self._dem: Any = None  # the DEM's plan whose function and arrays ctx holds
        self.taken = 0  # coupling steps taken in chunks so far
        self.rows = 0  # per-step history rows of the last chunk (its steps done)
        self.first = 0  # the coupling step index before the last chunk

    def current(self, c: StaggeredCoupling) -> bool:
        """Whether this context is of the coupling's buffers, bindings and links."""
        if c._bound is not self.bound_dem or c._bound_st is not self.bound_st:
            return False
        if len(c.links) != len(self.links):
            return False
        if not (self.bound_dem.current(c) and self.bound_st.current(c)):
            return False
        return all(a is b for a, b in zip(c.links, self.links, strict=True)) and all(
            s.current() for s in self.surfaces
        )

    def _capacity(self, k: int) -> None:
        if k <= self._cap:
            return
        cap = max(k, 2 * self._cap, 16)
        self.totals, self._rec = [], []
        for L, buf, rec in zip(self._structs, self.buffers, self._recorders, strict=True):
            t = np.zeros((cap, 3))
            self.totals.append(t)
            L.totals = t.ctypes.data
            if rec is not None:
                rf, rm = np.zeros((cap, buf.n, 3)), (np.zeros((cap, buf.n, 3)) if L.rot else None)
                L.rec_force, L.rec_moment = _ptr(rf), _ptr(rm)
            else:
                rf = rm = None
            self._rec.append((rf, rm))
        self._cap = cap

    def run(self, c: StaggeredCoupling, k: int) -> int:
        """Up to ``k`` coupling steps; the steps taken (0: the coming step must be the Python one)."""
        self.rows = 0  # first: a raise below must not leave the last chunk's rows to be written again
        self.first = c.step_index
        k = min(int(k), MAX_CHUNK)
        dem = c.dem.fused_dem(c.dt)
        if dem is None:
            return 0
        self._capacity(k)
        ctx = self._ctx
        if dem is not self._dem:  # a new plan: its function and arrays (the same one: as they were)
            if dem.works.shape != self.work_acc.shape or dem.bad.dtype != np.intc or dem.box.shape != (6,):
                return 0
            ctx.dem, ctx.fix, ctx.dem_steps = dem.function, dem.fix, dem.steps
            ctx.interpolate, ctx.end_of_step = int(dem.interpolate), int(dem.end_of_step)
            ctx.box, ctx.bad, ctx.works = _ptr(dem.box), _ptr(dem.bad), _ptr(dem.works)
            for L, link in zip(self._structs, self.links, strict=True):
                L.slot = dem.slot[link.name]
            self._dem = dem
        self.work_acc[:] = dem.work
        ctx.log_every, ctx.logging, ctx.quiet_ok = dem.log_every, int(dem.logging), int(dem.quiet_ok)
        ctx.dem_count, ctx.dem_time, ctx.dem_dt = dem.count, dem.time, dem.dt
        o = c.opt
        ctx.dt, ctx.step = c.dt, c.step_index
        ctx.sleep_test = int(o.sleep and c.particles is not None)
        ctx.rest_velocity = o.rest_velocity
        ctx.k, ctx.done, ctx.failed_link = k, 0, -1
        ctx.t_structure = ctx.t_exchange = ctx.t_dem = 0.0
        structs = self._structs
        for j, (link, buf, s) in enumerate(zip(self.links, self.buffers, self.surfaces, strict=True)):
            if link.asleep:
                return 0  # it slept last step: the manager's own step decides whether it wakes
            L = structs[j]
            L.work, L.loaded_until, L.solves = buf.work, link.loaded_until, link.solves
            disp, vel = arrays = s.arrays()
            known = self._arrays[j]
            if known is None or known[0] is not disp or known[1] is not vel:  # the state's storage
                L.disp, L.vel = disp.ctypes.data, vel.ctypes.data
                self._arrays[j] = arrays
            s.prepare(c.dt)
        steps = [s.step for s in self.surfaces]
        call, address = self._call, self._address
        t = c.timers
        status = -1
        with t("coupling"):
            try:
                status = call(address, 0)
                while status == _STEP:
                    for step in steps:
                        step()
                    status = call(address, 1)
            finally:
                self._book(c, dem, status)
                t.move("coupling", "structure", ctx.t_structure)
                t.move("coupling", "exchange", ctx.t_exchange)
                t.move("coupling", "dem", ctx.t_dem)
        if status == _DIVERGED:
            name = self.links[int(ctx.failed_link)].name
            first = c.step_index + 1
            raise DivergenceError(
                f"coupling step {first} (t = {first * c.dt:.6g} s): structure {name!r} got a non-finite "
                "contact force or surface position; the last output frame is the last good state",
                step=first,
            )
        if status == _DEM_BAD:
            dem.refused(int(dem.bad[0]))
        return int(ctx.done)

    def _book(self, c: StaggeredCoupling, dem: Any, status: int) -> None:
        """The chunk's steps into the manager's and the engines' own counters (also on an error)."""
        ctx = self._ctx
        done = int(ctx.done)
        solved = status not in (_STEP, _DONE, _PYTHON, -1)  # a step solved but not committed
        if done > 0 or solved:
            dem.finish(int(ctx.dem_count), float(ctx.dem_time), self.work_acc, self.write)
        for L, link, buf in zip(self._structs, self.links, self.buffers, strict=True):
            link.solves = int(L.solves)
            buf.work = float(L.work)
        recorded = done + int(solved or status == _STEP)
        for rec, (rf, rm) in zip(self._recorders, self._rec, strict=True):
            if rec is not None and recorded:
                rec(self.first, rf[:recorded], None if rm is None else rm[:recorded])
        if done == 0:
            return
        c.step_index += done
        c.time = c.step_index * c.dt
        c.iterations_total += done
        for link in self.links:
            link.asleep = False
        self.rows = done
        self.taken += done


def make_fused(c: StaggeredCoupling) -> FusedSteps | bool | None:
    """A :class:`FusedSteps` for the coupling as it is bound now; False where it never applies, None: not yet.

    None while the manager has not bound its arrays to the engines (before its first coupled step).
    """
    if fused_reason(c) is not None or c._bound is False:
        return False
    if c._bound is None or c._bound_st is None or not (c._bound.current(c) and c._bound_st.current(c)):
        return None
    surfaces = []
    for link in c.links:  # first: the cheap refusals (several ranks, model: auto) before any build
        get = getattr(link.participant, "fused_surface", None)
        s = get() if callable(get) else None
        if s is None or link.name not in c._bound_st.force:
            return False  # a structure that cannot split its step (several ranks, model: auto)
        surfaces.append(s)
    lib = fused_library()
    if lib is None or not _same_layout(lib):
        return False
    try:
        return FusedSteps(c, lib, surfaces)
    except ValueError:
        return False


def _same_layout(lib: ctypes.CDLL) -> bool:
    """Whether the C structs are laid out as their ctypes mirrors :class:`_Link` and :class:`_Ctx`."""
    got = np.zeros(4, dtype=np.int64)
    lib.fused_layout.argtypes = [_P]
    lib.fused_layout.restype = None
    lib.fused_layout(got.ctypes.data)
    want = (ctypes.sizeof(_Link), ctypes.sizeof(_Ctx), _Link.totals.offset, _Ctx.mark.offset)
    return tuple(int(v) for v in got) == want
