"""Checksummed entries and the suite's file primitives: atomic writes, temporary files it can
tell from anything else, and one reader of whole files that refuses what is not a regular file
within a size cap.

Writes are atomic (:func:`atomic_write_bytes`: a temporary file in the same folder, then
``os.replace``: an interrupted write leaves the old file or the new one, never half of one). A
temporary file is named ``.NAME.vacfrac-tmp-<pid>-<random>`` (:func:`is_temp_file`), so that a
write cut short by a kill is recognised as the suite's own and removed
(:func:`remove_temp_files`) rather than taken for somebody's file.

Every file read in full goes through :func:`read_regular`: it must be a regular file (not a folder,
a FIFO, a device such as a symlink to /dev/zero) under a stated size cap, checked before anything
is read, else :class:`FileRefused` (a ValueError; one line naming the path and the cap).

An entry is plain JSON (:func:`write_json_entry`): the key and code version it was computed for,
the data, and the sha256 of the three. A read verifies all three and raises :class:`EntryError`
(one line: path and reason) when the file is unreadable, truncated or edited, or belongs to
another key or code version. The checksum detects corruption and edits; it is no signature
(whoever can write the file can recompute it), so what is decoded is checked for sense too
(:func:`check_types`, and the decoders of the callers).

A journal (:func:`encode_record`, :func:`read_records`; the checkpoints of sim.store) is a file of
records appended one after the other, each a JSON object and numeric arrays (little-endian bool,
integer and float dtypes, sizes checked against the bytes there before anything is allocated)
under a sha256 chained over the records before it: a record cut short at the end (a write
interrupted by a kill) is told from one edited, damaged or moved anywhere else. Nothing here ever
unpickles.
"""
from __future__ import annotations

import dataclasses
import errno
import hashlib
import json
import math
import os
import re
import stat
import struct
import sys
import tempfile
import types
import typing
from pathlib import Path
from typing import NamedTuple

import numpy as np

ENTRY_FORMAT = "vacfrac-entry-1"
#: the cap of a JSON entry (an analysis keeps six story frames of positions and energies, about
#: 60 bytes of JSON per particle each: ~36 MB at N = 1e5)
JSON_ENTRY_MAX_BYTES = 256 * 2 ** 20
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


# -- files -----------------------------------------------------------------------------------------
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


# -- journals: files of checksummed records, appended to ---------------------------------------------
JOURNAL_MAGIC = b"VFJ1"
_RECORD = struct.Struct("<4sQ32s")  # magic, length of the body, sha256 chained over the records
_U64 = struct.Struct("<Q")
_U32 = struct.Struct("<I")
#: the array dtypes a record may hold (little-endian numbers: nothing needs a pickle)
RECORD_DTYPES = {"<f8": np.dtype("<f8"), "<i8": np.dtype("<i8"), "<i4": np.dtype("<i4"),
                 "|b1": np.dtype("|b1"), "|u1": np.dtype("|u1")}
RECORD_MAX_DIMS = 4


class Record(NamedTuple):
    """A journal record as read back: its JSON ``meta`` (without the array listing), its
    ``arrays`` (name -> ndarray, copies), the byte where it ends and its chained ``digest``."""

    meta: dict
    arrays: dict
    end: int
    digest: bytes


def _chain(prev: bytes, body) -> bytes:
    h = hashlib.sha256(prev)
    h.update(_U64.pack(len(body)))
    h.update(body)
    return h.digest()


def encode_record(prev: bytes, meta: dict, arrays: dict) -> tuple[bytes, bytes]:
    """``(bytes, digest)`` of one journal record after the record whose digest is ``prev`` (32
    zero bytes for the first): a header (magic, the body's length, the sha256 of ``prev``, that
    length and the body: each record checks itself and its place in the chain), then the body: the
    length of a JSON object, the object (``meta`` plus the listing of the arrays: name, dtype,
    shape; NaN kept exactly) and the arrays' bytes in that order."""
    listing, parts = [], []
    for name, a in arrays.items():
        a = np.ascontiguousarray(a)
        if a.dtype.str not in RECORD_DTYPES or a.ndim > RECORD_MAX_DIMS:
            raise ValueError(f"array {name!r}: dtype {a.dtype} and {a.ndim} dimensions cannot be "
                             f"stored (numbers of {sorted(RECORD_DTYPES)}, at most "
                             f"{RECORD_MAX_DIMS} dimensions)")
        listing.append([name, a.dtype.str, list(a.shape)])
        parts.append(a.tobytes())
    js = json.dumps(dict(meta, arrays=listing), separators=(",", ":"), allow_nan=True).encode()
    body = b"".join([_U32.pack(len(js)), js, *parts])
    digest = _chain(prev, body)
    return _RECORD.pack(JOURNAL_MAGIC, len(body), digest) + body, digest


def _decode_body(body, where) -> tuple[dict, dict]:
    """(meta, arrays) of a record's verified body; ValueError naming what is wrong."""
    if len(body) < _U32.size:
        raise ValueError(f"{where}: no JSON part")
    (n,) = _U32.unpack_from(body)
    if n > len(body) - _U32.size:
        raise ValueError(f"{where}: its JSON part declares {n} bytes, the record holds fewer")
    try:
        meta = json.loads(bytes(body[_U32.size:_U32.size + n]).decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ValueError(f"{where}: its JSON part is not JSON ({type(exc).__name__})") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("arrays"), list):
        raise ValueError(f"{where}: its JSON part is not an object listing arrays")
    listing = meta.pop("arrays")
    at, arrays = _U32.size + n, {}
    for item in listing:
        if not (isinstance(item, list) and len(item) == 3 and isinstance(item[0], str)
                and item[1] in RECORD_DTYPES and isinstance(item[2], list)
                and len(item[2]) <= RECORD_MAX_DIMS
                and all(type(d) is int and d >= 0 for d in item[2])) or item[0] in arrays:
            raise ValueError(f"{where}: array entry {_short(item)} is not a name, a numeric dtype "
                             f"of {sorted(RECORD_DTYPES)} and a shape")
        name, dt, shape = item[0], RECORD_DTYPES[item[1]], tuple(item[2])
        count = 1
        for d in shape:
            count *= d
        nbytes = count * dt.itemsize
        if nbytes > len(body) - at:  # before anything is allocated
            raise ValueError(f"{where}: array {name} declares {nbytes} bytes, the record holds "
                             f"{len(body) - at}")
        arrays[name] = np.frombuffer(body, dtype=dt, count=count, offset=at).reshape(shape).copy()
        at += nbytes
    if at != len(body):
        raise ValueError(f"{where}: {len(body) - at} bytes after its arrays")
    return meta, arrays


def read_records(raw: bytes, path, record_cap: int, max_records: int | None = None
                 ) -> tuple[list, str | None]:
    """The records of the journal ``raw`` (the bytes of ``path``), each verified, and None, or
    the reason the journal ends in a torn record (a write cut short: a record that runs past the
    end of the file, or a last record that does not match its checksum), which is dropped: what
    comes before it is kept. A damaged record with more after it, a record over ``record_cap``
    bytes or one whose content does not decode raises :class:`EntryError`. ``max_records``: stop
    after that many."""
    view = memoryview(raw)
    pos, prev, out = 0, bytes(32), []
    while pos < len(raw) and (max_records is None or len(out) < max_records):
        where = f"record {len(out)} (byte {pos})"
        if len(raw) - pos < _RECORD.size:
            return out, f"{where} cut short"
        magic, n, digest = _RECORD.unpack_from(raw, pos)
        if magic != JOURNAL_MAGIC:
            raise EntryError(path, "unreadable", f"{where} is not a journal record")
        if n > record_cap:
            raise EntryError(path, "unreadable", f"{where} declares {n} bytes, over the cap of "
                                                 f"{_size(record_cap)} for a record")
        end = pos + _RECORD.size + n
        if end > len(raw):
            return out, f"{where} cut short"
        body = view[pos + _RECORD.size:end]
        if _chain(prev, body) != digest:
            if end == len(raw):
                return out, f"{where}, the last, does not match its checksum"
            raise EntryError(path, "checksum", f"{where} does not match its checksum (edited, "
                                               f"corrupted or out of place)")
        try:
            meta, arrays = _decode_body(body, where)
        except ValueError as exc:
            raise EntryError(path, "malformed", str(exc)) from None
        out.append(Record(meta, arrays, end, digest))
        prev, pos = digest, end
    return out, None


# -- checksummed entries ---------------------------------------------------------------------------
class EntryError(ValueError):
    """A stored entry that cannot be used; ``str()`` is one line naming the file and the reason,
    ``kind`` is "unreadable", "not regular" (a folder, a FIFO, a device), "checksum", "key",
    "version" or "malformed"."""

    def __init__(self, path, kind, reason):
        super().__init__(f"{path}: {reason}")
        self.path, self.kind, self.reason = Path(path), kind, reason


def _canonical(obj, allow_nan) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=allow_nan).encode()


def _digest(head: dict) -> str:
    return hashlib.sha256(_canonical(head, True)).hexdigest()


def _head(key, version, data) -> dict:
    return {"format": ENTRY_FORMAT, "key": key, "code_version": version, "data": data}


def _check_head(path, entry, key, version):
    if not isinstance(entry, dict) or entry.get("format") != ENTRY_FORMAT or set(entry) != {
            "format", "key", "code_version", "sha256", "data"}:
        raise EntryError(path, "unreadable", f"not a {ENTRY_FORMAT} file")
    head = _head(entry["key"], entry["code_version"], entry["data"])
    if entry["sha256"] != _digest(head):
        raise EntryError(path, "checksum", "content does not match its sha256 (edited or corrupted)")
    if key is not None and entry["key"] != key:
        raise EntryError(path, "key", f"written for key {entry['key']}, not {key}")
    if version is not None and entry["code_version"] != version:
        raise EntryError(path, "version", f"written by code version {entry['code_version']}, "
                                          f"this is {version}")
    return entry["data"]


def write_json_entry(path, data, *, key, version) -> None:
    """Write ``data`` (JSON-ready: no numpy scalars; NaN and inf as Python's json writes them) as
    a checksummed JSON entry for ``key`` and ``version``, atomically."""
    head = _head(key, version, json.loads(_canonical(data, True)))
    entry = dict(head, sha256=_digest(head))
    atomic_write_bytes(path, _canonical(entry, True))


def read_json_entry(path, *, key=None, version=None, cap=JSON_ENTRY_MAX_BYTES):
    """The data of the JSON entry at ``path``, verified (checksum, then ``key`` and ``version``
    unless None); None if there is no file; :class:`EntryError` otherwise (a path that is not a
    regular file or is over ``cap`` bytes among them, refused before it is read)."""
    try:
        raw = read_regular(path, cap, "entry", missing_ok=True)
    except FileRefused as exc:
        raise EntryError(path, "not regular" if exc.kind == "not regular" else "unreadable",
                         exc.reason) from None
    if raw is None:
        return None
    try:
        entry = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise EntryError(path, "unreadable", f"not valid JSON ({type(exc).__name__}; truncated "
                                             f"or not a {ENTRY_FORMAT} file)") from None
    return _check_head(path, entry, key, version)


def _say(say):
    return say or (lambda m: print(m, file=sys.stderr))


def read_cache_entry(path, *, key, version, decode=None, say=None):
    """A cache's JSON entry at ``path`` for ``key`` and ``version`` (``decode(data)`` of it when
    given), or None: missing, or unusable (not a regular file, unreadable, truncated, edited,
    another key or version, or data that ``decode`` or :func:`check_types` of what it returns
    rejects: a member of the wrong type), which is reported in one line to ``say`` (default:
    standard error) so the caller recomputes; never half-trusted."""
    try:
        data = read_json_entry(path, key=key, version=version)
        if data is None or decode is None:
            return data
        try:
            value = decode(data)
            check_types(value)
        except (KeyError, TypeError, ValueError, IndexError, AttributeError, RecursionError) as exc:
            raise EntryError(path, "malformed", f"its data is not what this cache holds "
                                                f"({type(exc).__name__}: {_one_line(exc)})") from None
        return value
    except EntryError as exc:
        if exc.kind == "not regular":  # no entry can be written there either: said once, here
            _UNWRITABLE.add(str(path))
            _say(say)(f"cache entry unusable, recomputing (the result is not cached): {exc}")
        else:
            _say(say)(f"cache entry unusable, recomputing: {exc}")
        return None


#: cache entries that are not regular files, reported by read_cache_entry
_UNWRITABLE: set = set()


def write_cache_entry(path, data, *, key, version, say=None) -> bool:
    """:func:`write_json_entry` for a cache: a failure to write (the entry's path is a folder, the
    disk is full, the folder read-only) is reported in one line naming the entry to ``say``
    (default: standard error) and the result is simply not cached. Whether it was written."""
    try:
        write_json_entry(path, data, key=key, version=version)
        return True
    except OSError as exc:
        if str(path) not in _UNWRITABLE:
            _say(say)(f"cache entry {path} not written, the result is not cached: "
                      f"{exc.strerror or exc}")
        return False


def _one_line(exc) -> str:
    return " ".join(str(exc).split())[:200]


# -- what a decoded record holds -------------------------------------------------------------------
def check_types(value, _depth=0) -> None:
    """Refuse (TypeError, naming the field) a frozen record whose fields do not hold what their
    annotations say, recursively through records, lists, tuples and dicts of them: ``float``
    (an int or None too: the same number, and how JSON keeps a NaN), ``int`` (not bool), ``bool``,
    ``str``, ``dict``, ``list``, ``tuple``, ``None``, records and unions of them; other annotations,
    and the items of plain lists and dicts, are not checked. What a checksum cannot tell: a member
    of the right name and the wrong kind."""
    if _depth > 64:
        raise TypeError("records nested more than 64 deep")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        hints = _hints(type(value))
        for f in dataclasses.fields(value):
            v = getattr(value, f.name)
            want = hints.get(f.name)
            if want is not None and not _holds(v, want):
                raise TypeError(f"field {type(value).__name__}.{f.name} holds {type(v).__name__} "
                                f"{_short(v)}, not {_name(want)}")
            check_types(v, _depth + 1)
    elif isinstance(value, (list, tuple)):
        for v in value:
            if dataclasses.is_dataclass(v):
                check_types(v, _depth + 1)
    elif isinstance(value, dict):
        for v in value.values():
            if dataclasses.is_dataclass(v):
                check_types(v, _depth + 1)


def _hints(cls) -> dict:
    try:
        return typing.get_type_hints(cls)
    except Exception:  # noqa: BLE001 -- an annotation that cannot be resolved is not checked
        return {}


_PLAIN = {float: (float,), int: (int,), bool: (bool,), str: (str,), dict: (dict,), list: (list,),
          tuple: (tuple,), type(None): (type(None),)}


def _holds(v, want) -> bool:
    """Whether ``v`` is of the annotated type ``want`` (True for annotations not checked here)."""
    origin = typing.get_origin(want)
    if origin is typing.Union or origin is types.UnionType:
        return any(_holds(v, w) for w in typing.get_args(want))
    if origin is not None:  # list[int], dict[str, float], ...: the container only
        want = origin
    if want in _PLAIN:
        if want is float:  # an int is the same number; None is how JSON keeps a NaN (json_safe)
            return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
        if want is int:
            return isinstance(v, int) and not isinstance(v, bool)
        return isinstance(v, want)
    if isinstance(want, type) and dataclasses.is_dataclass(want):
        return isinstance(v, want)
    return True


def _name(want) -> str:
    return getattr(want, "__name__", None) or str(want)


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."
