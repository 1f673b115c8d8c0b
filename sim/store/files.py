"""The suite's file primitives: atomic writes, temporary files it can tell from anything else,
one reader of whole files that refuses what is not a regular file within a size cap, and values
made JSON-ready.

Writes are atomic (:func:`atomic_write_bytes`: a temporary file in the same folder, then
``os.replace``: an interrupted write leaves the old file or the new one, never half of one). A
temporary file is named ``.NAME.vacfrac-tmp-<pid>-<random>`` (:func:`is_temp_file`), so that a
write cut short by a kill is recognised as the suite's own and removed
(:func:`remove_temp_files`) rather than taken for somebody's file.

Every file read in full goes through :func:`read_regular`: it must be a regular file (not a folder,
a FIFO, a device such as a symlink to /dev/zero) under a stated size cap, checked before anything
is read, else :class:`FileRefused` (a ValueError; one line naming the path and the cap).
"""
from __future__ import annotations

import errno
import math
import os
import re
import stat
import tempfile
from pathlib import Path

import numpy as np


#: what marks the suite's temporary files: ``.NAME`` + TEMP_MARK + ``<pid>-<random>``
TEMP_MARK = ".vacfrac-tmp-"
_TEMP_RE = re.compile(r"\..+" + re.escape(TEMP_MARK) + r"\d+-[A-Za-z0-9_]+")


def json_safe(obj):
    """``obj`` made JSON-ready, recursively: an object with a ``to_json`` method (a record) by
    it, numpy scalars to Python numbers, non-finite floats (JSON has no NaN or inf) to None,
    tuples and arrays to lists."""
    if hasattr(obj, "to_json") and not isinstance(obj, type):
        return obj.to_json()
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in obj]
    return obj


class FileRefused(ValueError):
    """A file the suite will not read in full: not there, not a regular file, over its size cap,
    or unreadable. ``str()`` is one line naming what it is for, the path and why (the cap among
    it); ``kind`` is "missing", "not regular", "too big" or "unreadable"."""

    def __init__(self, path, what, kind, reason):
        super().__init__(f"{what} {path} {reason}")
        self.path, self.what, self.kind, self.reason = Path(path), what, kind, reason


def _size(n: int) -> str:
    """A size in bytes for a message (kB, MB, GB of 2^10, 2^20, 2^30 bytes)."""
    for unit, k in (("GB", 30), ("MB", 20), ("kB", 10)):
        if n >= 2 ** k:
            return f"{n / 2 ** k:.3g} {unit}"
    return f"{n} bytes"


def _not_regular(mode) -> str | None:
    if stat.S_ISREG(mode):
        return None
    kinds = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character "
             "device"), (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))
    return next((name for test, name in kinds if test(mode)), "not a file")


def read_regular(path, cap: int, what: str = "file", *, missing_ok: bool = False,
                 limit: int | None = None) -> bytes | None:
    """The bytes of the regular file at ``path`` (a symlink is followed), at most ``cap`` bytes.
    Refused with :class:`FileRefused` before anything is read: a path that is not a regular file
    (a folder, a FIFO, a device: a symlink to /dev/zero), one over ``cap`` bytes, or one that cannot
    be opened; the size is checked again on the open file, and reading stops after ``cap`` + 1
    bytes (a file that grows). A missing file gives None with ``missing_ok``, else FileRefused.
    ``what`` names the file's role in the message ("checkpoint", "cache entry", ...). ``limit``:
    read only the first ``limit`` bytes (the checks are the same)."""
    def refuse(kind, reason):
        return FileRefused(path, what, kind, reason)

    def check(st):
        bad = _not_regular(st.st_mode)
        if bad is not None:
            raise refuse("not regular", f"is {bad}, not a regular file")
        if st.st_size > cap:
            raise refuse("too big", f"is {_size(st.st_size)}, over {_size(cap)}, the cap for a {what}")
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if missing_ok:
            return None
        raise refuse("missing", "does not exist") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        raise refuse("unreadable", f"cannot be read ({getattr(exc, 'strerror', None) or exc})") from None
    check(st)  # before opening: opening a FIFO would wait for a writer, a device never end
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise refuse("unreadable", f"cannot be read ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "rb") as fh:
            check(os.fstat(fh.fileno()))  # the file opened is the one checked
            data = fh.read(cap + 1 if limit is None else min(limit, cap + 1))
    except OSError as exc:
        raise refuse("unreadable", f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > cap:
        raise refuse("too big", f"grew over {_size(cap)}, the cap for a {what}, while it was read")
    return data


def is_temp_file(name) -> bool:
    """Whether ``name`` (a file name or path) is one of the suite's temporary files."""
    return bool(_TEMP_RE.fullmatch(Path(name).name))


def remove_temp_files(folder, is_temp=is_temp_file) -> list:
    """Remove the suite's temporary files in ``folder`` (those ``is_temp`` of their name says are:
    left by writes cut short); the paths removed. Only for a folder no other process writes to
    (a locked run folder): another process's write in flight would lose its file."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        p = Path(folder) / name
        if is_temp(name) and p.is_file() and not p.is_symlink():
            try:
                p.unlink()
                removed.append(p)
            except FileNotFoundError:
                pass
    return removed


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: a temporary file of the suite's (see
    :func:`is_temp_file`) in the same folder, written and fsync-ed, then renamed over ``path``.
    A failure raises OSError naming ``path`` (never the temporary file, which is removed); a
    ``path`` that is a folder is refused before anything is written."""
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}{TEMP_MARK}{os.getpid()}-",
                                   suffix="")
        try:
            _write_all(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for everyone to read
        os.replace(tmp, path)
    except OSError as exc:
        _discard(tmp)
        raise type(exc)(exc.errno, exc.strerror or str(exc), str(path)) from None
    except BaseException:
        _discard(tmp)
        raise


def _discard(tmp) -> None:
    if tmp is not None:
        try:
            os.unlink(tmp)
        except OSError:
            pass


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def _write_all(fd, data) -> None:
    """Every byte of ``data`` to the open file ``fd``, however many writes it takes (atomic writes
    and journal appends)."""
    view = memoryview(data).cast("B")
    while view:
        view = view[os.write(fd, view):]


def write_at(path, data: bytes, at: int, *, sync: bool) -> None:
    """Write ``data`` into the existing regular file ``path`` at byte ``at``, cutting off whatever
    follows first (what a write cut short left there), and fsync it when ``sync``: how a journal
    grows. OSError naming ``path`` on failure (a path that is no longer a regular file among them)."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        try:
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode):
                raise OSError(errno.EINVAL, "not a regular file", str(path))
            if st.st_size != at:
                os.ftruncate(fd, at)
            os.lseek(fd, at, os.SEEK_SET)
            _write_all(fd, data)
            if sync:
                os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror or str(exc), str(path)) from None


class EntryError(ValueError):
    """A stored entry that cannot be used; ``str()`` is one line naming the file and the reason,
    ``kind`` is "unreadable", "not regular" (a folder, a FIFO, a device), "checksum", "key",
    "version" or "malformed"."""

    def __init__(self, path, kind, reason):
        super().__init__(f"{path}: {reason}")
        self.path, self.kind, self.reason = Path(path), kind, reason


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."
