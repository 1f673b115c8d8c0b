"""The scan files (SWEEP.toml): a grid of scenes, read and checked whole before any work.

A SWEEP.toml (:func:`load_scan`) names a ``base`` (a built-in scene name, or a table of Scene
fields that may itself hold ``base = NAME``), a ``[grid]`` of Scene fields to non-empty lists
(``m = [10, 20]``, ``seed = [0, 1]``; ``base`` may be a grid field too) and/or a list of
``[[scenes]]`` tables of Scene fields. The points are every scene entry (or the base alone) crossed
with every grid combination, in file order; a later table overrides an earlier one (base, then
scene entry, then grid). ``resolution`` (the bisection resolution, default 1e-4), ``name`` (names
the table, default the file's stem), ``description`` (a string) and ``[claim]`` (claims rows from
the table, :func:`validation.scans.claims.scan_claims`; ``by`` is ``name`` or a field of every
point's params) are optional. The file is read only if it is a regular file of at most 1 MB (the
scene file's reader, :func:`sim.scene_file.read_toml`). Every point is built as a Scene when the file
is read, so a bad value is refused (one line naming the file, the point and the field) before any
work, and so are: more than :data:`MAX_POINTS` points (counted before any is built), values nested
deeper than :data:`MAX_DEPTH`, TOML dates and times (no Scene field takes one), a grid list or
two ``[[scenes]]`` entries that repeat a value (a typo that would only duplicate rows).
"""
from __future__ import annotations

import datetime
import itertools
import json
import math
from dataclasses import dataclass, fields
from pathlib import Path

from sim.scene import NAME_RE, Scene
from sim.scene_file import read_toml, scene_from_dict
from sim.store.run_folder import safe_filename

from ..vocabulary import DEFAULT_RESOLUTION, EVENT_KEYS, check_resolution

SCAN_KEYS = ("name", "description", "base", "resolution", "grid", "scenes", "claim")
#: The ``[claim]`` table of a SWEEP.toml: the arguments of :func:`validation.scans.claims.scan_claims`.
CLAIM_KEYS = ("claim", "paper", "key", "also", "by")
SCENE_FIELDS = tuple(f.name for f in fields(Scene))
#: Points per sweep, at most (counted before any is built): a point is one scene's whole
#: quasi-static sweep and bisection, a median 3.6 s at m = 20 (scans/results/orientations.json),
#: so 10^4 points is ~10 h of one core already and loads in ~0.4 s; a larger study is several
#: sweeps, a table each. (Unbounded, 10^6 points took 35 s and 840 MB just to load.)
MAX_POINTS = 10 ** 4
#: Containers nested deeper than this in a SWEEP.toml are refused: the deepest a sweep needs is 5
#: (the file, [grid], the list of vacancy lists, a vacancy list, a [row, index] pair).
MAX_DEPTH = 8

@dataclass(frozen=True)
class Point:
    """One point of a scan: ``params`` (the fields set by the scene entry and the grid, JSON-ready,
    in file order) and the Scene they make."""

    params: dict
    scene: Scene


@dataclass(frozen=True)
class Scan:
    """A scan file read and checked: its name (its table's), the points in file order, the
    bisection resolution, the description and the ``[claim]`` table (None without one)."""

    name: str
    points: tuple
    resolution: float = DEFAULT_RESOLUTION
    description: str = ""
    claim: dict | None = None


def _fields_table(where, table):
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table of Scene fields, got {table!r}")
    unknown = sorted(set(table) - set(SCENE_FIELDS) - {"base"})
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; valid: ['base'] + {sorted(SCENE_FIELDS)}")
    return dict(table)


def _toml_type(v) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "true/false", int: "an integer",
            float: "a number"}.get(type(v), type(v).__name__)


def _check_values(data: dict) -> None:
    """Refuse (ValueError naming the key) a TOML date or time anywhere in the file (no Scene field
    takes one) and containers nested deeper than MAX_DEPTH. Iterative: any depth is safe."""
    stack = [("the file", data, 1)]
    while stack:
        where, v, depth = stack.pop()
        if isinstance(v, (dict, list)):
            if depth > MAX_DEPTH:
                raise ValueError(f"{where}: nested more than {MAX_DEPTH} deep; a sweep's values are "
                                 f"numbers, strings, true/false and lists of [row, index] pairs")
            top = where == "the file"
            for k, x in reversed(list(v.items() if isinstance(v, dict) else enumerate(v))):
                sub = (k if top else f"{where}.{k}") if isinstance(v, dict) else f"{where}[{k}]"
                stack.append((sub, x, depth + 1))  # reversed: the first offender is named
        elif isinstance(v, (datetime.date, datetime.time)):  # a datetime is a date
            raise ValueError(f"{where}: {v.isoformat()} is a TOML date or time; no Scene field "
                             f"takes one")


def _no_repeats(where, values) -> None:
    """Refuse a list that gives one value twice (as the file spells it: 8 and 8.0 differ)."""
    seen = {}
    for i, v in enumerate(values):
        text = json.dumps(v, sort_keys=True)
        if text in seen:
            raise ValueError(f"{where} gives {text[:80]} twice (entries {seen[text] + 1} and "
                             f"{i + 1}): give each once")
        seen[text] = i


def scan_from_dict(data: dict, name: str = "sweep") -> Scan:
    """The sweep a parsed SWEEP.toml describes (see the module docstring); ValueError (one line
    naming the key or point) on anything it cannot run."""
    if not isinstance(data, dict):
        raise ValueError(f"a sweep is a table of keys {list(SCAN_KEYS)}, got {_toml_type(data)}")
    _check_values(data)
    unknown = sorted(set(data) - set(SCAN_KEYS))
    if unknown:
        raise ValueError(f"unknown key(s) {unknown}; valid: {list(SCAN_KEYS)}")
    name = data.get("name", name)
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        raise ValueError(f"name must be 1 to 64 characters from A-Z a-z 0-9 . _ + - starting with a "
                         f"letter or digit (it names the table's files), got {name!r}")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise ValueError(f"description must be a string, got {_toml_type(desc)}")
    base = data.get("base", {})
    base = {"base": base} if isinstance(base, str) else _fields_table("base", base)
    res = check_resolution(data.get("resolution", DEFAULT_RESOLUTION))
    grid = _fields_table("grid", data.get("grid", {}))
    for k, v in grid.items():
        if not isinstance(v, list):
            raise ValueError(f"grid.{k} must be a list of values, got {v!r}")
        if not v:
            raise ValueError(f"grid.{k} is an empty list: give at least one value")
        _no_repeats(f"grid.{k}", v)
    entries = data.get("scenes", [{}])
    if not isinstance(entries, list) or not entries:
        raise ValueError("scenes must be a non-empty list of [[scenes]] tables")
    entries = [_fields_table(f"scenes[{i}]", e) for i, e in enumerate(entries)]
    _no_repeats("[[scenes]]", entries)
    if not base and entries == [{}] and not grid:
        raise ValueError("nothing to scan: give a base (a built-in scene or a table of Scene "
                         "fields), a [grid] or [[scenes]]")
    n_points = len(entries) * math.prod(len(v) for v in grid.values())
    if n_points > MAX_POINTS:
        sizes = " x ".join([f"{len(entries)} [[scenes]]"] * (len(entries) > 1)
                           + [f"{len(v)} {k}" for k, v in grid.items()])
        raise ValueError(f"{n_points} points ({sizes}): a sweep has at most {MAX_POINTS} points "
                         f"(each is a whole sweep and bisection of its scene); split it into "
                         f"several sweeps")
    points = []
    for entry in entries:
        for combo in itertools.product(*grid.values()):
            params = dict(entry) | dict(zip(grid, combo))
            try:
                scene = scene_from_dict(base | params)
                scene.check_memory()
            except (ValueError, TypeError) as exc:
                shown = ", ".join(f"{k} = {json.dumps(v)}" for k, v in params.items())
                raise ValueError(f"point {len(points) + 1} ({shown or 'the base'}): {exc}") from None
            points.append(Point(params, scene))
    return Scan(name=name, points=tuple(points), resolution=float(res), description=desc,
                 claim=_claim_table(data.get("claim"), points))


def _claim_table(claim, points):
    """The ``[claim]`` table checked: ``claim`` (its text), optional ``paper`` (a strain), ``key``
    and ``also`` (events of a row), ``by`` (``name`` or a field of every point's params, to group
    the rows by)."""
    if claim is None:
        return None
    if not isinstance(claim, dict):
        raise ValueError(f"claim must be a table, got {claim!r}")
    unknown = sorted(set(claim) - set(CLAIM_KEYS))
    if unknown:
        raise ValueError(f"claim: unknown key(s) {unknown}; valid: {list(CLAIM_KEYS)}")
    if not isinstance(claim.get("claim"), str):
        raise ValueError("claim.claim must be the claim's text")
    paper = claim.get("paper")
    if paper is not None and (isinstance(paper, bool) or not isinstance(paper, (int, float))
                              or not 0 < paper < 1):
        raise ValueError(f"claim.paper must be a strain in (0, 1), got {paper!r}")
    for k in ("key", "also"):
        if k in claim and claim[k] not in EVENT_KEYS:
            raise ValueError(f"claim.{k} must be one of {EVENT_KEYS}, got {claim[k]!r}")
    by = claim.get("by", "name")
    valid = ["name"] + [k for k in points[0].params if all(k in p.params for p in points)]
    if by not in valid:
        raise ValueError(f"claim.by = {json.dumps(by)[:80]} is not a field of every point's params; "
                         f"valid: {valid}")
    return dict(claim)


def load_scan(path) -> Scan:
    """Read and check a SWEEP.toml; ValueError (one line naming PATH) if it is unusable."""
    path = Path(path)
    data = read_toml(path, "sweep file", "give a SWEEP.toml (see scans/*.toml)")
    try:
        return scan_from_dict(data, name=safe_filename(path.stem, "sweep"))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
