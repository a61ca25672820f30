# SPDX-License-Identifier: GPL-3.0-or-later
"""The LIGGGHTS adapter's rows of ``gipsy doctor``: the library, one MPI library, an instance, the helper.

The one inconsistency that silently breaks a co-simulation is two MPI libraries in one process
(LIGGGHTS linked against one, mpi4py/dolfinx against another): communicators passed between them
are meaningless. This loads LIGGGHTS the way a run does and checks which ``libmpi`` files the
process has mapped before and after.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gipsy_cosim import doctor
from gipsy_cosim.errors import GipsyError

__all__ = ["check_environment"]


def liggghts_version() -> tuple[str, str]:
    """Open one LIGGGHTS instance on MPI_COMM_SELF; return (its version, the helper path).

    This goes through the project's own binding, so it also builds (or finds cached) the C++ helper.
    """
    import tempfile

    from mpi4py import MPI

    from gipsy_liggghts.binding import Liggghts
    from gipsy_liggghts.helper import helper_path

    with tempfile.TemporaryDirectory() as tmp:
        lmp = Liggghts(Path(tmp), MPI.COMM_SELF)
        version = lmp.version()
        lmp.close()
    return version, str(helper_path())


def check_environment(rep: Any) -> None:
    """Add rows (``rep.add``) and problems (``rep.problems``) to a :class:`gipsy_cosim.doctor.Report`."""
    from gipsy_liggghts.binding import load_liggghts

    mpi_before = doctor.mapped_libraries(r"^libmpi\.so")
    try:
        load_liggghts()
    except GipsyError as exc:
        rep.problems.append(str(exc))
        return
    paths = sorted(doctor.mapped_libraries(r"^libliggghts\.so"))
    rep.add("LIGGGHTS library", ", ".join(paths))
    mpi_after = doctor.mapped_libraries(r"^libmpi\.so")
    rep.add("MPI library", ", ".join(sorted(mpi_after)))
    if len(mpi_after) != 1 or (mpi_before and mpi_after != mpi_before):
        rep.problems.append(
            "LIGGGHTS and mpi4py use different MPI libraries: mpi4py loaded "
            f"{sorted(mpi_before)}, LIGGGHTS added {sorted(mpi_after - mpi_before)}. Communicators "
            "cannot cross between them; rebuild LIGGGHTS or mpi4py against one MPI "
            "(the environment of docker/env.sh uses Debian's OpenMPI for both).")
        return
    try:
        version, helper = liggghts_version()
    except GipsyError as exc:
        rep.problems.append(f"LIGGGHTS loads, but an instance or the C++ helper does not: {exc}")
        return
    rep.add("LIGGGHTS version", version)
    rep.add("LIGGGHTS helper", helper)
