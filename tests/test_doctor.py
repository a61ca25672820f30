# SPDX-License-Identifier: GPL-3.0-or-later
"""``gipsy doctor`` and ``gipsy --version`` through the real CLI entry point."""
from __future__ import annotations

import pytest

from gipsy_cosim import __version__, cli, doctor

pytestmark = pytest.mark.engine


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"gipsy-cosim {__version__}"


def test_doctor_reports_the_stack(capsys):
    assert cli.main(["doctor"]) == 0
    out = capsys.readouterr().out
    for label in ("Python", "dolfinx", "PETSc", "mpi4py", "LIGGGHTS library", "LIGGGHTS version",
                  "MPI library"):
        assert any(line.startswith(label) for line in out.splitlines()), f"no {label!r} row in:\n{out}"
    assert "scalar type float64" in out
    assert "LIGGGHTS-PUBLIC 3.8" in out
    assert "Open MPI" in out


def test_doctor_refuses_two_mpi_libraries(monkeypatch, capsys):
    # Simulate LIGGGHTS bringing a second libmpi into the process: doctor must refuse and explain.
    real = doctor.mapped_libraries
    mpi = iter([{"/usr/lib/libmpi.so.40"}, {"/usr/lib/libmpi.so.40", "/opt/mpich/lib/libmpi.so.12"}])
    monkeypatch.setattr(doctor, "mapped_libraries",
                        lambda pattern: next(mpi) if "libmpi" in pattern else real(pattern))
    assert cli.main(["doctor"]) == doctor.EnvironmentProblem.exit_code
    err = capsys.readouterr().err
    assert "different MPI libraries" in err and "/opt/mpich/lib/libmpi.so.12" in err
