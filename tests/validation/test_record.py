"""validation.record: every record of validation round-trips through JSON losslessly and
key-checked. The records are found, not listed: every module of validation is imported, and every
frozen dataclass with a ``to_json`` must be a Record; each Record gets a sample built from its
fields' types and is written, parsed as strict JSON and read back."""
import dataclasses
import importlib
import json
import pkgutil
import typing

import numpy as np
import pytest

import validation
from validation.claim import claim_row, claims_json
from validation.analysis.glide_angles import TrackAngle
from validation.record import Record, plain, record_classes

#: OtherBench is any JSON a benchmark file holds, not a record
NOT_YET = set()
NOT_RECORDS = {"OtherBench"}


def _modules():
    names = [m.name for m in pkgutil.walk_packages(validation.__path__, "validation.")]
    return [importlib.import_module(n) for n in sorted(names)]


MODULES = _modules()
RECORDS = [c for c in record_classes(MODULES)]


def test_every_serialised_dataclass_is_a_record():
    loose = [f"{m.__name__}.{c.__name__}" for m in MODULES if m.__name__ not in NOT_YET
             for c in vars(m).values()
             if isinstance(c, type) and c.__module__ == m.__name__ and dataclasses.is_dataclass(c)
             and hasattr(c, "to_json") and not issubclass(c, Record) and c.__name__ not in NOT_RECORDS]
    assert not loose, f"serialised without the record base: {loose}"
    assert len(RECORDS) > 60


#: samples the generic builder cannot make (a field whose value a property reads)
OVERRIDES = {("Tangent", "C_2222"): lambda: tuple(tuple(float(i == j) + 0.5 for j in range(4))
                                                   for i in range(4)),
             ("GlideAngles", "tracks"): lambda: {20: (_sample(TrackAngle),)}}


def _sample(cls, depth=0):
    names = vars(importlib.import_module(cls.__module__))
    hints = {f.name: eval(f.type, names) if isinstance(f.type, str) else f.type
             for f in dataclasses.fields(cls)}
    kw = {}
    for f in dataclasses.fields(cls):
        if (cls.__name__, f.name) in OVERRIDES:
            kw[f.name] = OVERRIDES[cls.__name__, f.name]()
            continue
        kw[f.name] = _value(cls, f.name, hints[f.name], depth)
    return cls(**kw)


def _value(cls, name, hint, depth):
    spec = cls.NESTED.get(name)
    key = cls.KEYED.get(name, str)
    k = key(2) if key is not str else "a"
    if spec is not None:
        if isinstance(spec, tuple) and spec[0] == "tuple":
            return (_sample(spec[1], depth + 1),)
        if isinstance(spec, tuple) and spec[0] == "dict":
            return {k: _sample(spec[1], depth + 1)}
        return _sample(spec, depth + 1)
    if name in cls.ARRAYS:
        return np.array([[0.5, 1.5]])
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    base = typing.get_origin(hint) or hint
    if base is typing.Union or (args and base not in (tuple, dict, list)):
        hint = args[0]
        base = typing.get_origin(hint) or hint
    if base is bool:
        return True
    if base is int:
        return 3
    if base is float:
        return 0.25
    if base is str:
        return "a"
    if base is dict:
        return {k: (0.5, 1.5) if name in cls.TUPLES else 1.5}
    if base is tuple or name in cls.TUPLES:
        return (0.5, 1.5)
    if base is list:
        return [0.5, 1.5]
    return {"a": 1.5}


def _same(a, b):
    if getattr(type(a), "__eq__") is object.__eq__:  # eq=False: arrays inside, compare the JSON
        return plain(a.to_json()) == plain(b.to_json())
    return a == b


@pytest.mark.parametrize("cls", RECORDS, ids=lambda c: f"{c.__module__}.{c.__name__}")
def test_round_trip(cls):
    rec = _sample(cls)
    text = json.dumps(rec.to_json(), allow_nan=False)
    back = cls.from_json(json.loads(text))
    assert type(back) is cls and _same(back, rec)
    assert back.to_json() == json.loads(text)


@pytest.mark.parametrize("cls", RECORDS, ids=lambda c: f"{c.__module__}.{c.__name__}")
def test_keys_checked(cls):
    d = json.loads(json.dumps(_sample(cls).to_json()))
    if not isinstance(d, dict) or cls.__name__ == "SweepSet":  # SweepSet: the runs are its keys
        return
    with pytest.raises(ValueError, match="unknown keys \\['zz_bogus'\\]"):
        cls.from_json(d | {"zz_bogus": 1})
    required = [f for f in dataclasses.fields(cls) if f.default is dataclasses.MISSING
                and f.default_factory is dataclasses.MISSING and f.name not in cls.SPARSE]
    for f in required[:1]:
        key = cls.JSON_KEYS.get(f.name, f.name)
        if cls.__name__ == "SceneAnalysis" and key == "reconfigurations":
            continue  # kept among the events
        with pytest.raises(ValueError, match=f"missing keys \\['{key}'\\]"):
            cls.from_json({k: v for k, v in d.items() if k != key})


def test_nan_is_written_as_null_and_read_as_none():
    from validation.analysis.records import EventValue
    from validation.layering.geometry import Layering
    rec = Layering(1.0, 0.5, float("nan"), None, np.float64(2.0), None)
    d = rec.to_json()
    assert d["displacement"] is None and type(d["ratio"]) is float
    assert Layering.from_json(d).displacement is None
    assert EventValue.from_json({"value": 0.1, "bracket": [0.05, 0.15]}).bracket == (0.05, 0.15)


def test_claims_json_is_strict_json_with_non_finite_as_null():
    """A claim row holding NaN or inf (an event not found, a failed fit) is written as null, so
    claims.json is valid JSON for every reader (json.loads with no NaN extension)."""
    text = claims_json([claim_row("c", float("nan"), None, float("inf"), -float("inf"), "new", "r")])
    row = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))[0]
    assert row["paper"] is None and row["suite"] is None and row["bracket_or_error"] is None
    assert row["claim"] == "c" and row["verdict"] == "new"
