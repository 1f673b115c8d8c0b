"""Checksummed JSON entries: the result caches' files.

An entry is plain JSON (:func:`write_json_entry`): the key and code version it was computed for,
the data, and the sha256 of the three. A read verifies all three and raises :class:`EntryError`
(one line: path and reason) when the file is unreadable, truncated or edited, or belongs to
another key or code version. The checksum detects corruption and edits; it is no signature
(whoever can write the file can recompute it), so what is decoded is checked for sense too
(:func:`check_types`, and the decoders of the callers).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
import types
import typing

from .files import EntryError, FileRefused, _short, atomic_write_bytes, read_regular  # noqa: F401 (EntryError: a read's refusal)

ENTRY_FORMAT = "vacfrac-entry-1"
#: the cap of a JSON entry (an analysis keeps six story frames of positions and energies, about
#: 60 bytes of JSON per particle each: ~36 MB at N = 1e5)
JSON_ENTRY_MAX_BYTES = 256 * 2 ** 20


# -- files -----------------------------------------------------------------------------------------


# -- journals: files of checksummed records, appended to ---------------------------------------------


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
