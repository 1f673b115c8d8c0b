"""The record base of validation: frozen dataclasses, read by attribute, written to JSON by
``to_json`` and read back by ``from_json``.

The round trip is lossless, ``from_json(to_json(r)) == r`` (JSON has no NaN: a non-finite float
is written as None and read back as None) and key-checked: ``from_json`` refuses, with a
ValueError naming the record and the keys, a key that is no field and a missing key of a field
without a default (a field with a default may be missing: files written before it existed).

A subclass says how its fields are held where that is not plain JSON:

- ``NESTED``: field -> record class (a record), ``("tuple", cls)`` (a tuple of records),
  ``("dict", cls)`` (name -> record); None stays None. ``to_json`` writes records by their own
  ``to_json``.
- ``TUPLES``: fields held as tuples (JSON lists; nested lists as nested tuples; in a mapping, its
  values).
- ``ARRAYS``: fields held as float numpy arrays (JSON nested lists); such a record is compared by
  its JSON (``eq=False``).
- ``KEYED``: field -> the type of a mapping's keys (int or float), written as strings (JSON
  keys are strings) and read back as that type.
- ``JSON_KEYS``: field -> JSON key, where the key is no Python name (``"from"``).
- ``SPARSE``: fields left out of the JSON when they are None (keys a file holds only sometimes).
- ``DERIVED``: properties written beside the fields, for the readers of the file; not read back
  (the property recomputes them), but a file may hold them.

Non-finite floats are written as None, numpy numbers as Python numbers, tuples as lists.
"""
from __future__ import annotations

import json
from dataclasses import MISSING, fields
from pathlib import Path
from typing import ClassVar

import numpy as np

from sim.store.entry import JSON_ENTRY_MAX_BYTES
from sim.store.files import atomic_write_text, read_regular
from sim.store.files import json_safe


#: ``v`` as plain JSON values, recursively: records by their ``to_json``, tuples and arrays as
#: lists, numpy numbers as Python numbers, non-finite floats as None (sim.store.files.json_safe)
plain = json_safe


def tuples(v):
    """Lists as tuples, recursively, also as the values of a mapping (the in-memory form of a
    TUPLES field)."""
    if isinstance(v, (list, tuple)):
        return tuple(tuples(x) for x in v)
    if isinstance(v, dict):
        return {k: tuples(x) for k, x in v.items()}
    return v


class Record:
    """``to_json`` / ``from_json`` over the dataclass fields (module docstring)."""

    NESTED: ClassVar[dict] = {}
    TUPLES: ClassVar[tuple] = ()
    ARRAYS: ClassVar[tuple] = ()
    KEYED: ClassVar[dict] = {}
    JSON_KEYS: ClassVar[dict] = {}
    SPARSE: ClassVar[tuple] = ()
    DERIVED: ClassVar[tuple] = ()

    @classmethod
    def _key(cls, name: str) -> str:
        return cls.JSON_KEYS.get(name, name)

    def to_json(self) -> dict:
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if not (v is None and f.name in self.SPARSE):
                if f.name in self.KEYED and v is not None:
                    v = {str(k): x for k, x in v.items()}
                out[self._key(f.name)] = plain(v)
        for name in self.DERIVED:
            out[name] = plain(getattr(self, name))
        return out

    @classmethod
    def _read(cls, name: str, v):
        """The in-memory value of field ``name`` from its JSON value ``v``."""
        if v is None:
            return None
        if name in cls.KEYED:
            v = {cls.KEYED[name](k): x for k, x in v.items()}
        spec = cls.NESTED.get(name)
        if spec is None:
            if name in cls.ARRAYS:
                return np.asarray(v, dtype=float)
            return tuples(v) if name in cls.TUPLES else v
        if isinstance(spec, tuple) and spec[0] == "tuple":
            return tuple(spec[1].from_json(x) for x in v)
        if isinstance(spec, tuple) and spec[0] == "dict":
            return {k: spec[1].from_json(x) for k, x in v.items()}
        return spec.from_json(v)

    @classmethod
    def from_json(cls, d):
        """The record of ``d`` (a JSON object as ``to_json`` writes it), or None for None."""
        if d is None:
            return None
        if not isinstance(d, dict):
            raise ValueError(f"{cls.__name__}: a JSON object expected, got {type(d).__name__}")
        keys = {cls._key(f.name): f for f in fields(cls)}
        unknown = sorted(set(d) - set(keys) - set(cls.DERIVED))
        missing = sorted(k for k, f in keys.items() if k not in d and f.name not in cls.SPARSE
                         and f.default is MISSING and f.default_factory is MISSING)
        if unknown or missing:
            raise ValueError(f"{cls.__name__}: unknown keys {unknown}, missing keys {missing}")
        return cls(**{f.name: cls._read(f.name, d[k]) for k, f in keys.items() if k in d})


def record_classes(modules) -> list:
    """Every Record subclass defined in ``modules`` (module objects), in definition order."""
    out = []
    for mod in modules:
        for v in vars(mod).values():
            if (isinstance(v, type) and issubclass(v, Record) and v is not Record
                    and v.__module__ == mod.__name__):
                out.append(v)
    return out


def json_text(obj, indent=None) -> str:
    """``obj`` (records, or plain values) as JSON text that is always valid JSON: records by their
    JSON, numpy scalars as numbers, a non-finite float as null (``plain``), and
    ``allow_nan=False`` to prove it."""
    return json.dumps(plain(obj), indent=indent, allow_nan=False)


def write_json(path, data, indent=1) -> None:
    """``data`` (a record, a list of them, or plain values) as :func:`json_text` in ``path``,
    written atomically, with a final newline."""
    atomic_write_text(Path(path), json_text(data, indent) + "\n")


def read_json(path, cap: int = JSON_ENTRY_MAX_BYTES):
    """The parsed JSON of ``path`` (a regular file of at most ``cap`` bytes), or None when there
    is no such file; ValueError naming the file when it cannot be read."""
    raw = read_regular(path, cap, "result file", missing_ok=True)
    if raw is None:
        return None
    try:
        return json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a JSON result file ({exc})") from None
