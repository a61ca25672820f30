# SPDX-License-Identifier: GPL-3.0-or-later
"""The beam's compiled library: built once from :mod:`.beam_native_source`, cached, loaded.

Its own module, so that :mod:`.beam_step` (the Newmark update) and :mod:`.beam_native_finish`
load it without importing the compiled solve of :mod:`.beam_native`, which builds on
:mod:`.beam_step`'s classes. The library is compiled with ``cc`` (or ``$CC``) into
``$GIPSY_CACHE`` (default ``~/.cache/gipsy-cosim``), named by the hash of its source, compiler and
flags, and renamed into place atomically; without a compiler, or with an unwritable cache, the
beam keeps its Python path (:func:`library_error` says why).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

from gipsy_dolfinx.beam_native_source import SOURCE

__all__ = ["FLAGS", "native_enabled", "native_library", "library_error"]

#: compiler flags: no fused multiply-adds, so the elementwise sums are numpy's and PETSc's
FLAGS = ["-O2", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99"]

_LIB: ctypes.CDLL | None = None
_LIB_ERROR: str | None = None


def native_enabled() -> bool:
    """False when ``GIPSY_BEAM_NATIVE=0`` is set (the Python path is forced)."""
    return os.environ.get("GIPSY_BEAM_NATIVE", "1").strip() != "0"


def _library_path(compiler: str) -> Path:
    h = hashlib.sha256()
    h.update(SOURCE.encode())
    h.update(" ".join([compiler, *FLAGS]).encode())
    cache = Path(os.environ.get("GIPSY_CACHE", Path.home() / ".cache" / "gipsy-cosim"))
    return cache / f"gipsy_beam_native-{h.hexdigest()[:16]}.so"


def native_library() -> ctypes.CDLL | None:
    """The compiled library (built at the first call if the cache has none); None if it cannot be."""
    global _LIB, _LIB_ERROR
    if _LIB is not None or _LIB_ERROR is not None:
        return _LIB
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if compiler is None:
        _LIB_ERROR = "no C compiler (cc or gcc) on PATH"
        return None
    target = _library_path(Path(compiler).name)
    try:
        return _build_and_load(compiler, target)
    except OSError as err:  # an unwritable cache, a library that does not load
        _LIB_ERROR = f"the compiled library could not be made or loaded: {err}"
        return None


def _build_and_load(compiler: str, target: Path) -> ctypes.CDLL | None:
    """Compile into ``target`` unless it is there, then load it and declare its functions."""
    global _LIB, _LIB_ERROR
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        src = target.with_suffix(f".{os.getpid()}.c")
        tmp = target.with_suffix(f".{os.getpid()}.tmp")
        src.write_text(SOURCE)
        cmd = [compiler, *FLAGS, str(src), "-o", str(tmp), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        src.unlink(missing_ok=True)
        if res.returncode != 0:
            tmp.unlink(missing_ok=True)
            _LIB_ERROR = f"the C source did not compile: {res.stderr[-2000:]}"
            return None
        os.replace(tmp, target)  # atomic: a concurrent build makes the same file
    lib = ctypes.CDLL(str(target))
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
