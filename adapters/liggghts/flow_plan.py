# SPDX-License-Identifier: GPL-3.0-or-later
"""From a scene's ``dem.inlets`` and ``dem.outlets`` to :class:`~.inlets.InletSpec`s and outlet specs.

Checked here, before any engine starts, each error under the inlet's YAML path: the insertion
volume lies in the domain and clear (by the largest radius) of every wall and structure surface
in its reference shape; the velocity carries the spheres out of it; the rate fits into it
without overlap (the limit is said as a volume fraction); no outlet overlaps it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gipsy_cosim.errors import ConfigError
from gipsy_cosim.geometry import sphere_mass
from gipsy_cosim.scene.flows import axis_of
from gipsy_liggghts import spec as ls
from gipsy_liggghts.inlets import InletSpec, OutletSpec, inlet_cell

__all__ = ["plan_flows"]


def _volume(inlet: Any, s: float, where: str) -> tuple[ls.BoxRegion | ls.CylinderRegion, float]:
    """The insertion volume and the period P [s] of an inlet (see :mod:`~.inlets`)."""
    reg = inlet.region
    v = np.asarray(inlet.velocity, dtype=float)
    if reg.box is not None:
        lo, hi = np.asarray(reg.box[0]), np.asarray(reg.box[1])
        moving = np.abs(v) > 0
        if not moving.any():
            raise ConfigError(
                "given velocity [0, 0, 0] for a box inlet, expected a velocity that carries the spheres "
                "out of the box before the next batch",
                f"{where}.velocity",
            )
        period = float(np.min((hi - lo)[moving] / np.abs(v[moving])))
        return ls.BoxRegion(tuple(lo), tuple(hi)), period
    face = reg.disc if reg.disc is not None else reg.rectangle
    a, sign = axis_of(face.normal)
    vn = sign * v[a]
    if vn <= 0:
        raise ConfigError(
            f"given velocity {v.tolist()} with normal {list(face.normal)}, expected a velocity with a "
            "positive component along the normal (the spheres enter on the normal's side)",
            f"{where}.velocity",
        )
    h = s * (1.0 + 1e-9)  # one layer of cells
    c = np.asarray(face.center, dtype=float)
    lo_a, hi_a = (c[a], c[a] + h) if sign > 0 else (c[a] - h, c[a])
    if reg.disc is not None:
        return ls.CylinderRegion(ls.Axis(a), tuple(c), face.radius, lo_a, hi_a), h / vn
    lo, hi = c.copy(), c.copy()
    others = [k for k in range(3) if k != a]
    for k, size in zip(others, face.size, strict=True):
        lo[k], hi[k] = c[k] - size / 2, c[k] + size / 2
    lo[a], hi[a] = lo_a, hi_a
    return ls.BoxRegion(tuple(lo), tuple(hi)), h / vn


def _region_volume(region: ls.BoxRegion | ls.CylinderRegion) -> float:
    lo, hi = region.bounds()
    if isinstance(region, ls.BoxRegion):
        return float(np.prod(hi - lo))
    return math.pi * region.radius**2 * (region.hi - region.lo)


def _boxes_meet(lo: np.ndarray, hi: np.ndarray, blo: np.ndarray, bhi: np.ndarray) -> np.ndarray:
    """Which of the boxes [blo, bhi] (n, 3) meet [lo, hi]."""
    return np.all((blo <= hi) & (bhi >= lo), axis=-1)


def _clear(scene: Any, surfaces: dict, walls: list, base_dir: Any, lo: np.ndarray, hi: np.ndarray,
           r: float, where: str) -> None:
    """Refuse an insertion volume [lo, hi] that a wall or a structure surface comes within ``r`` of."""
    from gipsy_liggghts.stl import read_stl

    d = scene.dem
    for j, w in enumerate(d.walls):
        if getattr(w, "mesh", None) is not None:
            tris = read_stl(base_dir / w.mesh, f"dem.walls[{j}].mesh") * w.scale
            hit = _boxes_meet(lo - r, hi + r, tris.min(axis=1), tris.max(axis=1))
            if hit.any():
                raise ConfigError(
                    f"given an insertion volume {lo.tolist()}..{hi.tolist()} that mesh wall dem.walls[{j}] "
                    f"comes within the largest radius {r:g} m of, expected it clear of walls",
                    f"{where}.region",
                )
            continue
        a, sign = axis_of(w.normal)
        dist = sign * (np.array([lo[a], hi[a]]) - w.point[a])
        if dist.min() < r:
            raise ConfigError(
                f"given an insertion volume {lo.tolist()}..{hi.tolist()} that reaches to {dist.min():.6g} m "
                f"of the particle side of plane dem.walls[{j}], expected at least the largest radius {r:g} m",
                f"{where}.region",
            )
    for name, cs in surfaces.items():
        pts = np.asarray(cs.points, dtype=float)
        if cs.triangles is None:
            rr = r + cs.radius
            hit = _boxes_meet(lo - rr, hi + rr, pts, pts)
        else:
            tris = pts[np.asarray(cs.triangles)]
            hit = _boxes_meet(lo - r, hi + r, tris.min(axis=1), tris.max(axis=1))
        if hit.any():
            raise ConfigError(
                f"given an insertion volume {lo.tolist()}..{hi.tolist()} that structure {name!r} reaches "
                f"into (within the largest radius {r:g} m), expected it clear of every structure",
                f"{where}.region",
            )


def plan_flows(
    scene: Any, surfaces: dict, base_dir: Any
) -> tuple[tuple[InletSpec, ...], tuple[OutletSpec, ...]]:
    """The validated inlets and outlets of ``scene.dem``."""
    d = scene.dem
    outlets = tuple(OutletSpec(tuple(o.box[0]), tuple(o.box[1])) for o in d.outlets)
    dom_lo, dom_hi = np.asarray(d.domain[0]), np.asarray(d.domain[1])
    inlets = []
    for i, inlet in enumerate(d.inlets):
        where = f"dem.inlets[{i}]"
        if inlet.radius is not None:
            radii, fractions = (inlet.radius,), (1.0,)
        else:
            dist = inlet.distribution
            radii = tuple(np.linspace(dist.min, dist.max, 5)) if dist.max > dist.min else (dist.min,)
            fractions = tuple([1.0 / len(radii)] * len(radii))
        r_max = max(radii)
        s = inlet_cell(r_max)
        region, period = _volume(inlet, s, where)
        lo, hi = region.bounds()
        if np.any(lo < dom_lo + r_max) or np.any(hi > dom_hi - r_max):
            raise ConfigError(
                f"given an insertion volume {lo.tolist()}..{hi.tolist()}, expected it inside dem.domain "
                f"{dom_lo.tolist()}..{dom_hi.tolist()} by the largest radius {r_max:g} m",
                f"{where}.region",
            )
        _clear(scene, surfaces, d.walls, base_dir, lo, hi, r_max, where)
        for j, o in enumerate(outlets):
            if _boxes_meet(lo, hi, np.asarray(o.lo), np.asarray(o.hi)):
                raise ConfigError(
                    f"given an insertion volume {lo.tolist()}..{hi.tolist()} that meets dem.outlets[{j}], "
                    "expected them apart (the outlet would remove the spheres at once)",
                    f"{where}.region",
                )
        density = d.materials[inlet.material].density
        stop = inlet.stop if inlet.stop is not None else scene.time.end
        spec = InletSpec(
            inlet.material, region, radii, fractions, density, inlet.velocity, inlet.start, stop,
            period, inlet.seed, rate=inlet.rate, mass_rate=inlet.mass_rate, where=where,
        )
        cells = len(spec.sites)
        if cells == 0:
            raise ConfigError(
                f"given an insertion volume {lo.tolist()}..{hi.tolist()}, expected room for one lattice "
                f"cell of {s:.4g} m (2 r_max (1 + {0.05}) + r_max / 2 for r_max = {r_max:g} m)",
                f"{where}.region",
            )
        rate = inlet.rate if inlet.rate is not None else inlet.mass_rate / spec.mean_mass
        # a batch covers at most P + one coupling step; it must fit into the cells
        per_batch = rate * (period + scene.time.dt) + 1
        if per_batch > cells:
            v_mean = float(np.dot(fractions, sphere_mass(1.0, np.asarray(radii))))  # mean volume
            vol = _region_volume(region)
            phi = rate * v_mean * period / vol
            phi_max = (cells - 1) * v_mean / vol * period / (period + scene.time.dt)
            key = "rate" if inlet.rate is not None else "mass_rate"
            given = inlet.rate if inlet.rate is not None else inlet.mass_rate
            unit = "particles/s" if inlet.rate is not None else "kg/s"
            limit = rate * phi_max / phi * (1.0 if inlet.rate is not None else spec.mean_mass)
            raise ConfigError(
                f"given {given:g} {unit} at speed {float(np.linalg.norm(inlet.velocity)):g} m/s, expected at "
                f"most {limit:.4g} {unit}: the volume fraction per insertion interval (rate x sphere volume "
                f"x period {period:.4g} s / insertion volume {vol:.4g} m^3) is {phi:.4g}, above the "
                f"{phi_max:.4g} that {cells} lattice cells of {s:.4g} m hold without overlap (raise the "
                "speed, enlarge the region, or lower the rate)",
                f"{where}.{key}",
            )
        inlets.append(spec)
    return tuple(inlets), outlets
