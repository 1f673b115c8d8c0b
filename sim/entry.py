"""Checksummed entries: the files that checkpoints and result caches are made of, written
atomically (a temporary file in the same folder, then ``os.replace``: an interrupted write leaves
the old file or the new one, never half of one).

An entry is plain JSON (:func:`write_json_entry`), or an ``.npz`` archive of numeric arrays plus a
JSON header member (:func:`write_npz_entry`), read member by member without numpy's pickle path
(only bool, integer and float dtypes; each member's declared size checked against its bytes
before anything is allocated). Nothing here ever unpickles. Each entry carries the key and code
version it was computed for and the sha256 of its content (the key, the version, the JSON data and
every array's name, dtype, shape and bytes). A read verifies all three and raises
:class:`EntryError` (one line: path and reason) when the file is unreadable, truncated or edited,
or belongs to another key or code version. The checksum detects corruption and edits; it is no
signature (whoever can write the file can recompute it).
"""
from __future__ import annotations

import hashlib
import io
import json
import math
import os
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

ENTRY_FORMAT = "vacfrac-entry-1"
_HEADER = "__entry__"
_ARRAY_KINDS = "biuf"  # bool, signed and unsigned integers, floats: nothing needs a pickle


def atomic_write_bytes(path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for everyone to read
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


# -- checksummed entries ---------------------------------------------------------------------------
class EntryError(ValueError):
    """A stored entry that cannot be used; ``str()`` is one line naming the file and the reason,
    ``kind`` is "unreadable", "checksum", "key" or "version"."""

    def __init__(self, path, kind, reason):
        super().__init__(f"{path}: {reason}")
        self.path, self.kind, self.reason = Path(path), kind, reason


def _canonical(obj, allow_nan) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=allow_nan).encode()


def _hash_arrays(h, arrays: dict) -> None:
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(_canonical([name, a.dtype.str, list(a.shape)], False))
        h.update(a.tobytes())


def _digest(head: dict, arrays: dict, allow_nan: bool) -> str:
    h = hashlib.sha256(_canonical(head, allow_nan))
    _hash_arrays(h, arrays)
    return h.hexdigest()


def _head(key, version, data) -> dict:
    return {"format": ENTRY_FORMAT, "key": key, "code_version": version, "data": data}


def _check_head(path, entry, key, version, arrays, allow_nan):
    if not isinstance(entry, dict) or entry.get("format") != ENTRY_FORMAT or not all(
            k in entry for k in ("key", "code_version", "sha256", "data")):
        raise EntryError(path, "unreadable", f"not a {ENTRY_FORMAT} file")
    head = _head(entry["key"], entry["code_version"], entry["data"])
    if entry["sha256"] != _digest(head, arrays, allow_nan):
        raise EntryError(path, "checksum", "content does not match its sha256 (edited or corrupted)")
    if key is not None and entry["key"] != key:
        raise EntryError(path, "key", f"written for key {entry['key']}, not {key}")
    if version is not None and entry["code_version"] != version:
        raise EntryError(path, "version", f"written by code version {entry['code_version']}, "
                                          f"this is {version}")
    return entry["data"]


def _read_bytes(path) -> bytes | None:
    path = Path(path)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise EntryError(path, "unreadable", f"cannot be read ({exc.strerror or exc})") from None


def write_json_entry(path, data, *, key, version) -> None:
    """Write ``data`` (JSON-ready: no numpy scalars; NaN and inf as Python's json writes them) as
    a checksummed JSON entry for ``key`` and ``version``, atomically."""
    head = _head(key, version, json.loads(_canonical(data, True)))
    entry = dict(head, sha256=_digest(head, {}, True))
    atomic_write_bytes(path, _canonical(entry, True))


def read_json_entry(path, *, key=None, version=None):
    """The data of the JSON entry at ``path``, verified (checksum, then ``key`` and ``version``
    unless None); None if there is no file; :class:`EntryError` otherwise."""
    raw = _read_bytes(path)
    if raw is None:
        return None
    try:
        entry = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise EntryError(path, "unreadable", f"not valid JSON ({type(exc).__name__}; truncated "
                                             f"or not a {ENTRY_FORMAT} file)") from None
    return _check_head(path, entry, key, version, {}, True)


def write_npz_entry(path, data, arrays, *, key, version) -> str:
    """Write JSON-ready ``data`` (NaN and inf allowed: the header keeps floats exactly) and numeric
    ``arrays`` (name -> ndarray of bool, int or float) as one checksummed .npz entry, atomically.
    Returns the entry's sha256 (what :func:`read_npz_entry_sha256` gives back)."""
    arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    for k, a in arrays.items():
        if k.startswith("__") or a.dtype.kind not in _ARRAY_KINDS:
            raise ValueError(f"array {k!r}: names must not start with '__', dtypes must be numeric")
    head = _head(key, version, data)  # JSON-native with string keys: it reads back the same
    body = _canonical(head, True)
    h = hashlib.sha256(body)
    _hash_arrays(h, arrays)
    # canonical(head + sha256) without a second dump: "sha256" sorts after every key of head
    header = body[:-1] + b',"sha256":"' + h.hexdigest().encode() + b'"}'
    buf = io.BytesIO()
    np.savez(buf, **arrays, **{_HEADER: np.frombuffer(header, dtype=np.uint8)})
    atomic_write_bytes(path, buf.getvalue())
    return h.hexdigest()


def _read_member(zf, info, limit):
    """One .npy member, its declared size checked against the bytes there before allocating."""
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version not in ((1, 0), (2, 0)):
            raise ValueError(f"member {info.filename}: npy format {version} is not written here")
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
            np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read(fh)
        if dtype.hasobject or dtype.kind not in _ARRAY_KINDS:
            raise ValueError(f"member {info.filename} has dtype {dtype}, not a numeric array")
        nbytes = math.prod(shape) * dtype.itemsize
        if nbytes > min(info.file_size, limit):
            raise ValueError(f"member {info.filename} declares {nbytes} bytes, holds fewer")
        a = np.frombuffer(fh.read(nbytes), dtype=dtype)
        if a.nbytes != nbytes:
            raise ValueError(f"member {info.filename} is truncated")
        return a.reshape(shape, order="F" if fortran else "C").copy()


def _load_npz(path, raw):
    """(header entry, arrays) of an .npz entry's bytes, unverified; EntryError if unreadable."""
    try:
        arrays = {}
        with zipfile.ZipFile(io.BytesIO(raw)) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    raise ValueError(f"unexpected member {info.filename}")
                arrays[info.filename[:-4]] = _read_member(zf, info, len(raw))
        header = arrays.pop(_HEADER)
        if header.dtype != np.uint8:
            raise ValueError("bad header")
        return json.loads(header.tobytes().decode("utf-8")), arrays
    except Exception as exc:  # a damaged archive fails in many ways; all mean the same here
        raise EntryError(path, "unreadable", f"not a readable {ENTRY_FORMAT} archive "
                                             f"({type(exc).__name__}: truncated or damaged)") from None


def read_npz_entry(path, *, key=None, version=None):
    """``(data, arrays)`` of the .npz entry at ``path``, verified like :func:`read_json_entry`;
    None if there is no file. No member is unpickled."""
    got = read_npz_entry_sha256(path, key=key, version=version)
    return None if got is None else got[:2]


def read_npz_entry_sha256(path, *, key=None, version=None):
    """``(data, arrays, sha256)``: :func:`read_npz_entry` and the entry's verified checksum (what
    :func:`write_npz_entry` returned), so another entry can pin this one by its sha256."""
    raw = _read_bytes(path)
    if raw is None:
        return None
    entry, arrays = _load_npz(path, raw)
    return _check_head(path, entry, key, version, arrays, True), arrays, entry["sha256"]


def entry_key(path) -> str | None:
    """The key a checksum-verified .npz entry was written for (any code version), else None."""
    try:
        raw = _read_bytes(path)
        entry, arrays = _load_npz(path, raw) if raw is not None else (None, None)
        if entry is not None:
            _check_head(path, entry, None, None, arrays, True)
            return str(entry["key"])
    except EntryError:
        pass
    return None


def read_cache_entry(path, *, key, version, say=None):
    """A cache's JSON entry at ``path`` for ``key`` and ``version``, or None: missing, or unusable
    (unreadable, truncated, edited, another key or version), which is reported in one line to
    ``say`` (default: standard error) so the caller recomputes; never half-trusted."""
    try:
        return read_json_entry(path, key=key, version=version)
    except EntryError as exc:
        msg = f"cache entry unusable, recomputing: {exc}"
        (say or (lambda m: print(m, file=sys.stderr)))(msg)
        return None
