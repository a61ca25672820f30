# SPDX-License-Identifier: GPL-3.0-or-later
"""One gather of all particles per coupling step, shared by the output, the monitor and the reach tests.

Gathering every particle is collective and costs a pass over all atoms, so a run takes it at most
once per step: :class:`ParticleSnapshots` keeps the last one until the step index changes (or
:meth:`ParticleSnapshots.invalidate` is called after a restore). The arrays are in the order of
the ids of the first snapshot; particles that left the domain since are NaN (mass 0) there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gipsy_cosim.protocol import DemEngine, Particles

__all__ = ["ParticleFrame", "ParticleSnapshots"]


@dataclass(frozen=True)
class ParticleFrame:
    """The particles at one step: as the engine gave them (``raw``) and in the first ids' order."""

    raw: Particles
    arrays: dict[str, np.ndarray]  # id, radius, position, velocity, spin, mass (+ lost: int)

    def reach(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, radii, velocities) of the particles still in the domain."""
        a = self.arrays
        ok = np.all(np.isfinite(a["position"]), axis=1)
        return a["position"][ok], a["radius"][ok], a["velocity"][ok]


class ParticleSnapshots:
    """The particle snapshot of the current step, taken from ``dem`` at most once per step."""

    def __init__(self, dem: DemEngine) -> None:
        self.dem = dem
        self.gathers = 0  # how many gathers were made (tests count them)
        self._key: int | None = None
        self._frame: ParticleFrame | None = None
        self._ids: np.ndarray | None = None
        self._radius: np.ndarray | None = None

    def invalidate(self) -> None:
        """Forget the snapshot (the engine's state was restored)."""
        self._key, self._frame = None, None

    def last(self) -> ParticleFrame | None:
        """The last frame gathered, of whatever step (None before the first); no engine call."""
        return self._frame

    def at(self, step: int) -> ParticleFrame:
        """The snapshot of step ``step`` (gathered now if it is not the one kept)."""
        if self._frame is None or self._key != step:
            self._frame = self._take()
            self._key = step
        return self._frame

    def _take(self) -> ParticleFrame:
        p = self.dem.particles()
        self.gathers += 1
        d = {k: np.asarray(getattr(p, k)) for k in ("radius", "position", "velocity", "spin", "mass")}
        d["id"] = np.asarray(p.ids)
        if self._ids is None and hasattr(self.dem, "id_universe"):  # ids that appear later too (inlets)
            ids, radius = self.dem.id_universe()
            self._ids, self._radius = np.asarray(ids).copy(), np.asarray(radius, dtype=float).copy()
        if self._ids is None:
            self._ids = d["id"].copy()
            self._radius = np.asarray(d["radius"], dtype=float).copy()
        if d["id"].shape != self._ids.shape or np.any(d["id"] != self._ids):
            idx = np.searchsorted(self._ids, d["id"])
            full: dict[str, np.ndarray] = {"id": self._ids, "radius": self._radius}
            for k in ("position", "velocity", "spin"):
                a = np.full((len(self._ids), 3), np.nan)
                a[idx] = d[k]
                full[k] = a
            m = np.zeros(len(self._ids))
            m[idx] = d["mass"]
            full["mass"] = m
            full["lost"] = np.asarray(len(self._ids) - len(d["id"]))
            d = full
        return ParticleFrame(p, d)
