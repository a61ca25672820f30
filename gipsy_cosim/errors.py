"""The project's exception hierarchy.

Every error a user can cause is a :class:`GipsyError`. Messages say what was given and what was
expected ("given X, expected Y"), and name the YAML path when the error comes from a scene file.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = [
    "GipsyError",
    "ConfigError",
    "EngineError",
    "DivergenceError",
    "EnvironmentProblem",
    "OutputError",
    "at_path",
]


class GipsyError(Exception):
    """Base class of all errors raised by gipsy-cosim on purpose."""

    exit_code = 1


class ConfigError(GipsyError):
    """A scene or an argument is invalid. Raised before any engine command is sent."""

    exit_code = 2

    def __init__(self, message: str, path: str | None = None) -> None:
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)


@contextmanager
def at_path(prefix: str) -> Iterator[None]:
    """Re-raise a :class:`ConfigError` from inside (an adapter's spec, a mesh reader) under a YAML path.

    An error without a path gets ``prefix``; one with a relative path gets ``prefix.path``; one
    whose path already starts with ``prefix`` (or names another top-level section) is kept.
    """
    try:
        yield
    except ConfigError as exc:
        path = exc.path
        top = ("scene", "time", "output", "dem", "structures", "contact", "coupling", "study", "--")
        if not path:
            path = prefix
        elif not path.startswith(top):
            path = f"{prefix}.{path}"
        if path == exc.path:
            raise
        raise ConfigError(exc.message, path) from None


class EngineError(GipsyError):
    """An engine (LIGGGHTS, dolfinx/PETSc) failed; the message carries the engine's own text."""

    exit_code = 3


class DivergenceError(GipsyError):
    """A solve did not converge, or a run blew up. The last converged state is kept.

    Attributes:
        step: the time step (or load step) that failed.
        history: the per-iteration norms that led to the failure.
    """

    exit_code = 4

    def __init__(self, message: str, step: int | None = None, history: list | None = None) -> None:
        self.step = step
        self.history = list(history or [])
        super().__init__(message)


class EnvironmentProblem(GipsyError):
    """The installation is inconsistent (e.g. LIGGGHTS and mpi4py use different MPI libraries)."""

    exit_code = 5


class OutputError(GipsyError):
    """The run cannot write its output (the disk is full, the folder went away); it stops there.

    ``results.h5`` keeps every frame written before (it is flushed at every frame and closed).
    """

    exit_code = 6
