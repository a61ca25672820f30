# SPDX-License-Identifier: GPL-3.0-or-later
"""Engine and coupling snapshots as data-only files (the files of a checkpoint).

A snapshot is a tree of dicts, lists, tuples, numpy arrays and scalars, strings, bytes, numbers,
None and dataclasses (an engine's state records). :func:`dump` writes it as one uncompressed
``.npz`` file: every array is a member (``a0``, ``a1``, ...), and the tree is a JSON text
(member ``tree``, bytes) in which each array, scalar, byte string, tuple, dataclass or dict with
non-string keys is a one-key object (``{"$a": 3}``, ``{"$t": [...]}``, ...). :func:`load` reads
it back with ``numpy.load(allow_pickle=False)`` and ``json.loads``: no byte of the file can name
a Python class, a function or a module, so reading cannot run code. A dataclass comes back as a
:class:`Record` (a dict whose keys are also attributes), which is enough for the engines'
``restore_state``. Floats keep every bit (arrays are stored raw; JSON numbers are written with
``repr``, which reads back to the same float; NaN and infinities included).

A file that is not such a snapshot (a pickle, an npz of object arrays, a compressed or
oversized member, an unknown tag, a reference to a missing array) raises :class:`StateFileError`.
"""

from __future__ import annotations

import dataclasses
import json
import os
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["dump", "load", "Record", "StateFileError"]

_TREE = "tree"


class StateFileError(ValueError):
    """A file is not a data-only snapshot written by :func:`dump`."""


class Record(dict):
    """A dataclass read back from a snapshot: its fields as keys and as attributes."""

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


class _Encoder:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}

    def _put(self, arr: np.ndarray) -> int:
        if arr.dtype.hasobject:
            raise TypeError(f"an array of Python objects ({arr.dtype}) cannot be stored as data")
        i = len(self.arrays)
        self.arrays[f"a{i}"] = arr
        return i

    def __call__(self, x: Any) -> Any:
        if x is None or isinstance(x, (bool, str)):
            return x
        if isinstance(x, np.ndarray):
            return {"$a": self._put(np.ascontiguousarray(x))}
        if isinstance(x, np.generic):
            return {"$s": self._put(np.asarray(x))}
        if isinstance(x, (int, float)):
            return x
        if isinstance(x, bytes):
            return {"$b": self._put(np.frombuffer(x, dtype=np.uint8))}
        if isinstance(x, tuple):
            return {"$t": [self(v) for v in x]}
        if isinstance(x, list):
            return [self(v) for v in x]
        if isinstance(x, dict):
            if all(isinstance(k, str) and not k.startswith("$") for k in x):
                return {k: self(v) for k, v in x.items()}
            return {"$d": [[self(k), self(v)] for k, v in x.items()]}
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            return {"$r": {f.name: self(getattr(x, f.name)) for f in dataclasses.fields(x)}}
        raise TypeError(f"a {type(x).__name__} cannot be stored as data in a snapshot")


def dump(tree: Any, path: Path) -> None:
    """Write ``tree`` to a new file ``path`` (refused if it exists), fsynced."""
    enc = _Encoder()
    text = json.dumps(enc(tree), allow_nan=True)
    members = dict(enc.arrays)
    members[_TREE] = np.frombuffer(text.encode(), dtype=np.uint8)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o644)
    with os.fdopen(fd, "wb") as f:
        np.savez(f, **members)
        f.flush()
        os.fsync(f.fileno())


def _decoder(arrays: dict[str, np.ndarray]) -> Any:
    def array(i: Any) -> np.ndarray:
        if type(i) is not int or f"a{i}" not in arrays:
            raise StateFileError(f"a reference to array {i!r}, which the file does not hold")
        return arrays[f"a{i}"]

    def dec(x: Any) -> Any:
        if x is None or isinstance(x, (bool, int, float, str)):
            return x
        if isinstance(x, list):
            return [dec(v) for v in x]
        if not isinstance(x, dict):
            raise StateFileError(f"a {type(x).__name__} in the tree")
        if len(x) == 1:
            ((tag, v),) = x.items()
            if tag == "$a":
                return array(v)
            if tag == "$s":
                a = array(v)
                if a.ndim != 0:
                    raise StateFileError("a scalar stored as an array of rank > 0")
                return a[()]
            if tag == "$b":
                return array(v).tobytes()
            if tag == "$t" and isinstance(v, list):
                return tuple(dec(e) for e in v)
            if tag == "$r" and isinstance(v, dict):
                return Record((k, dec(e)) for k, e in v.items())
            if tag == "$d" and isinstance(v, list):
                if not all(isinstance(kv, list) and len(kv) == 2 for kv in v):
                    raise StateFileError("a keyed list whose entries are not pairs")
                out = {}
                for k, e in v:
                    key = dec(k)
                    if not isinstance(key, (str, int, float, bool, tuple, bytes)) and key is not None:
                        raise StateFileError(f"a dict key of type {type(key).__name__}")
                    out[key] = dec(e)
                return out
        if any(k.startswith("$") for k in x):
            raise StateFileError(f"an unknown tag among {sorted(x)[:3]}")
        return {k: dec(v) for k, v in x.items()}

    return dec


def load(path: Path) -> Any:
    """Read a snapshot written by :func:`dump` (data only; see the module docstring).

    Raises:
        StateFileError: the file is not such a snapshot.
    """
    path = Path(path)
    st = os.lstat(path)
    if not stat.S_ISREG(st.st_mode):
        raise StateFileError("not a regular file (a link, a folder or a special file)")
    size = st.st_size
    try:
        with zipfile.ZipFile(path) as z:
            for info in z.infolist():
                if info.compress_type != zipfile.ZIP_STORED or info.file_size > size:
                    raise StateFileError(f"member {info.filename!r} is compressed or larger than the file")
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except StateFileError:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise StateFileError(f"not a data-only snapshot ({type(exc).__name__}: {exc})") from None
    tree = arrays.pop(_TREE, None)
    if tree is None or tree.dtype != np.uint8 or tree.ndim != 1:
        raise StateFileError(f"no '{_TREE}' member of bytes")
    try:
        data = json.loads(tree.tobytes().decode())
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise StateFileError(f"its tree is not JSON ({exc})") from None
    try:
        return _decoder(arrays)(data)
    except RecursionError:
        raise StateFileError("its tree is nested too deeply") from None
