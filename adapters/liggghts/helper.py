# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the C++ helper (the files in ``helper/``) on first use and cache it outside the checkout.

All the helper's sources are compiled and linked by one g++ call. The cache key is the hash of
every source and header of the helper (names and contents), of the compiler flags, of the LIGGGHTS
library file and of the LIGGGHTS header directory listing, so a new LIGGGHTS or a change to any
helper file rebuilds it. Cache directory: ``$GIPSY_CACHE`` or ``~/.cache/gipsy-cosim``. Building
is done by rank 0 of the engine's communicator (the others wait for its result); concurrent
processes are serialised by a lock file.
"""

from __future__ import annotations

import ctypes
import fcntl
import hashlib
import os
import shlex
import shutil
import subprocess
from pathlib import Path

from gipsy_cosim.errors import EnvironmentProblem

__all__ = ["load_helper", "helper_path", "HEADER_DIR"]

SOURCE_DIR = Path(__file__).with_name("helper")
HEADER_DIR = Path(os.environ.get("GIPSY_LIGGGHTS_INCLUDE", "/usr/include/liggghts"))
_LIBDIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib64", "/usr/lib", "/usr/local/lib")
_HELPER: ctypes.CDLL | None = None
# -fno-math-errno: sqrt sets no errno, so that loops over elements can use packed roots
# (mesh_geometry.cpp); it changes no result. -ffp-contract=off: no product fused into an FMA, so
# that the helper's copies of LIGGGHTS' formulas keep LIGGGHTS' bits whatever the target (the AVX2
# clone does not enable FMA today; a -march would). Part of the cache key.
_CXXFLAGS = ("-O2", "-fPIC", "-shared", "-std=c++14", "-fno-math-errno", "-ffp-contract=off")


def _liggghts_library() -> Path:
    for d in _LIBDIRS:
        p = Path(d) / "libliggghts.so.3"
        if p.exists():
            return p.resolve()
    raise EnvironmentProblem(
        "given no libliggghts.so.3 in "
        + ", ".join(_LIBDIRS)
        + ", expected LIGGGHTS 3.8 (Debian package 'liggghts')"
    )


def _mpi_flags() -> tuple[list[str], list[str]]:
    try:
        comp = subprocess.run(["mpicxx", "--showme:compile"], capture_output=True, text=True, check=True)
        link = subprocess.run(["mpicxx", "--showme:link"], capture_output=True, text=True, check=True)
        return shlex.split(comp.stdout), shlex.split(link.stdout)
    except (OSError, subprocess.CalledProcessError):
        pass
    try:
        cflags = subprocess.run(
            ["pkg-config", "--cflags", "ompi"], capture_output=True, text=True, check=True
        )
        libs = subprocess.run(
            ["pkg-config", "--libs-only-L", "ompi"], capture_output=True, text=True, check=True
        )
        return shlex.split(cflags.stdout), shlex.split(libs.stdout) + ["-lmpi"]
    except (OSError, subprocess.CalledProcessError):
        raise EnvironmentProblem(
            "given neither 'mpicxx --showme' nor 'pkg-config ompi' working, expected "
            "Open MPI development files (libopenmpi-dev)"
        ) from None


def _sources() -> list[Path]:
    """The helper's translation units, in a fixed order (the g++ command line)."""
    return sorted(SOURCE_DIR.glob("*.cpp"))


def _hashed_files() -> list[Path]:
    """Every file the build reads from the helper directory: its sources and its headers."""
    return sorted([*_sources(), *SOURCE_DIR.glob("*.h")])


def helper_path() -> Path:
    """Where the compiled helper for these sources and this LIGGGHTS lives in the cache."""
    if not (HEADER_DIR / "library.h").is_file() or not (HEADER_DIR / "fix_mesh_surface.h").is_file():
        raise EnvironmentProblem(
            f"given no LIGGGHTS headers in {HEADER_DIR}, expected library.h and "
            "fix_mesh_surface.h there (Debian package 'libliggghts-dev', or set "
            "GIPSY_LIGGGHTS_INCLUDE)"
        )
    lib = _liggghts_library()
    files = _hashed_files()
    if not _sources():
        raise EnvironmentProblem(f"given no helper sources in {SOURCE_DIR}, expected *.cpp there")
    h = hashlib.sha256()
    for f in files:
        data = f.read_bytes()
        h.update(f"{f.name}:{len(data)}:".encode())
        h.update(data)
    st = lib.stat()
    h.update(f"{lib}:{st.st_size}:{int(st.st_mtime)}".encode())
    h.update(" ".join(sorted(os.listdir(HEADER_DIR))).encode())
    h.update(" ".join(_CXXFLAGS).encode())
    cache = Path(os.environ.get("GIPSY_CACHE", Path.home() / ".cache" / "gipsy-cosim"))
    return cache / f"gipsy_helper-{lib.name}-{h.hexdigest()[:16]}.so"


def _build(target: Path) -> None:
    if shutil.which("g++") is None:
        raise EnvironmentProblem("given no g++ on PATH, expected a C++ compiler to build the LIGGGHTS helper")
    cflags, ldflags = _mpi_flags()
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(f".{os.getpid()}.tmp")
    cmd = [
        "g++",
        *_CXXFLAGS,
        "-I",
        str(HEADER_DIR),
        *cflags,
        *(str(src) for src in _sources()),
        "-o",
        str(tmp),
        "-L" + str(_liggghts_library().parent),
        "-l:libliggghts.so.3",
        *ldflags,
    ]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise EnvironmentProblem(
            "given LIGGGHTS headers that do not compile with the helper, expected a clean "
            f"build; g++ said:\n{res.stderr[-3000:]}"
        )
    os.replace(tmp, target)


def load_helper(comm: object = None) -> ctypes.CDLL:
    """Return the helper library, building it first if the cache has no current build.

    Collective on ``comm`` (default ``MPI.COMM_WORLD``): its rank 0 builds, the others wait.
    """
    global _HELPER
    if _HELPER is not None:
        return _HELPER
    from mpi4py import MPI

    comm = comm if comm is not None else MPI.COMM_WORLD
    target = helper_path()
    error = None
    if comm.Get_rank() == 0 and not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        with open(target.parent / ".build.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            try:
                if not target.exists():
                    _build(target)
            except EnvironmentProblem as exc:
                error = str(exc)
    error = comm.bcast(error, root=0)
    if error:
        raise EnvironmentProblem(error)
    _HELPER = ctypes.CDLL(str(target), mode=ctypes.RTLD_GLOBAL)
    return _HELPER
