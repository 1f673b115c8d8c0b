"""Journals: files of records appended one after the other (the checkpoints of
:mod:`sim.store.checkpoint`), each a JSON object and numeric arrays (little-endian bool, integer
and float dtypes, sizes checked against the bytes there before anything is allocated) under a
sha256 chained over the records before it: a record cut short at the end (a write interrupted by a
kill) is told from one edited, damaged or moved anywhere else. Nothing here ever unpickles.
"""
from __future__ import annotations

import hashlib
import json
import struct
from typing import NamedTuple

import numpy as np

from .files import EntryError, _short, _size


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
