# SPDX-License-Identifier: GPL-3.0-or-later
"""C sources compiled at run time into the cache, once, and loaded (the project's compiled kernels).

:func:`compiled` builds ``source`` with ``cc`` (or ``$CC``, else ``gcc``) and ``flags`` into
``$GIPSY_CACHE`` (default ``~/.cache/gipsy-cosim``) as ``gipsy_<name>-<hash>.so``, the hash being
of the source, the compiler's name and the flags, so that a changed source or flag makes a new
file. The build goes to a per-process temporary and is renamed into place atomically: ranks or
processes building the same library at once make the same file. Used by the beam's compiled step
(``gipsy_dolfinx.beam_native_lib``), the frames' rotations (``gipsy_dolfinx.rotations_native``) and
the manager's chunked step (:mod:`gipsy_cosim.fused_lib`); each keeps its Python path when this
raises.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

__all__ = ["compiled"]


def compiled(name: str, source: str, flags: Sequence[str]) -> ctypes.CDLL:
    """The library of ``source`` (built now if the cache has none), loaded.

    Raises OSError saying why (no compiler, a compile error with its last output, an unwritable
    cache, a library that does not load).
    """
    compiler = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if compiler is None:
        raise OSError("no C compiler (cc or gcc) on PATH")
    h = hashlib.sha256()
    h.update(source.encode())
    h.update(" ".join([Path(compiler).name, *flags]).encode())
    cache = Path(os.environ.get("GIPSY_CACHE", Path.home() / ".cache" / "gipsy-cosim"))
    target = cache / f"gipsy_{name}-{h.hexdigest()[:16]}.so"
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        src = target.with_suffix(f".{os.getpid()}.c")
        tmp = target.with_suffix(f".{os.getpid()}.tmp")
        src.write_text(source)
        cmd = [compiler, *flags, str(src), "-o", str(tmp), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        src.unlink(missing_ok=True)
        if res.returncode != 0:
            tmp.unlink(missing_ok=True)
            raise OSError(f"the C source did not compile: {res.stderr[-2000:]}")
        os.replace(tmp, target)  # atomic: a concurrent build makes the same file
    return ctypes.CDLL(str(target))
