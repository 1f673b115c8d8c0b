"""The record base of the branch study: frozen dataclasses written to JSON by ``to_json`` and read
back by ``from_json``, losslessly (``from_json(to_json(r)) == r``) and key-checked (a missing or
unknown key is a ValueError naming the record and the keys).

A subclass declares ``NESTED`` (field -> record class, or ("tuple", class) / ("dict", class) for
a tuple or a name -> record mapping of them), ``TUPLES`` (fields held as tuples, lists in JSON,
nested lists as nested tuples) and ``JSON_KEYS`` (field -> JSON key where the key is no Python
name, e.g. "from"). Non-finite floats are stored as None (JSON has no NaN), numpy numbers as
Python numbers.
"""
from __future__ import annotations

import math
from dataclasses import fields
from typing import ClassVar

import numpy as np


def plain(v):
    """``v`` as plain JSON values: records by their to_json, tuples as lists, numpy numbers as
    Python numbers, non-finite floats as None."""
    if isinstance(v, Record):
        return v.to_json()
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [plain(x) for x in v]
    return v


def tuples(v):
    """Lists as tuples, recursively (the in-memory form of a TUPLES field)."""
    if isinstance(v, (list, tuple)):
        return tuple(tuples(x) for x in v)
    return v


class Record:
    """to_json / from_json over the dataclass fields (module docstring)."""

    NESTED: ClassVar[dict] = {}
    TUPLES: ClassVar[tuple] = ()
    JSON_KEYS: ClassVar[dict] = {}

    @classmethod
    def _key(cls, name):
        return cls.JSON_KEYS.get(name, name)

    def to_json(self) -> dict:
        return {self._key(f.name): plain(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def _read(cls, name, v):
        spec = cls.NESTED.get(name)
        if v is None:
            return None
        if spec is None:
            return tuples(v) if name in cls.TUPLES else v
        if isinstance(spec, tuple) and spec[0] == "tuple":
            return tuple(spec[1].from_json(x) for x in v)
        if isinstance(spec, tuple) and spec[0] == "dict":
            return {k: spec[1].from_json(x) for k, x in v.items()}
        return spec.from_json(v)

    @classmethod
    def from_json(cls, d):
        if d is None:
            return None
        keys = {cls._key(f.name): f.name for f in fields(cls)}
        unknown, missing = sorted(set(d) - set(keys)), sorted(set(keys) - set(d))
        if unknown or missing:
            raise ValueError(f"{cls.__name__}: unknown keys {unknown}, missing keys {missing}")
        return cls(**{name: cls._read(name, d[key]) for key, name in keys.items()})
