# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's compiled library: built once from :mod:`.beam_native_source`, cached, loaded.

Its own module, so that :mod:`.beam_step` (the Newmark update) and :mod:`.beam_native_finish`
load it without importing the compiled solve of :mod:`.beam_native`, which builds on
:mod:`.beam_step`'s classes. The library is compiled into the cache by
:func:`gipsy_cosim.cbuild.compiled`; without a compiler, or with an unwritable cache, the beam
keeps its Python path (:func:`library_error` says why).
"""

from __future__ import annotations

import ctypes
import os

from gipsy_cosim.cbuild import compiled
from gipsy_dolfinx.beam_native_source import SOURCE

__all__ = ["FLAGS", "native_enabled", "native_library", "library_error"]

#: compiler flags: no fused multiply-adds, so the elementwise sums are numpy's and PETSc's
FLAGS = ["-O2", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99"]

_LIB: ctypes.CDLL | None = None
_LIB_ERROR: str | None = None


def native_enabled() -> bool:
    """False when ``GIPSY_BEAM_NATIVE=0`` is set (the Python path is forced)."""
    return os.environ.get("GIPSY_BEAM_NATIVE", "1").strip() != "0"


def native_library() -> ctypes.CDLL | None:
    """The compiled library (built at the first call if the cache has none); None if it cannot be."""
    global _LIB, _LIB_ERROR
    if _LIB is not None or _LIB_ERROR is not None:
        return _LIB
    try:
        lib = compiled("beam_native", SOURCE, FLAGS)
    except OSError as err:  # no compiler, a compile error, an unwritable cache, a library that does not load
        _LIB_ERROR = str(err)
        return None
    lib.beam_newton.argtypes = [ctypes.c_void_p]
    lib.beam_newton.restype = ctypes.c_int
    lib.beam_newmark.argtypes = [ctypes.c_int64, *[ctypes.c_void_p] * 5]
    lib.beam_newmark.restype = None
    lib.beam_point_forces.argtypes = [ctypes.c_void_p]
    lib.beam_point_forces.restype = None
    lib.beam_point_loads.argtypes = [ctypes.c_void_p, ctypes.c_int64, ctypes.c_int64]
    lib.beam_point_loads.restype = ctypes.c_int64
    lib.beam_finish.argtypes = [ctypes.c_void_p]
    lib.beam_finish.restype = None
    lib.beam_finish_eval.argtypes = [ctypes.c_void_p, ctypes.c_int64]
    lib.beam_finish_eval.restype = None
    _LIB = lib
    return lib


def library_error() -> str | None:
    """Why :func:`native_library` gave None (None if it was not asked, or it loaded)."""
    return _LIB_ERROR
