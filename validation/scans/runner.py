"""Scans: a grid of scenes, one :func:`validation.analysis.scene.analyse_scene` per point, serial or on
a dask.distributed cluster, with every finished point kept in a store.

A SWEEP.toml (:func:`load_sweep`) names a ``base`` (a built-in scene name, or a table of Scene
fields that may itself hold ``base = NAME``), a ``[grid]`` of Scene fields to non-empty lists
(``m = [10, 20]``, ``seed = [0, 1]``; ``base`` may be a grid field too) and/or a list of
``[[scenes]]`` tables of Scene fields. The points are every scene entry (or the base alone) crossed
with every grid combination, in file order; a later table overrides an earlier one (base, then
scene entry, then grid). ``resolution`` (the bisection resolution, default 1e-4), ``name`` (names
the table, default the file's stem), ``description`` (a string) and ``[claim]`` (claims rows from
the table, :func:`validation.scans.claims.scan_claims`; ``by`` is ``name`` or a field of every
point's params) are optional. The file is read only if it is a regular file of at most 1 MB (the
scene file's reader, :func:`sim.scene.read_toml`). Every point is built as a Scene when the file
is read, so a bad value is refused (one line naming the file, the point and the field) before any
work, and so are: more than :data:`MAX_POINTS` points (counted before any is built), values nested
deeper than :data:`MAX_DEPTH`, TOML dates and times (no Scene field takes one), a grid list or
two ``[[scenes]]`` entries that repeat a value (a typo that would only duplicate rows).

Rows and params: the table has one row per point, in the sweep's order, and each row carries the
``params`` of the point that asked for it (the fields its scene entry and grid set, as the file
spells them). Points that make the same scene (``m = 8`` and ``m = 8.0``; a grid crossing that
meets itself) are computed once and each keeps its own row and params. A table's numbers depend
on the sweep alone, never on what the store held before: the only fields that do are ``wall_s``
(the analysis's run time, measured when the point was computed and kept by the store) and the
record's ``n_computed``/``n_reused`` (what this run did).

The store (:class:`PointStore`) holds one checksummed JSON entry per scene and resolution
(:mod:`sim.entry`: written atomically, sha256, scene key and code version), next to the analysis
cache of ``analyse_scene``. An entry holds the scene's results only (no params: it is keyed by the
scene, whichever scan asked), and is type-checked after its checksum. A point whose entry reads
back is reused and never recomputed; a damaged entry is reported and recomputed. Workers write
each entry the moment their point finishes and the client writes it again on receipt (same point,
same physics, one atomic rename each), so a scan killed at any moment reruns without recomputing a
finished point, and two scans on one store never see half an entry.

Tables: NAME.csv and NAME.json (and NAME-claims.csv, .json) in the store's ``scan`` folder (the
store's latest table of that name) and in an output folder (``vacfrac sweep --out``), which
:func:`table_folder_conflict` checks: it must not hold a vacfrac run, nor those files of another
sweep (another name's files are left alone). The JSON written is always valid JSON (no NaN or
Infinity tokens: a non-finite number would be written as null, meaning "not a finite number";
the checks above keep every stored number finite).

:func:`run_scan` runs the same task function, :func:`compute_point`, either in this process or on
a ``distributed.Client``; the table's numbers are bit-identical either way (each point is one
deterministic analysis; only ``wall_s`` is a measurement).
"""
from __future__ import annotations

import csv
import datetime
import io
import itertools
import json
import math
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path

from sim.entry import EntryError, read_json_entry, read_regular, write_json_entry
from sim.scene import NAME_RE, Scene, read_toml, scene_from_dict
from sim.store import RUN_FILES, atomic_write_text, json_safe, safe_filename
from sim.version import code_version

from ..vocabulary import DEFAULT_RESOLUTION, EVENT_KEYS, check_resolution
from ..analysis.records import EventValue
from ..record import Record

SWEEP_KEYS = ("name", "description", "base", "resolution", "grid", "scenes", "claim")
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
#: A table record read back from an output folder (to tell this sweep's from another's) is at
#: most this large: a row is ~0.6 kB, so MAX_POINTS rows are ~6 MB.
MAX_RECORD_BYTES = 64 << 20
#: Tasks a cluster retries after an exception in them (a worker that dies is retried by the
#: scheduler itself, up to its ``allowed-failures``).
RETRIES = 2


# -- the SWEEP.toml ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Point:
    """One point of a scan: ``params`` (the fields set by the scene entry and the grid, JSON-ready,
    in file order) and the Scene they make."""

    params: dict
    scene: Scene


@dataclass(frozen=True)
class Sweep:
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


def sweep_from_dict(data: dict, name: str = "sweep") -> Sweep:
    """The sweep a parsed SWEEP.toml describes (see the module docstring); ValueError (one line
    naming the key or point) on anything it cannot run."""
    if not isinstance(data, dict):
        raise ValueError(f"a sweep is a table of keys {list(SWEEP_KEYS)}, got {_toml_type(data)}")
    _check_values(data)
    unknown = sorted(set(data) - set(SWEEP_KEYS))
    if unknown:
        raise ValueError(f"unknown key(s) {unknown}; valid: {list(SWEEP_KEYS)}")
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
    return Sweep(name=name, points=tuple(points), resolution=float(res), description=desc,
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


def load_sweep(path) -> Sweep:
    """Read and check a SWEEP.toml; ValueError (one line naming PATH) if it is unusable."""
    path = Path(path)
    data = read_toml(path, "sweep file", "give a SWEEP.toml (see scans/*.toml)")
    try:
        return sweep_from_dict(data, name=safe_filename(path.stem, "sweep"))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# -- the table -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class PointResult(Record):
    """One row of a scan's table. Events as validation.analysis.records.EventValue (value and
    bracket (lo, hi) in strain; written as ``vacfrac validate --json`` gives them), or None when
    not seen; ``wall_s`` is the analysis's own run time when it was computed (a reused point keeps
    it). ``to_json``: every field (the store's entry and a row of the table's file)."""

    NESTED = {k: EventValue for k in EVENT_KEYS}

    params: dict
    name: str
    scene_key: str
    code_version: str
    resolution: float
    eps_symmetry_break: EventValue | None
    eps_split: EventValue | None
    eps_vanish: EventValue | None
    wall_s: float

    def event(self, key: str) -> EventValue | None:
        """The event ``key`` (one of EVENT_KEYS)."""
        return getattr(self, key)

    def summary(self) -> dict:
        """The row as ``vacfrac sweep --json`` prints it: params, scene key, events, wall_s."""
        d = self.to_json()
        return {"params": d["params"], "scene_key": d["scene_key"],
                **{k: d[k] for k in EVENT_KEYS}, "wall_s": d["wall_s"]}

    def physics(self) -> dict:
        """Everything but the measured time: what a cluster and a serial run agree on, bit for bit."""
        d = self.to_json()
        d.pop("wall_s")
        return d


@dataclass(frozen=True)
class ScanTable(Record):
    """A scan's rows in the sweep's point order, and how many points ran or came from the store.
    ``to_json``: the table's file NAME.json (read back by ``from_json``)."""

    NESTED = {"rows": ("tuple", PointResult)}

    name: str
    rows: tuple
    n_computed: int
    n_reused: int

    def summary(self) -> dict:
        """The table as ``vacfrac sweep --json`` prints it: the rows' summaries and the counts."""
        return {"rows": [r.summary() for r in self.rows], "n_computed": self.n_computed,
                "n_reused": self.n_reused}

    def to_csv(self) -> str:
        """One line per point: the name, the params (JSON text for lists), the scene key, each
        event's value and bracket (floats written exactly, empty when not seen), wall_s, the code
        version."""
        pkeys = list(dict.fromkeys(k for r in self.rows for k in r.params))
        cols = (["name"] + pkeys + ["scene_key"]
                + [f"{e}{s}" for e in EVENT_KEYS for s in ("", "_lo", "_hi")]
                + ["wall_s", "code_version"])
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in self.rows:
            line = [r.name] + [_cell(r.params.get(k)) for k in pkeys] + [r.scene_key]
            for e in EVENT_KEYS:
                ev = r.event(e)
                line += ["", "", ""] if ev is None else [repr(ev.value), *map(repr, ev.bracket)]
            w.writerow(line + [repr(r.wall_s), r.code_version])
        return buf.getvalue()


def _cell(v):
    if v is None:
        return ""
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)


# -- the store -----------------------------------------------------------------------------------
class PointStore:
    """The scan entries of a store folder: ``DIR/scan/points/<scene key>-r<resolution>.json``, one
    checksummed entry (sim.entry) per point for the current code version; tables go to
    ``DIR/scan/<name>.csv``. The analysis cache of ``analyse_scene`` is ``DIR`` itself."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.points = self.folder / "scan" / "points"

    def key(self, scene: Scene, resolution: float) -> str:
        return f"{scene.key()}-r{resolution:g}"

    def path(self, scene: Scene, resolution: float) -> Path:
        return self.points / f"{self.key(scene, resolution)}-{code_version()}.json"

    def load(self, scene: Scene, resolution: float) -> PointResult | None:
        """The stored results of ``scene`` as a row with empty params (the caller's point gives
        them: an entry of an older version may hold the params of whichever scan wrote it, never
        read), or None if there is none; EntryError if the entry is damaged or not a point entry
        of this scene and resolution (every field type-checked after the checksum)."""
        path = self.path(scene, resolution)
        data = read_json_entry(path, key=self.key(scene, resolution), version=code_version())
        if data is None:
            return None
        why = _entry_problem(data, scene, resolution)
        if why:
            raise EntryError(path, "unreadable", f"not a scan point entry of this scene ({why})")
        return PointResult.from_json({**data, "params": {}})

    def save(self, row: PointResult, scene: Scene) -> None:
        """Store ``row``'s results for ``scene`` (everything but its params)."""
        entry = row.to_json()
        del entry["params"]
        write_json_entry(self.path(scene, row.resolution), json_safe(entry),
                         key=self.key(scene, row.resolution), version=row.code_version)

    def write_table(self, table: ScanTable, claims=None, folder=None) -> Path:
        """NAME.csv and NAME.json (and NAME-claims.csv, .json with ``claims`` rows) in the store's
        scan folder or ``folder``; returns the CSV's path."""
        from ..paper.claims import claims_csv
        out = Path(folder) if folder is not None else self.folder / "scan"
        atomic_write_text(out / f"{table.name}.json", json_text(table.to_json(), indent=1))
        if claims is not None:
            atomic_write_text(out / f"{table.name}-claims.csv", claims_csv(claims))
            atomic_write_text(out / f"{table.name}-claims.json", json_text(claims, indent=1))
        atomic_write_text(out / f"{table.name}.csv", table.to_csv())
        return out / f"{table.name}.csv"


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _entry_problem(d, scene: Scene, resolution: float) -> str | None:
    """What is wrong with the data of a point entry (after its checksum), or None."""
    want = {f.name for f in fields(PointResult)} - {"params"}
    if not isinstance(d, dict) or not want <= set(d) <= want | {"params"}:
        return f"fields {sorted(d) if isinstance(d, dict) else _toml_type(d)}, not {sorted(want)}"
    if (d["name"], d["scene_key"], d["resolution"]) != (scene.name, scene.key(), resolution):
        return "another scene's or resolution's results"
    if not isinstance(d["code_version"], str) or not _finite(d["wall_s"]) or d["wall_s"] < 0:
        return "code_version or wall_s"
    for k in EVENT_KEYS:
        ev = d[k]
        if ev is None:
            continue
        if not (isinstance(ev, dict) and set(ev) == {"value", "bracket"}
                and isinstance(ev["bracket"], list) and len(ev["bracket"]) == 2
                and all(map(_finite, [ev["value"], *ev["bracket"]]))
                and ev["bracket"][0] <= ev["value"] <= ev["bracket"][1]):
            return f"{k} is not a finite value inside its [lo, hi] bracket"
    return None


def json_text(obj, indent=None) -> str:
    """``obj`` as JSON text that is always valid JSON: numpy scalars as numbers, a non-finite
    float as null (``json_safe``), and ``allow_nan=False`` to prove it."""
    return json.dumps(json_safe(obj), indent=indent, allow_nan=False)


TABLE_FILES = ("{}.csv", "{}.json", "{}-claims.csv", "{}-claims.json")


def _same_sweep(raw: bytes, sweep: Sweep) -> bool:
    """Whether ``raw`` is the record (NAME.json) of a table of ``sweep``: its name, and each row's
    scene key and resolution in order. The code version may differ (a rerun after a code change
    replaces its own table) and so may the params: they label the scenes (m = 8 or 8.0), and
    tables written before the params were the point's own may hold another scan's."""
    try:
        rec = json.loads(raw.decode("utf-8"))
        rows = [(r["scene_key"], r["resolution"]) for r in rec["rows"]]
        return rec["name"] == sweep.name and rows == [(p.scene.key(), sweep.resolution)
                                                      for p in sweep.points]
    except (ValueError, TypeError, KeyError, RecursionError):
        return False


def table_folder_conflict(folder, sweep: Sweep) -> str | None:
    """Why ``folder`` cannot take ``sweep``'s table (NAME.csv, NAME.json, NAME-claims.csv, .json)
    without being told to replace what is there, or None: it holds a vacfrac run (its files, or a
    run in progress), or one of those files and NAME.json is not a table of this very sweep (same
    name, and the same scenes in the same order: then the files are this sweep's, and are
    rewritten).
    Other files are left alone."""
    folder = Path(folder)
    if not folder.is_dir():
        return None
    there = [n for n in (t.format(sweep.name) for t in TABLE_FILES)
             if (folder / n).exists() or (folder / n).is_symlink()]
    record = folder / f"{sweep.name}.json"
    try:  # first: a sweep named "summary" or "steps" has files that look like a run's
        if there and _same_sweep(read_regular(record, MAX_RECORD_BYTES, "table"), sweep):
            return None
    except ValueError:
        pass
    run = [n for n in RUN_FILES if (folder / n).exists() or (folder / n).is_symlink()]
    if run:
        return f"{folder} holds a vacfrac run's files ({', '.join(run)})"
    if not there:
        return None
    return (f"{folder} holds {', '.join(there)}, and {record.name} is not a table of this sweep "
            f"(another sweep named {sweep.name}, or other files)")


# -- one point -----------------------------------------------------------------------------------
def _event(ev):
    """A row's event from an analysis's event: its value and bracket only, as floats."""
    return None if ev is None else EventValue(float(ev.value), tuple(float(x) for x in ev.bracket))


def compute_point(point: Point, resolution: float, store, version: str, force: bool = False):
    """The task of one point: its analysis (``analyse_scene``, cached in ``store``), the row, and
    the row's entry written to ``store``. Returns ``(row, computed)``, computed = the sweep ran
    here (not read from the analysis cache). Refuses to run under another code version than the
    client's ``version`` (a cluster must run one code). The entry is written here so that it
    survives the client; a worker that cannot reach the store leaves that to the client."""
    from ..analysis.scene import analyse_scene
    if code_version() != version:
        raise RuntimeError(f"this worker runs code version {code_version()}, the scan {version}: "
                           f"start the workers from the same source")
    ran = []
    t0 = time.perf_counter()
    res = analyse_scene(point.scene, resolution=resolution, cache_dir=store, force=force,
                        progress=lambda _state: ran.append(1))
    wall = None if res.timing is None else res.timing.total_s
    row = PointResult(params=point.params, name=point.scene.name, scene_key=point.scene.key(),
                      code_version=version, resolution=resolution,
                      **{k: _event(getattr(res, k)) for k in EVENT_KEYS},
                      wall_s=float(time.perf_counter() - t0 if wall is None else wall))
    try:
        PointStore(store).save(row, point.scene)
    except OSError:
        pass
    return row, bool(ran)


# -- the scan ------------------------------------------------------------------------------------
class ScanError(RuntimeError):
    """Some points failed (after retries); the others are stored. ``str()`` lists them."""


def run_scan(sweep: Sweep, store, *, client=None, force=False, retries=RETRIES, progress=None,
             warn=None) -> ScanTable:
    """Every point of ``sweep`` not already in ``store``, computed by :func:`compute_point` in this
    process (``client=None``) or on ``client`` (a ``distributed.Client``); the table.

    ``force``: recompute every point. ``progress(done, total, point)``: called as each distinct
    point is reused or finishes. ``warn(text)``: told of each damaged entry (recomputed).
    Points that make one scene (same scene key) run once; each keeps its own row, with its own
    params (a row's params are always its point's, never a stored entry's). Raises
    :class:`ScanError` naming the points that failed, after the others are stored.
    """
    store = Path(store)
    pstore = PointStore(store)
    version = code_version()
    res = sweep.resolution
    unique = {}
    for p in sweep.points:
        unique.setdefault(p.scene.key(), p)
    done, todo = {}, []
    for key, p in unique.items():
        try:
            row = None if force else pstore.load(p.scene, res)
        except EntryError as exc:
            if warn is not None:
                warn(f"{exc}; recomputing that point")
            todo.append((key, p, True))
            continue
        if row is None:
            todo.append((key, p, force))
        else:
            done[key] = (row, False)
    total = len(unique)
    if progress is not None:
        progress(len(done), total, None)
    failed = {}

    def finish(key, p, row, computed):
        pstore.save(row, p.scene)  # again on the client: the worker may not see this store
        done[key] = (row, computed)
        if progress is not None:
            progress(len(done), total, p)

    if client is None:
        for key, p, f in todo:
            try:
                row, computed = compute_point(p, res, str(store), version, f)
            except Exception as exc:  # noqa: BLE001 -- reported with the point, the scan goes on
                failed[key] = f"{type(exc).__name__}: {exc}"
                continue
            finish(key, p, row, computed)
    else:
        from distributed import as_completed
        futs = {}
        for key, p, f in sorted(todo, key=lambda t: -t[1].scene.n_particles):
            fut = client.submit(compute_point, p, res, str(store), version, f, retries=retries,
                                key=f"vacfrac-point-{pstore.key(p.scene, res)}-{version}",
                                priority=p.scene.n_particles, pure=False)
            futs[fut] = (key, p)
        # the results are gathered by the client's event loop, not by fut.result() here: this
        # thread only waits in as_completed (plain Python), where a Ctrl-C is safe to raise (one
        # inside distributed.utils.sync, just begun, makes dask log a NameError traceback)
        for fut, got in as_completed(list(futs), with_results=True, raise_errors=False):
            key, p = futs[fut]
            if fut.status == "error" or isinstance(got, BaseException):  # (type, exc, tb) or a
                exc = got if isinstance(got, BaseException) else got[1]  # CancelledError
                failed[key] = f"{type(exc).__name__}: {exc}"
                continue
            finish(key, p, *got)
    if failed:
        why = {}
        for k, e in failed.items():
            why.setdefault(e, []).append(json.dumps(unique[k].params) if unique[k].params else unique[k].scene.name)
        text = "; ".join(f"{e} ({len(ps)}: {', '.join(ps[:3])}{', ...' if len(ps) > 3 else ''})"
                         for e, ps in why.items())
        raise ScanError(f"{len(failed)} of {total} points failed: {text}; the {len(done)} finished "
                        f"points are stored")
    rows = tuple(replace(done[p.scene.key()][0], params=p.params) for p in sweep.points)
    n_comp = sum(1 for row, c in done.values() if c)
    return ScanTable(name=sweep.name, rows=rows, n_computed=n_comp, n_reused=total - n_comp)

