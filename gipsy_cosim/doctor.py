# SPDX-License-Identifier: GPL-3.0-or-later
"""``gipsy doctor``: report the engine stack and refuse an inconsistent one.

The one inconsistency that silently breaks a co-simulation is two MPI libraries in one process
(LIGGGHTS linked against one, mpi4py/dolfinx against another): communicators passed between them
are meaningless. Doctor loads both engines the way a run does and checks which ``libmpi`` files
the process has mapped.
"""
from __future__ import annotations

import os
import platform
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from gipsy_cosim import __version__
from gipsy_cosim.errors import EnvironmentProblem, GipsyError

__all__ = ["Report", "collect", "main"]



@dataclass
class Report:
    """What doctor found: ``items`` are (label, value) rows; ``problems`` make it fail."""

    items: list[tuple[str, str]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    def add(self, label: str, value: str) -> None:
        """Append one row."""
        self.items.append((label, value))


def _mapped_libraries(pattern: str) -> set[str]:
    """Real paths of the shared objects matching ``pattern`` mapped into this process."""
    found: set[str] = set()
    with open("/proc/self/maps") as maps:
        for line in maps:
            parts = line.split()
            if len(parts) >= 6 and re.search(pattern, os.path.basename(parts[5])):
                found.add(os.path.realpath(parts[5]))
    return found


def _liggghts_version() -> tuple[str, str]:
    """Open one LIGGGHTS instance on MPI_COMM_SELF; return (version from its banner, helper path).

    This goes through the project's own binding, so it also builds (or finds cached) the C++ helper.
    """
    import tempfile

    from mpi4py import MPI

    from gipsy_cosim.adapters.liggghts.binding import Liggghts
    from gipsy_cosim.adapters.liggghts.helper import helper_path

    with tempfile.TemporaryDirectory() as tmp:
        lmp = Liggghts(Path(tmp), MPI.COMM_SELF)
        lmp.close()
        banner = (Path(tmp) / "log.liggghts").read_text().splitlines()[:1]
    match = re.search(r"Version\s+([^,)]+)", banner[0] if banner else "")
    return (match.group(1).strip() if match else "unknown"), str(helper_path())


def collect() -> Report:
    """Load the engines and gather versions; record problems instead of raising."""
    rep = Report()
    rep.add("gipsy-cosim", __version__)
    rep.add("Python", f"{platform.python_version()} ({sys.executable})")
    try:
        import dolfinx

        rep.add("dolfinx", f"{dolfinx.__version__} (git {dolfinx.git_commit_hash[:12]})")
    except ImportError as exc:
        rep.problems.append(f"dolfinx does not import: {exc}")
    try:
        import numpy as np
        from petsc4py import PETSc

        ver = ".".join(str(v) for v in PETSc.Sys.getVersion())
        scalar = np.dtype(PETSc.ScalarType).name
        rep.add("PETSc", f"{ver}, scalar type {scalar}")
        if scalar not in ("float64",):
            rep.problems.append(f"PETSc scalar type is {scalar}; gipsy-cosim needs real float64 PETSc")
    except ImportError as exc:
        rep.problems.append(f"petsc4py does not import: {exc}")
    try:
        import mpi4py
        from mpi4py import MPI

        vendor, vver = MPI.get_vendor()
        rep.add("mpi4py", f"{mpi4py.__version__}, MPI vendor {vendor} {'.'.join(map(str, vver))}, "
                f"{MPI.Get_library_version().replace(chr(0), '').splitlines()[0].strip()}")
    except ImportError as exc:
        rep.problems.append(f"mpi4py does not import: {exc}")
        return rep
    from gipsy_cosim.adapters.liggghts.binding import load_liggghts

    mpi_before = _mapped_libraries(r"^libmpi\.so")
    try:
        load_liggghts()
    except GipsyError as exc:
        rep.problems.append(str(exc))
        return rep
    paths = sorted(_mapped_libraries(r"^libliggghts\.so"))
    rep.add("LIGGGHTS library", ", ".join(paths))
    mpi_after = _mapped_libraries(r"^libmpi\.so")
    rep.add("MPI library", ", ".join(sorted(mpi_after)))
    if len(mpi_after) != 1 or (mpi_before and mpi_after != mpi_before):
        rep.problems.append(
            "LIGGGHTS and mpi4py use different MPI libraries: mpi4py loaded "
            f"{sorted(mpi_before)}, LIGGGHTS added {sorted(mpi_after - mpi_before)}. Communicators "
            "cannot cross between them; rebuild LIGGGHTS or mpi4py against one MPI "
            "(the environment of docker/env.sh uses Debian's OpenMPI for both).")
        return rep
    try:
        version, helper = _liggghts_version()
    except GipsyError as exc:
        rep.problems.append(f"LIGGGHTS loads, but an instance or the C++ helper does not: {exc}")
        return rep
    rep.add("LIGGGHTS version", version)
    rep.add("LIGGGHTS helper", helper)
    return rep


def main() -> int:
    """Print the report; raise :class:`EnvironmentProblem` if anything is inconsistent."""
    rep = collect()
    width = max(len(k) for k, _ in rep.items) if rep.items else 0
    for label, value in rep.items:
        print(f"{label:<{width}}  {value}")
    if rep.problems:
        raise EnvironmentProblem("gipsy doctor found problems:\n  - " + "\n  - ".join(rep.problems))
    print("ok: both engines load in this process with one MPI library")
    return 0
