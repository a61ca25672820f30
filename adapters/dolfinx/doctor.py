# SPDX-License-Identifier: GPL-3.0-or-later
"""The dolfinx adapter's rows of ``gipsy doctor``: dolfinx and PETSc, and a real float64 PETSc."""

from __future__ import annotations

from typing import Any

__all__ = ["check_environment"]


def check_environment(rep: Any) -> None:
    """Add rows (``rep.add``) and problems (``rep.problems``) to a :class:`gipsy_cosim.doctor.Report`."""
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
