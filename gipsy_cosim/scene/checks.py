# SPDX-License-Identifier: GPL-3.0-or-later
"""The checks that span sections of a scene, run when it is parsed (so ``gipsy validate`` has them).

Each raises :class:`~.errors.SceneError` with the YAML path of the offending key. What depends on
an engine's own limits (LIGGGHTS' time-step limits and contact styles, meshes and their groups)
is checked by the adapters when the scene is planned (:mod:`gipsy_cosim.assembly`).
"""

from __future__ import annotations

import difflib
import itertools
from typing import Any

import numpy as np

from gipsy_cosim.geometry import segment_distance
from gipsy_cosim.scene.belts import check_belts
from gipsy_cosim.scene.cohesion import check_cohesion
from gipsy_cosim.scene.errors import SceneError
from gipsy_cosim.scene.schema import Beam, BoxRegion, Dem, PlaneWall, SingleParticle
from gipsy_cosim.scene.structure_pairs import check_structure_pair
from gipsy_cosim.scene.types import Box, Vec3

__all__ = ["MAX_STEPS", "MAX_FRAMES", "MAX_CONTACT_SPHERES", "check_scene", "check_dem"]

#: Most coupling steps of a scene (time.end / time.dt).
MAX_STEPS = 10**9
#: Most output frames of a scene (results.h5 holds them all).
MAX_FRAMES = 10**6
#: Most contact spheres on one beam's axis.
MAX_CONTACT_SPHERES = 10**6


def _inside(p: Vec3, r: float, box: Box) -> bool:
    lo, hi = box
    return all(lo[i] + r <= p[i] <= hi[i] - r for i in range(3))


def _hint(v: str, options: set[str]) -> str:
    close = difflib.get_close_matches(v, sorted(options), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def check_scene(s: Any) -> None:
    """Checks that span the sections of the :class:`~.document.Scene` ``s``."""
    names = [st.name for st in s.structures]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise SceneError(f"structures[{i}].name", f"given {n!r} twice, expected unique names")
    if s.dem is None and not s.structures:
        raise SceneError("", "given neither dem nor structures, expected at least one of them")
    method = s.coupling.relaxation.method
    if s.coupling.iterations == 1 and method in ("aitken", "iqn-ils"):
        raise SceneError(
            "coupling.relaxation.method",
            f"given {method!r} with iterations: 1, expected iterations > 1 (it needs two iterates) "
            "or 'constant' (explicit relaxation of the lagged load)",
        )
    if s.coupling.relaxation.predictor != "none" and s.coupling.iterations == 1:
        raise SceneError(
            "coupling.relaxation.predictor",
            "given a predictor with iterations: 1, expected iterations > 1 (it predicts the first iterate)",
        )
    steps = s.time.end / s.time.dt
    if steps > MAX_STEPS:
        raise SceneError(
            "time.end",
            f"given end = {s.time.end:g} s with dt = {s.time.dt:g} s, {steps:.3g} steps, expected at most "
            f"{MAX_STEPS:.0e} steps",
        )
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise SceneError(
            "time.end", f"given end = {s.time.end:g} s, expected a multiple of dt = {s.time.dt:g} s"
        )
    if s.output.every is not None:
        k = s.output.every / s.time.dt
        if k < 1 - 1e-9 or abs(k - round(k)) > 1e-6 * max(1.0, k):
            raise SceneError(
                "output.every",
                f"given {s.output.every:g} s, expected a positive multiple of dt = {s.time.dt:g} s",
            )
    frames = s.n_steps // s.output_every + 1
    if frames > MAX_FRAMES:
        raise SceneError(
            "output.every",
            f"given {s.output.every:g} s for time.end = {s.time.end:g} s, {frames} frames, expected at most "
            f"{MAX_FRAMES} frames (results.h5 holds them all)",
        )
    materials = set(s.dem.materials) if s.dem else set()
    overlap = materials & set(names)
    if overlap:
        n = sorted(overlap)[0]
        raise SceneError(
            "structures", f"given the name {n!r} for a material and a structure, expected distinct"
        )
    if s.dem is not None:
        check_dem(s.dem)
        _check_walls(s.dem, s.time.end)
        _check_structures_in_domain(s)
        _check_beam_starts(s)
        _check_sphere_chains(s)
    _check_contacts(s, materials, set(names))
    check_cohesion(s)
    check_belts(s)
    if s.coupling.dem_loads == "end_of_step" and s.coupling.substeps != 1:
        raise SceneError(
            "coupling.dem_loads",
            f"given end_of_step with {s.coupling.substeps} sub-steps, expected impulse (end_of_step is exact "
            "only with one DEM step per coupling step)",
        )
    if s.dem is None and s.coupling.substeps != 1:
        raise SceneError("coupling.substeps", f"given {s.coupling.substeps} without dem, expected 1")


def _check_structures_in_domain(s: Any) -> None:
    """Beam axes (with their contact radius) and rectangle shells start inside ``dem.domain``."""
    for i, st in enumerate(s.structures):
        if isinstance(st, Beam):
            for p in st.geometry.points():
                if not _inside(p, st.contact_radius, s.dem.domain):
                    raise SceneError(
                        f"structures[{i}].geometry",
                        f"given axis point {list(p)} with contact radius {st.contact_radius:g}, "
                        f"expected it inside dem.domain {[list(c) for c in s.dem.domain]}",
                    )
        elif st.geometry is not None and st.geometry.kind == "rectangle":
            g = st.geometry
            for a in (0.0, 1.0):
                for b in (0.0, 1.0):
                    p = tuple(g.origin[k] + a * g.u[k] + b * g.v[k] for k in range(3))
                    if not _inside(p, 0.0, s.dem.domain):
                        raise SceneError(
                            f"structures[{i}].geometry",
                            f"given corner {list(p)}, expected it inside dem.domain",
                        )


def _check_sphere_chains(s: Any) -> None:
    """No particle of the scene fits through a gap of a beam's chain of contact spheres."""
    entries = (*s.dem.particles, *s.dem.inlets)
    radii = [p.radius if p.radius is not None else p.distribution.min for p in entries]
    if not radii:
        return
    r = min(radii)
    for i, st in enumerate(s.structures):
        if not isinstance(st, Beam):
            continue
        R = st.contact_radius
        want = st.contact.spacing if st.contact.spacing is not None else R
        if st.length / want > MAX_CONTACT_SPHERES:
            key = "contact.spacing" if st.contact.spacing is not None else "section"
            raise SceneError(
                f"structures[{i}].{key}",
                f"given a contact sphere spacing of {want:g} m on an axis of {st.length:g} m, "
                f"{st.length / want:.3g} spheres, expected at most {MAX_CONTACT_SPHERES:.0e}",
            )
        _, d = st.contact.chain(st.length, R, st.n_nodes)
        if d >= 2.0 * (R + r):
            raise SceneError(
                f"structures[{i}].contact.spacing",
                f"given spheres {d:.4g} m apart on structure {st.name!r} (contact radius {R:g} m), expected "
                f"less than 2 (R + r) = {2.0 * (R + r):.4g} m: a particle of radius {r:g} m would pass "
                "between them (the default spacing, R, closes the chain)",
            )


def _check_beam_starts(s: Any) -> None:
    """No single particle starts inside a beam's contact surface (shells: :mod:`gipsy_cosim.starts`)."""
    singles = [(j, p) for j, p in enumerate(s.dem.particles) if isinstance(p, SingleParticle)]
    if not singles:
        return
    x = np.array([p.position for _, p in singles], dtype=float)
    r = np.array([p.radius for _, p in singles], dtype=float)
    for st in s.structures:
        if not isinstance(st, Beam):
            continue
        pts = np.array(st.geometry.points(), dtype=float)
        # in chunks of points, so that (points x segments) stays small for big scenes
        step = max(1, 2**20 // max(len(pts) - 1, 1))
        for c in range(0, len(x), step):
            xc = x[c : c + step]
            d = segment_distance(xc[:, None, :], pts[None, :-1], pts[None, 1:]).min(axis=1)
            bad = np.flatnonzero(d < r[c : c + step] + st.contact_radius)
            if bad.size:
                (j, p), dj = singles[c + int(bad[0])], float(d[bad[0]])
                raise SceneError(
                    f"dem.particles[{j}].position",
                    f"given {list(p.position)}, {dj:.4g} m from the axis of structure {st.name!r}; "
                    f"expected a start outside its contact surface (distance >= "
                    f"{p.radius + st.contact_radius:g} m)",
                )


def _check_contacts(s: Any, materials: set[str], names: set[str]) -> None:
    """Each contact names known things, applies to particles, is given once; each pair has one."""
    d = s.dem
    particle_mats = {p.material for p in (*d.particles, *d.inlets)} if d is not None else set()
    wall_mats = {w.material or next(iter(d.materials)) for w in d.walls} if d is not None else set()
    for i, c in enumerate(s.contact):
        a, b = c.between
        for j, e in enumerate(s.contact[:i]):
            if set(e.between) == {a, b}:
                raise SceneError(f"contact[{i}].between", f"given {[a, b]} again (also contact[{j}])")
        if a in names and b in names:  # between structures (gipsy_cosim.structure_contact)
            check_structure_pair(s, i, c)
            continue
        if c.exclude is not None:
            raise SceneError(
                f"contact[{i}].exclude",
                f"given exclude {c.exclude:g} m between {[a, b]}, expected exclude only for a beam's "
                "contact with itself",
            )
        if a not in materials:
            hint = _hint(a, materials)
            raise SceneError(
                f"contact[{i}].between[0]",
                f"given {a!r}, expected a dem material{hint} (known: {sorted(materials) or 'none'})",
            )
        if b not in materials and b not in names:
            hint = _hint(b, materials | names)
            raise SceneError(
                f"contact[{i}].between[1]",
                f"given {b!r}, expected a structure or material{hint} "
                f"(known: {sorted(materials | names) or 'none'})",
            )
        # A contact acts between particles and something: particles of a material, the walls of a
        # material, or a structure.
        if a not in particle_mats and b not in particle_mats:
            raise SceneError(
                f"contact[{i}].between",
                f"given {[a, b]}, expected one side a material of dem.particles ({sorted(particle_mats)})",
            )
        for k, m in enumerate((a, b)):
            if m in materials and m not in particle_mats and m not in wall_mats:
                raise SceneError(
                    f"contact[{i}].between[{k}]",
                    f"given {m!r}, a material no particle and no wall uses, expected a material of "
                    "dem.particles or dem.walls, or a structure",
                )
    if d is not None and (d.particles or d.inlets):
        for st in s.structures:
            for m in sorted(particle_mats):
                if s.contact_for(m, st.name) is None:
                    raise SceneError(
                        "contact",
                        f"given no contact between material {m!r} and structure {st.name!r}, "
                        f"expected an entry 'between: [{m}, {st.name}]'",
                    )


def _check_walls(d: Dem, end: float) -> None:
    """A plane wall cuts ``dem.domain`` at the start and still meets it at ``end`` if it moves."""
    corners = np.array(list(itertools.product(*zip(*d.domain, strict=True))), dtype=float)
    for i, w in enumerate(d.walls):
        if not isinstance(w, PlaneWall):
            continue
        n = np.array(w.normal)
        side = (corners - np.array(w.point)) @ n
        if not side.min() < 0.0 < side.max():
            raise SceneError(
                f"dem.walls[{i}].point",
                f"given {list(w.point)} with normal {list(w.normal)}, expected a plane through the inside "
                f"of dem.domain {[list(c) for c in d.domain]}",
            )
        if any(w.velocity):
            q = np.array(w.point) + np.array(w.velocity) * end
            side = (corners - q) @ n
            if not side.min() <= 0.0 <= side.max():
                raise SceneError(
                    f"dem.walls[{i}].velocity",
                    f"given {list(w.velocity)} m/s: at time.end = {end:g} s the plane would pass through "
                    f"{q.tolist()}, outside dem.domain; expected a wall that stays in the domain",
                )
        if w.wiggle is not None:  # its extremes, point +- amplitude (along the normal)
            for sign in (1.0, -1.0):
                q = np.array(w.point) + sign * np.array(w.wiggle.amplitude)
                side = (corners - q) @ n
                if not side.min() < 0.0 < side.max():
                    raise SceneError(
                        f"dem.walls[{i}].wiggle.amplitude",
                        f"given {list(w.wiggle.amplitude)} m: the plane would reach {q.tolist()}, outside "
                        "dem.domain; expected a wall that stays in the domain",
                    )


def check_dem(d: Dem) -> None:
    """Particles: known materials, inside ``domain``, single particles not overlapping; wall materials."""
    if not d.particles and not d.inlets:
        raise SceneError(
            "dem.particles",
            "given no particles and no inlets, expected at least one entry (a scene without particles "
            "has no dem section)",
        )
    # the single particles inside the domain: all at once (a scene may hold 10^5 to 10^6 of them)
    singles = [(i, p) for i, p in enumerate(d.particles) if isinstance(p, SingleParticle)]
    outside = -1
    if singles:
        x = np.array([p.position for _, p in singles], dtype=float)
        r = np.array([p.radius for _, p in singles], dtype=float)[:, None]
        lo, hi = np.array(d.domain[0], dtype=float), np.array(d.domain[1], dtype=float)
        bad = np.flatnonzero(~np.all((lo + r <= x) & (x <= hi - r), axis=1))
        outside = singles[int(bad[0])][0] if bad.size else -1
    for i, p in enumerate(d.particles):
        if p.material not in d.materials:
            raise SceneError(
                f"dem.particles[{i}].material",
                f"given {p.material!r}, expected one of dem.materials{_hint(p.material, set(d.materials))} "
                f"(known: {sorted(d.materials) or 'none'})",
            )
        if isinstance(p, SingleParticle):
            if i == outside:
                raise SceneError(
                    f"dem.particles[{i}].position",
                    f"given {list(p.position)} with radius {p.radius:g}, expected the particle "
                    f"inside dem.domain {[list(c) for c in d.domain]}",
                )
        else:
            reg = p.region
            if isinstance(reg, BoxRegion):
                lo, hi = reg.box
                ok = _inside(lo, 0.0, d.domain) and _inside(hi, 0.0, d.domain)
            else:
                ax = "xyz".index(reg.axis)
                ok = all(
                    d.domain[0][k] <= reg.center[k] - (reg.length / 2 if k == ax else reg.radius)
                    and reg.center[k] + (reg.length / 2 if k == ax else reg.radius) <= d.domain[1][k]
                    for k in range(3)
                )
            if not ok:
                raise SceneError(
                    f"dem.particles[{i}].region", "given a region, expected it inside dem.domain"
                )
    _check_overlaps(d)
    for i, w in enumerate(d.walls):
        if w.material is not None and w.material not in d.materials:
            raise SceneError(
                f"dem.walls[{i}].material", f"given {w.material!r}, expected one of dem.materials"
            )


def _check_overlaps(d: Dem) -> None:
    """No two single particles overlap: a k-d tree of the centres, O(n log n).

    Each pair closer than twice the largest radius is a candidate; the first overlapping pair
    in entry order is reported (the later entry, as the one to move).
    """
    singles = [(i, p) for i, p in enumerate(d.particles) if isinstance(p, SingleParticle)]
    if len(singles) < 2:
        return
    from scipy.spatial import cKDTree

    x = np.array([p.position for _, p in singles], dtype=float)
    r = np.array([p.radius for _, p in singles], dtype=float)
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    if not len(pairs):
        return
    a, b = pairs[:, 0], pairs[:, 1]
    gap = np.linalg.norm(x[a] - x[b], axis=1) - (r[a] + r[b])
    hit = gap < 0.0
    if not hit.any():
        return
    lo, hi = np.minimum(a, b)[hit], np.maximum(a, b)[hit]
    k = int(np.lexsort((lo, hi))[0])  # the pair whose later entry comes first, as a loop would find it
    (i, p), (j, q) = singles[int(hi[k])], singles[int(lo[k])]
    raise SceneError(
        f"dem.particles[{i}].position",
        f"given {list(p.position)}, overlapping dem.particles[{j}]; expected a centre distance "
        f">= {p.radius + q.radius:g} m",
    )
