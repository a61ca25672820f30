# SPDX-License-Identifier: GPL-3.0-or-later
"""The chunked step's compiled library: built once from :mod:`gipsy_cosim.fused_source`, cached, checked.

Compiled with ``cc`` (or ``$CC``) and ``-O2 -ffp-contract=off`` into ``$GIPSY_CACHE`` (default
``~/.cache/gipsy-cosim``), named by the hash of its source, compiler and flags, renamed into
place atomically. Its two sums (the interface work's, the resultant force's) are checked once
against numpy on random values with signed zeros and mixed magnitudes; a build whose sums differ
is not used (:func:`library_error` says why), and the manager keeps its Python step.
``GIPSY_FUSED=0`` in the environment keeps the Python step too.
"""

from __future__ import annotations

import ctypes
import os

import numpy as np

from gipsy_cosim.cbuild import compiled
from gipsy_cosim.fused_source import SOURCE

__all__ = ["fused_enabled", "fused_library", "library_error"]

FLAGS = ["-O2", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99", "-D_POSIX_C_SOURCE=199309L"]

_LIB: ctypes.CDLL | None = None
_ERROR: str | None = None


def fused_enabled() -> bool:
    """False when ``GIPSY_FUSED=0`` is set (the step by step Python path is forced)."""
    return os.environ.get("GIPSY_FUSED", "1").strip() != "0"


def library_error() -> str | None:
    """Why :func:`fused_library` gave None (None if it was not asked, or it loaded)."""
    return _ERROR


def fused_library() -> ctypes.CDLL | None:
    """The compiled, checked library (built at the first call if the cache has none); None if not."""
    global _LIB, _ERROR
    if _LIB is not None or _ERROR is not None:
        return _LIB
    try:
        lib = compiled("fused", SOURCE, FLAGS)
    except OSError as err:  # no compiler, a compile error, an unwritable cache, a library that does not load
        _ERROR = str(err)
        return None
    lib.fused_step.argtypes = [ctypes.c_void_p, ctypes.c_int64]
    lib.fused_step.restype = ctypes.c_int
    lib.fused_pairwise.argtypes = [ctypes.c_void_p, ctypes.c_int64]
    lib.fused_pairwise.restype = ctypes.c_double
    lib.fused_column_sum.argtypes = [ctypes.c_void_p, ctypes.c_int64, ctypes.c_void_p]
    lib.fused_column_sum.restype = None
    if not _same_sums(lib):
        _ERROR = "the compiled sums differ from numpy's (another numpy summation order)"
        return None
    _LIB = lib
    return lib


def _same_sums(lib: ctypes.CDLL) -> bool:
    """Whether the compiled sums are numpy's ``add.reduce(a, None)`` and ``a.sum(axis=0)``, bit for bit."""
    rng = np.random.default_rng(20261218)
    out = np.empty(3)
    for n in (1, 2, 3, 5, 7, 8, 11, 21, 42, 43, 64, 100, 129, 300, 1001):
        for trial in range(4):
            a = rng.standard_normal((n, 3)) * 10.0 ** rng.integers(-12, 12, (n, 3))
            a[rng.random((n, 3)) < 0.25] = -0.0
            if trial == 3:
                a[...] = -0.0
            work = float(np.add.reduce(a, None))
            if np.float64(lib.fused_pairwise(a.ctypes.data, a.size)).tobytes() != np.float64(work).tobytes():
                return False
            lib.fused_column_sum(a.ctypes.data, n, out.ctypes.data)
            if out.tobytes() != a.sum(axis=0).tobytes():
                return False
    return True
