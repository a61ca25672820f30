# SPDX-License-Identifier: GPL-3.0-or-later
"""The output folder of ``gipsy run``: checked, locked, and only its own files replaced.

Rules (also in ``docs/scenes_and_results.md``, "The output folder"):

- **A usable target** (:func:`check_target`): a path of at most 4096 characters (255 per name),
  not an existing file or special file, not below a file, not in ``/proc``, ``/sys`` or ``/dev``,
  and a folder this user can create and write. Anything else is one line and exit code 2.
- **One run per folder** (:func:`claim`): rank 0 takes an exclusive ``flock`` on
  ``DIR/.gipsy-lock`` for the whole run (the kernel releases it when the process ends, however it
  ends) and writes its pid, host and start time into it; a second run into the same folder is
  refused with those. The answer is broadcast, so every rank of an ``mpirun`` agrees.
- **Its own files only**: every file a run creates in the folder is created fresh
  (:func:`fresh`, :func:`open_fresh`: an existing entry of that name, a planted symbolic link
  included, is removed first, and the new file is opened with ``O_EXCL | O_NOFOLLOW``; LIGGGHTS'
  screen and log files are cleared the same way before LIGGGHTS opens them), and its path is
  appended to ``DIR/.gipsy-files``, the list of files the runs in the folder wrote.
  ``--overwrite`` removes exactly the files of that list (and the checkpoints; in a folder of an
  earlier version, without the list, the files of the names those wrote), and refuses when the
  folder holds any other file; a folder that holds files but no earlier run is refused unless
  ``--allow-nonempty`` (the run then writes beside them, replacing entries of its own names).
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import socket
import stat
import time
from pathlib import Path
from typing import IO, Any

from gipsy_cosim.errors import ConfigError

__all__ = ["LOCK", "FILES", "check_target", "claim", "fresh", "fresh_dir", "open_fresh", "register"]

LOCK = ".gipsy-lock"
FILES = ".gipsy-files"
PATH_MAX, NAME_MAX = 4096, 255
_SYSTEM = ("/proc", "/sys", "/dev")
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_held: dict[str, int] = {}  # folder -> the lock's file descriptor, for the life of the process
_registry: _Registry | None = None


def _show(path: Any, cut: int = 160) -> str:
    """A path for a message: quoted and escaped, cut to ``cut`` characters."""
    text = repr(str(path))
    return text if len(text) <= cut else f"{text[: cut - 20]}...' ({len(str(path))} characters)"


# ============================================================================ the target
def check_target(out: Path, key: str = "--out") -> Path:
    """``out`` if it can be an output folder (see the module docstring), else a ConfigError under ``key``."""
    text = str(out)
    names = [p for p in text.split("/") if p]
    if len(text) > PATH_MAX or any(len(n) > NAME_MAX for n in names):
        raise ConfigError(
            f"given a path of {len(text)} characters (longest name {max(map(len, names), default=0)}), "
            f"expected at most {PATH_MAX} ({NAME_MAX} per name)",
            key,
        )
    if "\0" in text:
        raise ConfigError(f"given {_show(out)}, expected a path without NUL characters", key)
    real = os.path.realpath(out)
    system = [s for s in _SYSTEM if real == s or real.startswith(s + "/")]
    if system:
        raise ConfigError(
            f"given {_show(out)} (in {system[0]}), expected a folder for data, not in /proc, /sys or /dev",
            key,
        )
    p = Path(out)
    for up in [p, *p.parents]:
        try:
            st = os.stat(up)
        except FileNotFoundError:
            continue
        except OSError as exc:
            why = f"given {_show(out)}, expected a folder this user can reach ({exc.strerror})"
            raise ConfigError(why, key) from None
        if not stat.S_ISDIR(st.st_mode):
            what = "a file" if stat.S_ISREG(st.st_mode) else "a special file"
            where = "" if up == p else f", below {_show(up)}"
            raise ConfigError(f"given {_show(out)}{where}, which is {what}, expected a folder", key)
        break
    return p


# ============================================================================ the lock
def _lock(out: Path) -> str | None:
    """Take the folder's lock (rank 0); None, or why the folder cannot be used.

    A process that holds it already (an earlier run in the same Python process) keeps it.
    """
    if str(out.resolve()) in _held and (out / LOCK).exists():
        return None
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT | _NOFOLLOW, 0o644)
    except OSError as exc:
        return f"given {_show(out)}, expected a folder this user can create and write ({exc.strerror})"
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            os.close(fd)
            return f"given {_show(out)}, expected a folder that can be locked ({exc.strerror})"
        try:
            owner = json.loads(os.pread(fd, 4096, 0) or b"{}")
            host, started = str(owner["host"])[:64], str(owner["started"])[:32]
            who = f"pid {int(owner['pid'])} on {host!r}, started {started}"
        except (ValueError, KeyError, TypeError, OSError):
            who = "a process that has not yet said who it is"
        os.close(fd)
        return (
            f"given output folder {_show(out)}, which another gipsy run is writing ({who}); expected a "
            "folder no other run writes: wait for that run to end, or choose another --out"
        )
    me = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    os.ftruncate(fd, 0)
    os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
    _held[str(out.resolve())] = fd
    return None


# ============================================================================ the run's own files
class _Registry:
    """The list of files the runs in a folder wrote (``DIR/.gipsy-files``, one relative path a line)."""

    def __init__(self, out: Path) -> None:
        self.root = out.resolve()
        self.path = self.root / FILES
        self.names = _read_names(self.path)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | _NOFOLLOW, 0o644)
        self.fh: IO[str] = os.fdopen(fd, "a")

    def add(self, path: Path) -> None:
        try:
            rel = Path(os.path.abspath(path)).relative_to(self.root).as_posix()
        except ValueError:
            return  # not in the output folder
        if rel not in self.names:
            self.names.add(rel)
            self.fh.write(rel + "\n")
            self.fh.flush()


def _read_names(path: Path) -> set[str]:
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return set()
    if not stat.S_ISREG(st.st_mode) or st.st_size > 256 << 20:
        return set()
    return {line for line in path.read_text(errors="replace").splitlines() if line}


def register(path: Path) -> None:
    """Book ``path`` as a file of this run (no-op outside a claimed output folder, or off rank 0)."""
    if _registry is not None:
        _registry.add(Path(path))


def fresh(path: Path) -> Path:
    """Make ``path`` free for a new file: remove what is there (a link itself, not its target); book it.

    Raises:
        IsADirectoryError: a folder (not a link) holds the name.
    """
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        pass
    else:
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError(errno.EISDIR, "a folder has the name of a file the run writes", str(path))
        os.unlink(path)
    register(path)
    return path


def fresh_dir(path: Path) -> Path:
    """A real folder at ``path``: a link (or file) of that name is removed first, never followed."""
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        pass
    else:
        if not stat.S_ISDIR(st.st_mode):
            os.unlink(path)
    path.mkdir(exist_ok=True)
    return path


def open_fresh(path: Path, mode: str = "w") -> IO[Any]:
    """A new file at ``path`` (:func:`fresh`, then ``O_CREAT | O_EXCL | O_NOFOLLOW``), open for writing."""
    fresh(path)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, 0o644)
    return os.fdopen(fd, mode)


# ============================================================================ claiming a folder
def _by_rule(rel: str) -> bool:
    """Files a run owns by their place: its checkpoints (written and pruned whole)."""
    parts = rel.split("/")
    return len(parts) == 3 and parts[0] == "checkpoints" and parts[1].startswith(("step_", ".tmp_step_"))


# what earlier versions (before DIR/.gipsy-files) wrote: taken as theirs in a folder without the list
_LEGACY = re.compile(
    r"results\.h5|screen\.txt|screen\.rank\d+\.txt|log\.liggghts|input\.liggghts|mesh_w\d+\.stl"
    r"|(structures|particles|snapshots|energy)\.png|paraview/\w+\.pvd|paraview/\w+_\d{6}\.vtu"
)


def _entries(out: Path) -> list[str]:
    """Every file (links included) below ``out`` as relative paths, without the lock and the list."""
    found = []
    for top, dirs, files in os.walk(out):
        for name in files + [d for d in dirs if os.path.islink(os.path.join(top, d))]:
            rel = os.path.relpath(os.path.join(top, name), out)
            if rel not in (LOCK, FILES):
                found.append(Path(rel).as_posix())
    return sorted(found)


def _examples(names: list[str]) -> str:
    shown = ", ".join(_show(n, 60) for n in names[:3])
    return shown + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def _prepare(out: Path, overwrite: bool, restart: bool, allow_nonempty: bool) -> str | None:
    """Check (and for ``--overwrite`` clear) a locked folder (rank 0); None, or why it is refused."""
    listed = (out / FILES).exists()
    earlier = [n for n in ("results.h5", "checkpoints") if (out / n).exists() and not (out / n).is_symlink()]
    if restart:
        return None
    if not overwrite:
        entries = sorted(n for n in os.listdir(out) if n not in (LOCK, FILES))  # the top level suffices
        if earlier:
            return (
                f"given output folder {_show(out)}, which holds {' and '.join(earlier)} of an earlier run; "
                "expected a new folder (--out DIR), --overwrite to replace that run, or --restart "
                f"{out} to continue it"
            )
        if entries and not allow_nonempty:
            return (
                f"given output folder {_show(out)}, which holds {len(entries)} entries "
                f"({_examples(entries)}) and no earlier run; expected an empty or new folder, or "
                "--allow-nonempty to write the run's files beside them"
            )
        return None
    names = _read_names(out / FILES)
    entries = _entries(out)
    foreign = [e for e in entries if not (e in names or _by_rule(e) or (not listed and _LEGACY.fullmatch(e)))]
    if foreign:
        written = "no gipsy run wrote"
        return (
            f"--overwrite given output folder {_show(out)}, which holds {len(foreign)} file(s) {written} "
            f"({_examples(foreign)}); expected only an earlier run's files: move them away, or choose "
            "another --out"
        )
    for e in entries:
        os.unlink(out / e)
    for top, dirs, _ in os.walk(out, topdown=False):
        for d in dirs:
            p = os.path.join(top, d)
            if not os.path.islink(p) and not os.listdir(p):
                os.rmdir(p)
    (out / FILES).unlink(missing_ok=True)
    return None


def claim(out: Path, comm: Any, *, restart: bool, overwrite: bool, allow_nonempty: bool) -> None:
    """Lock ``out`` for this run and check (or clear, ``--overwrite``) what it holds (collective).

    Raises:
        ConfigError: the folder cannot be written, another run holds it, it holds an earlier run
            (without ``--overwrite``/``--restart``), foreign files (``--overwrite``), or other
            files (without ``--allow-nonempty``).
    """
    global _registry
    why = None
    if comm.rank == 0:
        out = Path(out)
        why = _lock(out)
        if why is None:
            try:
                why = _prepare(out, overwrite, restart, allow_nonempty)
                if why is None:
                    if _registry is not None:
                        _registry.fh.close()
                    _registry = _Registry(out)
            except OSError as exc:
                why = f"given {_show(out)}, expected a folder this user can write ({exc.strerror})"
    why = comm.bcast(why, root=0)
    if why is not None:
        raise ConfigError(why, "--restart" if restart else "--out")
