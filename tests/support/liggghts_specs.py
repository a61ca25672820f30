# SPDX-License-Identifier: GPL-3.0-or-later
"""Builders of the LIGGGHTS adapter's input (``gipsy_liggghts.spec``) for the tests.

Pieces: materials (:func:`steel`, :func:`glass`, :func:`grain`), domains (:func:`box`,
:func:`unit_cube`, :func:`grain_box`), particles (:func:`glass_sphere`, :func:`grain_pack`),
surfaces (:func:`rod_line` and :func:`rod`: a beam of spheres; :func:`plate_mesh` and
:func:`plate`: a shell of triangles) and contacts (:func:`penalty`). Whole specs, each with
defaults that any keyword of ``LiggghtsSpec`` overrides: :func:`sphere_spec` (one glass sphere in
a unit cube) and :func:`grains_spec` (the grain scene of the save/restore and MPI tests).

The values are the ones the tests wrote out before they shared these builders, and the tests'
tolerances were set for them: a changed default changes what several tests check.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gipsy_liggghts.spec import (
    BeamSurface,
    BoxRegion,
    Contact,
    ContactRule,
    Domain,
    LiggghtsSpec,
    Material,
    Pack,
    Particle,
    ShellSurface,
)

# ------------------------------------------------------------------------------------- materials


def steel(
    e: float = 1.0, mu: float = 0.0, young: float = 2e8, rolling_friction: float | None = None
) -> Material:
    """Steel's density and Poisson ratio (7800 kg/m^3, 0.3), a soft Young's modulus by default."""
    return Material(young, 0.3, 7800.0, e, mu, rolling_friction=rolling_friction)


def glass(e: float = 0.5, mu: float = 0.5, young: float = 1e7) -> Material:
    """Glass's density and Poisson ratio (2500 kg/m^3, 0.3), a soft Young's modulus by default."""
    return Material(young, 0.3, 2500.0, e, mu)


def grain(mu: float) -> Material:
    """The grains of :func:`grains_spec`: a softer glass (E 5 MPa, restitution 0.5), friction mu."""
    return glass(mu=mu, young=5e6)


# --------------------------------------------------------------------------------------- domains


def box(half: float = 0.05) -> Domain:
    """The cube [-half, half]^3."""
    return Domain((-half, -half, -half), (half, half, half))


def unit_cube() -> Domain:
    """The cube [0, 1]^3."""
    return Domain((0, 0, 0), (1, 1, 1))


def grain_box() -> Domain:
    """10 cm wide, 3 cm below z = 0 and 7 cm above it (grains falling onto surfaces near z = 0)."""
    return Domain((-0.05, -0.05, -0.03), (0.05, 0.05, 0.07))


# ------------------------------------------------------------------------------------- particles


def glass_sphere(position: tuple[float, float, float] = (0.5, 0.5, 0.5)) -> Particle:
    """A glass sphere of radius 1 cm at rest (by default at the centre of :func:`unit_cube`)."""
    return Particle("glass", 0.01, position)


def grain_pack(
    count: int,
    lo: tuple[float, float, float],
    hi: tuple[float, float, float],
    *,
    seed: int,
    velocity: tuple[float, float, float],
    radius: float = 0.003,
) -> Pack:
    """``count`` spheres of material 'grain' at lattice sites drawn at random (``seed``) in the box
    [lo, hi] (the tests' numbers were made with the lattice)."""
    return Pack(
        "grain", count, BoxRegion(lo, hi), radius=radius, seed=seed, velocity=velocity, arrangement="lattice"
    )


# -------------------------------------------------------------------------------------- surfaces


def rod_line(count: int, half: float, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    """(count, 3) centres evenly spaced on x in [-half, half], at (y, z)."""
    return np.column_stack([np.linspace(-half, half, count), np.full(count, y), np.full(count, z)])


def rod(centres: np.ndarray, material: str, radius: float = 0.002, name: str = "rod") -> BeamSurface:
    """A beam surface of spheres of ``radius`` at ``centres`` (e.g. from :func:`rod_line`)."""
    return BeamSurface(name, radius, len(centres), material, positions=centres)


def plate_mesh(n: int = 6, half: float = 0.04, z: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A square [-half, half]^2 at height z of n x n cells, each cut into two triangles.

    Returns the nodes ((n + 1)^2, 3) and the triangles (2 n^2, 3), all with normal +z.
    """
    xs = np.linspace(-half, half, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    idx = np.arange(X.size).reshape(n + 1, n + 1)
    tris = []
    for i in range(n):
        for j in range(n):
            tris += [
                [idx[i, j], idx[i + 1, j], idx[i + 1, j + 1]],
                [idx[i, j], idx[i + 1, j + 1], idx[i, j + 1]],
            ]
    return nodes, np.array(tris)


def plate(material: str, n: int = 6, half: float = 0.04, z: float = 0.0, name: str = "sheet") -> ShellSurface:
    """A shell surface on :func:`plate_mesh` (its ``nodes`` are read-only: copy them to move them)."""
    nodes, tris = plate_mesh(n, half, z)
    return ShellSurface(name, nodes, tris, material)


# -------------------------------------------------------------------------------------- contacts


def penalty(between: tuple[str, str], stiffness: float, **contact: float) -> ContactRule:
    """A penalty contact law of normal ``stiffness`` [N/m] between two names (``contact``: e.g.
    restitution, friction; see ``gipsy_liggghts.spec.Contact``)."""
    return ContactRule(between, Contact("penalty", stiffness=stiffness, **contact))


# ----------------------------------------------------------------------------------- whole specs


def sphere_spec(output_dir: str | Path, **overrides: object) -> LiggghtsSpec:
    """One :func:`glass_sphere` at the centre of the :func:`unit_cube`, DEM step 1e-5 s, Earth's
    gravity; each keyword replaces that argument of ``LiggghtsSpec`` (``materials`` is
    ``{'glass': glass()}``)."""
    args: dict[str, object] = dict(
        domain=unit_cube(),
        dt=1e-5,
        output_dir=output_dir,
        materials={"glass": glass()},
        particles=[glass_sphere()],
    )
    return LiggghtsSpec(**(args | overrides))


def grains_spec(output_dir: str | Path, friction: float = 0.3, **overrides: object) -> LiggghtsSpec:
    """The :func:`grain_box` with material 'grain' (``grain(friction)``), DEM step 2e-6 s, Earth's
    gravity and nothing in it: add ``packs``, ``walls``, ``beams``, ``shells``, ``contacts``; each
    keyword replaces that argument of ``LiggghtsSpec``."""
    args: dict[str, object] = dict(
        domain=grain_box(), dt=2e-6, output_dir=output_dir, materials={"grain": grain(friction)}
    )
    return LiggghtsSpec(**(args | overrides))
