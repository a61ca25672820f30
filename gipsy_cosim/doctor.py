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

from gipsy_cosim._version import __version__
from gipsy_cosim.errors import EnvironmentProblem

__all__ = ["Report", "collect", "main", "mapped_libraries"]



@dataclass
class Report:
    """What doctor found: ``items`` are (label, value) rows; ``problems`` make it fail."""

    items: list[tuple[str, str]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    def add(self, label: str, value: str) -> None:
        """Append one row."""
        self.items.append((label, value))


def mapped_libraries(pattern: str) -> set[str]:
    """Real paths of the shared objects matching ``pattern`` mapped into this process."""
    found: set[str] = set()
    with open("/proc/self/maps") as maps:
        for line in maps:
            parts = line.split()
            if len(parts) >= 6 and re.search(pattern, os.path.basename(parts[5])):
                found.add(os.path.realpath(parts[5]))
    return found


def collect() -> Report:
    """Load the engines and gather versions; record problems instead of raising.

    The engine rows come from each installed engine and structure kind (:mod:`gipsy_cosim.registry`),
    through their ``check_environment(report)``; the MPI rows from this process.
    """
    from gipsy_cosim import registry

    rep = Report()
    rep.add("gipsy-cosim", __version__)
    rep.add("Python", f"{platform.python_version()} ({sys.executable})")
    try:
        import mpi4py
        from mpi4py import MPI

        vendor, vver = MPI.get_vendor()
        rep.add("mpi4py", f"{mpi4py.__version__}, MPI vendor {vendor} {'.'.join(map(str, vver))}, "
                f"{MPI.Get_library_version().replace(chr(0), '').splitlines()[0].strip()}")
    except ImportError as exc:
        rep.problems.append(f"mpi4py does not import: {exc}")
        return rep
    packages: set[str] = set()  # one report per engine package (beam and shell share gipsy_dolfinx)
    for group in (registry.STRUCTURES, registry.ENGINES):
        for name in registry.names(group):
            try:
                kind = registry.lookup(group, name, group)
            except Exception as exc:  # noqa: BLE001 - a broken plugin is a finding, not a crash
                rep.problems.append(f"{group} {name!r} does not load: {exc}")
                continue
            package = type(kind).__module__.partition(".")[0]
            if package not in packages:
                packages.add(package)
                kind.check_environment(rep)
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
