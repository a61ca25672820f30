# SPDX-License-Identifier: GPL-3.0-or-later
"""Input files named by the user (scenes, meshes): regular files of bounded size, checked before reading.

A path may name anything: a directory, a FIFO (reading it waits forever), a device, a file of the
kernel's ``/proc`` or ``/sys`` (``/proc/self/mem``, ``/proc/self/pagemap``: "regular" files whose
size says 0 and whose reading fails or never ends), a link to one of those, or a huge file.
:func:`check_input_file` refuses each with one line before anything opens it; :func:`read_input_file`
reads at most the limit, so a file that grows meanwhile is refused too.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from gipsy_cosim.errors import ConfigError, quote

__all__ = ["MAX_SCENE_BYTES", "MAX_MESH_BYTES", "check_input_file", "read_input_file"]

#: Largest scene file (a scene of 500 000 single particles is about 50 MB).
MAX_SCENE_BYTES = 256 * 2**20
#: Largest mesh file (STL or gmsh): millions of triangles, more than a shell or wall needs.
MAX_MESH_BYTES = 256 * 2**20

#: File systems of the kernel: their files are not data (sizes read 0; reading may not end).
_KERNEL = ("/proc", "/sys", "/dev")


def _kernel_devices() -> set[int]:
    devs = set()
    for d in _KERNEL[:2]:
        try:
            devs.add(os.stat(d).st_dev)
        except OSError:
            pass
    return devs


def _mib(n: float) -> str:
    return f"{n / 2**20:.4g} MiB"


def check_input_file(path: str | Path, what: str, where: str, limit: int) -> Path:
    """``path`` if it is a regular data file of at most ``limit`` bytes; else ConfigError at ``where``.

    ``what`` names the file for the message ("scene file", "mesh file").
    """
    p = Path(path)
    given = quote(str(path), 200)
    try:
        st = os.stat(p)  # follows links: a link is judged by what it points to
    except FileNotFoundError:
        raise ConfigError(f"given {given}, expected an existing {what}", where) from None
    except OSError as exc:
        raise ConfigError(
            f"given {given}, which cannot be read ({exc.strerror}), expected a {what}", where
        ) from None
    if stat.S_ISDIR(st.st_mode):
        raise ConfigError(f"given {given}, a directory, expected a {what}", where)
    if not stat.S_ISREG(st.st_mode):
        kind = (
            "a FIFO"
            if stat.S_ISFIFO(st.st_mode)
            else "a device"
            if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
            else "a socket"
            if stat.S_ISSOCK(st.st_mode)
            else "not a regular file"
        )
        raise ConfigError(f"given {given}, {kind}, expected a {what} (a regular file)", where)
    real = os.path.realpath(p)
    if st.st_dev in _kernel_devices() or any(real == k or real.startswith(k + "/") for k in _KERNEL):
        raise ConfigError(
            f"given {given}, a file of the kernel ({quote(real, 80)}), expected a {what} (a regular file)",
            where,
        )
    if st.st_size > limit:
        raise ConfigError(
            f"given {given} of {_mib(st.st_size)}, expected a {what} of at most {_mib(limit)}", where
        )
    return p


def read_input_file(path: str | Path, what: str, where: str, limit: int) -> bytes:
    """The bytes of ``path``, checked by :func:`check_input_file`, reading at most ``limit`` bytes."""
    p = check_input_file(path, what, where, limit)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise ConfigError(
            f"given {quote(str(path), 200)}, which cannot be read ({exc.strerror})", where
        ) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # replaced between the check and the open
            raise ConfigError(f"given {quote(str(path), 200)}, expected a {what} (a regular file)", where)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ConfigError(
            f"given {quote(str(path), 200)}, which cannot be read ({exc.strerror})", where
        ) from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise ConfigError(
            f"given {quote(str(path), 200)} of more than {_mib(limit)}, expected at most that", where
        )
    return data
