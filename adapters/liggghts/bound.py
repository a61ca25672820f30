# SPDX-License-Identifier: GPL-3.0-or-later
"""Coupling surfaces bound to arrays the coupling manager owns: one helper call per coupling step.

:meth:`LiggghtsEngine.bind <gipsy_liggghts.engine.LiggghtsEngine.bind>` hands the helper the
addresses of the manager's arrays once: the surface targets it reads (positions, velocities,
spins) and the loads it writes back (mean force and moment over the advance). Then
:meth:`~gipsy_liggghts.engine.LiggghtsEngine.advance_bound` does in one C call what
``write`` x 3, ``advance`` and ``read`` x 2 do: it checks and takes the targets, runs the DEM steps
and puts the loads into the manager's arrays, with no Python copy and no allocation. The
arithmetic is that of the separate calls (the same copies, sums and divisions), so the results
are bitwise the same.

The engine's own view of a bound surface (``read``, ``save_state``) is the bound arrays
themselves after each bound advance: the last written targets and the last loads.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_liggghts.spec import BeamSurface, LoadAverage

LiggghtsEngine = Any  # gipsy_liggghts.engine.LiggghtsEngine, which imports this module

__all__ = ["BoundSurfaces"]


def _addr(a: np.ndarray | None, n: int, what: str) -> int | None:
    if a is None:
        return None
    if a.dtype != np.float64 or not a.flags.c_contiguous or a.shape != (n, 3):
        raise ConfigError(
            f"{what}: given an array of {a.dtype} {a.shape} (contiguous {a.flags.c_contiguous}), "
            f"expected a contiguous float64 array of shape ({n}, 3) to bind"
        )
    return a.ctypes.data


class BoundSurfaces:
    """The bindings of one engine, in slot order (the order of :meth:`bind` calls)."""

    def __init__(self, engine: LiggghtsEngine) -> None:
        self.engine = engine
        self.names: list[str] = []
        self.arrays: list[tuple[np.ndarray, ...]] = []  # kept alive while bound
        self.slots: list[tuple] = []  # (the engine's surface, x, v, w, force, moment) by slot
        self.works = np.zeros(0)
        self.bad = np.zeros(1, dtype=np.intc)
        self._flags: np.ndarray | None = None  # the last flag array (its address is in _args)
        self._args: tuple = ()
        d = engine.spec.domain
        self.box = np.array([*d.lo, *d.hi], dtype=float)

    def clear(self) -> None:
        """Drop every binding."""
        lmp = self.engine._require()
        lmp.helper.gh_bind_clear(lmp.fix)
        self.names, self.arrays, self.slots, self.works = [], [], [], np.zeros(0)
        self._flags = None

    def bind(
        self,
        mesh: str,
        x: np.ndarray,
        v: np.ndarray,
        w: np.ndarray | None,
        force: np.ndarray,
        moment: np.ndarray | None,
    ) -> int:
        """Bind surface ``mesh`` to the caller's arrays; its slot."""
        eng = self.engine
        lmp = eng._require()
        s = eng._surface(mesh)
        beam = isinstance(s.spec, BeamSurface)
        n = s.spec.count if beam else len(s.spec.nodes)
        if mesh in self.names:
            raise ConfigError(f"mesh: given {mesh!r} twice, expected each surface bound once")
        if not beam:
            w = moment = None
        ptrs = [_addr(a, n, f"{mesh}.{k}") for a, k in ((x, "x"), (v, "v"), (w, "w"), (force, "force"),
                                                          (moment, "moment"))]
        slot = int(lmp.helper.gh_bind(lmp.fix, 0 if beam else 1, s.index, *ptrs))
        self.names.append(mesh)
        self.arrays.append((x, v, w, force, moment))
        self.slots.append((s, x, v, w, force, moment))
        self.works = np.zeros(len(self.names))
        self._flags = None
        return slot

    def advance(self, n: int, write: np.ndarray, quiet: bool = False) -> None:
        """One coupled advance of ``n`` DEM steps; ``write[slot]`` != 0: take that slot's targets.

        ``quiet``: run the steps without LIGGGHTS' ``run`` command where it allows (nothing
        printed; helper/coupled_step.cpp ``quiet_run``).
        """
        eng = self.engine
        lmp = eng._require()
        if write is not self._flags:  # the caller's flag array, checked and its address kept once
            flags = np.ascontiguousarray(write, dtype=np.intc)
            if flags.shape != (len(self.names),):
                raise ConfigError(f"write: given shape {flags.shape}, expected ({len(self.names)},) flags")
            self._flags = write if flags is write else None
            self._args = (
                int(eng.spec.interpolate), int(eng.spec.load_average is LoadAverage.END_OF_STEP),
                flags.ctypes.data, self.box.ctypes.data, self.bad.ctypes.data, self.works.ctypes.data,
            )
        else:
            flags = write
        k = lmp.helper.gh_coupled_advance(lmp.fix, n, *self._args, int(quiet))
        if k < 0:  # a bad target: the engine's own write says what and where (nothing was changed)
            self.refused(int(self.bad[0]))
        for (s, x, v, w, force, moment), flag, dw in zip(
            self.slots, flags.tolist(), self.works.tolist(), strict=True
        ):
            if flag:
                s.x, s.v = x, v
                if w is not None:
                    s.omega = w
                s.dirty = False
            s.force = force
            if moment is not None:
                s.moment = moment
            s.work += dw

    def refused(self, slot: int) -> None:
        """Raise the error of ``slot``'s target that the helper refused (the engine's ``write`` names it)."""
        eng = self.engine
        name, (x, v, w, _, _) = self.names[slot], self.arrays[slot]
        eng.write(name, "surface_position", x)
        eng.write(name, "surface_velocity", v)
        if w is not None:
            eng.write(name, "surface_angular_velocity", w)
        raise ConfigError(f"{name}: the helper refused a target that the engine accepts")
