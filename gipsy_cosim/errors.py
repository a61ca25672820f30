"""The project's exception hierarchy.

Every error a user can cause is a :class:`GipsyError`. Messages say what was given and what was
expected ("given X, expected Y"), and name the YAML path when the error comes from a scene file.

The text of every error is made safe here, once, for a terminal: :func:`safe_text` escapes
control characters (newlines, ANSI escapes, bidirectional overrides) and cuts it to a bounded
length, so that a key or value taken from a scene can neither forge a second line (an "ok") nor
move or clear the terminal. :func:`quote` is how a message quotes one user string.
"""

from __future__ import annotations

import reprlib
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = [
    "MAX_MESSAGE",
    "MAX_QUOTE",
    "GipsyError",
    "ConfigError",
    "EngineError",
    "DivergenceError",
    "EnvironmentProblem",
    "OutputError",
    "at_path",
    "quote",
    "safe_text",
]

#: Longest error text printed (characters); a longer one keeps its start and end.
MAX_MESSAGE = 2000
#: Longest quoted user value in a message (characters).
MAX_QUOTE = 60

class _Repr(reprlib.Repr):
    def repr_int(self, x: int, level: int) -> str:
        if abs(x).bit_length() > 4 * MAX_QUOTE:  # repr() refuses ints of more than 4300 digits
            return f"<an integer of {abs(x).bit_length()} bits>"
        return super().repr_int(x, level)


_repr = _Repr()
_repr.maxlevel, _repr.maxlist, _repr.maxtuple, _repr.maxdict = 3, 6, 6, 6
_repr.maxstring = _repr.maxother = MAX_QUOTE


def _escape(ch: str) -> str:
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def safe_text(text: str, limit: int = MAX_MESSAGE) -> str:
    r"""``text`` as one printable line: every non-printable character escaped, cut to ``limit``.

    Newlines, tabs, ANSI escape sequences (ESC), other C0/C1 controls, DEL and Unicode format
    characters (bidirectional overrides, zero-width characters) become ``\xNN``/``\uNNNN``;
    a text longer than ``limit`` keeps its first and last parts around `` ... ``.
    """
    out = "".join(ch if ch.isprintable() else _escape(ch) for ch in str(text))
    if len(out) > limit:
        half = (limit - 5) // 2
        out = f"{out[:half]} ... {out[-half:]}"
    return out


def quote(value: Any, limit: int = MAX_QUOTE) -> str:
    """A user value quoted for a message: ``repr`` style (strings in quotes, escaped), bounded.

    Never builds the full ``repr`` of a large value (a list of a million items costs nothing).
    """
    if isinstance(value, str):
        text = repr(value[: limit + 1])
    else:
        text = _repr.repr(value)
    text = safe_text(text, 10 * limit)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class GipsyError(Exception):
    """Base class of all errors raised by gipsy-cosim on purpose.

    ``str(error)`` is its message made safe for a terminal (:func:`safe_text`).
    """

    exit_code = 1

    def __str__(self) -> str:
        return safe_text(super().__str__())


class ConfigError(GipsyError):
    """A scene or an argument is invalid. Raised before any engine command is sent."""

    exit_code = 2

    def __init__(self, message: str, path: str | None = None) -> None:
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)

    def __str__(self) -> str:
        # the path and the message are cut apart: a huge key in the path cannot hide the message
        text = safe_text(self.message, MAX_MESSAGE - 200)
        return f"{safe_text(self.path, 200)}: {text}" if self.path else text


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
