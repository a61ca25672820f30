# SPDX-License-Identifier: GPL-3.0-or-later
"""The scene format: a YAML file in SI units, validated with pydantic before any engine starts.

The section and key names are fixed (see ``cases/rod_impact/case.yaml`` for a full example)::

    name, time: {dt, end}, output: {dir, every}
    dem: {engine: liggghts, domain, gravity, materials: {NAME: {...}}, particles: [...], walls: [...]}
    structures: [{name, kind: beam|shell, model, material, damping, integrator, supports, loads, ...}]
    contact: [{between: [MATERIAL, STRUCTURE|MATERIAL], model: hertz|penalty, stiffness, damping, friction}]
    coupling: {scheme: staggered, substeps, iterations, tolerance, relaxation}

Every model forbids unknown keys (with a did-you-mean) and every error is a
:class:`~gipsy_cosim.errors.ConfigError` that names the YAML path, the value given and what was
expected. Names (materials, structures) are restricted to ``[A-Za-z][A-Za-z0-9_]*`` so that no
user string can ever carry a LIGGGHTS command; engines receive numbers and enums only.

The package, one concept a module:

* :mod:`.types`: the annotated value types (names, lengths, durations, densities, vectors, boxes);
* :mod:`.schema`: the pydantic models of the sections;
* :mod:`.checks`: the checks across sections;
* :mod:`.document`: :class:`Scene`, the whole document, and its queries;
* :mod:`.errors`: pydantic's errors as one ConfigError with the YAML path;
* :mod:`.loading`: reading, ``--set`` overrides, parsing, writing back.
"""

from gipsy_cosim.scene.checks import check_dem, check_scene
from gipsy_cosim.scene.document import Scene
from gipsy_cosim.scene.errors import SceneError, convert, format_path, join_path
from gipsy_cosim.scene.loading import apply_overrides, load_scene, parse_scene, scene_to_yaml
from gipsy_cosim.scene.schema import (
    Beam,
    BoxRegion,
    CircleSection,
    Contact,
    Coupling,
    CylinderRegion,
    Dem,
    Dof,
    Drag,
    Elements,
    Integrator,
    LineGeometry,
    Load,
    Material,
    MeshWall,
    Multirate,
    Newton,
    Output,
    Pack,
    ParticleEntry,
    Place,
    PlaneWall,
    Ramp,
    Rayleigh,
    RectangleSection,
    Relaxation,
    Section,
    Shell,
    ShellGeometry,
    SingleParticle,
    SizeDistribution,
    Strict,
    Structure,
    StructureBase,
    StructureMaterial,
    Study,
    Support,
    Time,
    WallEntry,
)
from gipsy_cosim.scene.types import (
    MAX_NAME,
    NAME_PATTERN,
    Box,
    Density,
    Duration,
    Length,
    Modulus,
    Name,
    NonNegative,
    Positive,
    Real,
    Stiffness,
    Vec3,
)

__all__ = [
    # loading
    "Scene",
    "load_scene",
    "parse_scene",
    "apply_overrides",
    "scene_to_yaml",
    # errors and checks
    "format_path",
    "join_path",
    "convert",
    "SceneError",
    "check_scene",
    "check_dem",
    # types
    "MAX_NAME",
    "NAME_PATTERN",
    "Name",
    "Real",
    "Positive",
    "NonNegative",
    "Length",
    "Duration",
    "Density",
    "Modulus",
    "Stiffness",
    "Vec3",
    "Box",
    # sections
    "Strict",
    "Time",
    "Output",
    "Material",
    "SingleParticle",
    "SizeDistribution",
    "BoxRegion",
    "CylinderRegion",
    "Pack",
    "ParticleEntry",
    "PlaneWall",
    "MeshWall",
    "WallEntry",
    "Drag",
    "Dem",
    "StructureMaterial",
    "Rayleigh",
    "Integrator",
    "Newton",
    "Ramp",
    "Dof",
    "Place",
    "Support",
    "Load",
    "CircleSection",
    "RectangleSection",
    "Section",
    "LineGeometry",
    "Elements",
    "StructureBase",
    "Beam",
    "ShellGeometry",
    "Shell",
    "Structure",
    "Contact",
    "Relaxation",
    "Multirate",
    "Coupling",
    "Study",
]
