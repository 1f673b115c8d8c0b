"""Scans: a grid of scenes, one :func:`validation.analysis.analyse_scene` per point, serial or on
a dask.distributed cluster, with every finished point kept in a store.

A SWEEP.toml (:func:`load_sweep`) names a ``base`` (a built-in scene name, or a table of Scene
fields that may itself hold ``base = NAME``), a ``[grid]`` of Scene fields to non-empty lists
(``m = [10, 20]``, ``seed = [0, 1]``; ``base`` may be a grid field too) and/or a list of
``[[scenes]]`` tables of Scene fields. The points are every scene entry (or the base alone) crossed
with every grid combination, in file order; a later table overrides an earlier one (base, then
scene entry, then grid). ``resolution`` (the bisection resolution, default 1e-4), ``name`` (names
the table, default the file's stem) and ``description`` are optional. Every point is built as a
Scene when the file is read, so a bad value is refused (one line naming the file, the point and
the field) before any work.

The store (:class:`PointStore`) holds one checksummed JSON entry per point (:mod:`sim.entry`:
written atomically, sha256, scene key and code version), next to the analysis cache of
``analyse_scene``. A point whose entry reads back is reused and never recomputed; a damaged entry
is reported and recomputed. Workers write each entry the moment their point finishes and the
client writes it again on receipt (same point, same physics, one atomic rename each), so a scan
killed at any moment reruns without recomputing a finished point, and two scans on one store
never see half an entry.

:func:`run_scan` runs the same task function, :func:`compute_point`, either in this process or on
a ``distributed.Client``; the table's numbers are bit-identical either way (each point is one
deterministic analysis; only ``wall_s`` is a measurement).
"""
from __future__ import annotations

import csv
import io
import itertools
import json
import time
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

from sim.entry import EntryError, read_json_entry, write_json_entry
from sim.scene import NAME_RE, Scene, scene_from_dict
from sim.store import atomic_write_text, json_safe, safe_filename
from sim.version import code_version

from .resolution import DEFAULT_RESOLUTION, check_resolution
from .scene_analysis import EventValue

#: The events of a table row, as ``vacfrac validate --json`` names them.
EVENT_KEYS = ("eps_symmetry_break", "eps_split", "eps_vanish")
SWEEP_KEYS = ("name", "description", "base", "resolution", "grid", "scenes", "claim")
#: The ``[claim]`` table of a SWEEP.toml: the arguments of :func:`validation.scan_claims.scan_claims`.
CLAIM_KEYS = ("claim", "paper", "key", "also", "by")
SCENE_FIELDS = tuple(f.name for f in fields(Scene))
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


def _json_value(v):
    return [_json_value(x) for x in v] if isinstance(v, (list, tuple)) else v




def sweep_from_dict(data: dict, name: str = "sweep") -> Sweep:
    """The sweep a parsed SWEEP.toml describes (see the module docstring); ValueError (one line
    naming the key or point) on anything it cannot run."""
    unknown = sorted(set(data) - set(SWEEP_KEYS))
    if unknown:
        raise ValueError(f"unknown key(s) {unknown}; valid: {list(SWEEP_KEYS)}")
    name = data.get("name", name)
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        raise ValueError(f"name must be 1 to 64 characters from A-Z a-z 0-9 . _ + - starting with a "
                         f"letter or digit (it names the table's files), got {name!r}")
    base = data.get("base", {})
    base = {"base": base} if isinstance(base, str) else _fields_table("base", base)
    res = check_resolution(data.get("resolution", DEFAULT_RESOLUTION))
    grid = _fields_table("grid", data.get("grid", {}))
    for k, v in grid.items():
        if not isinstance(v, list):
            raise ValueError(f"grid.{k} must be a list of values, got {v!r}")
        if not v:
            raise ValueError(f"grid.{k} is an empty list: give at least one value")
    entries = data.get("scenes", [{}])
    if not isinstance(entries, list) or not entries:
        raise ValueError("scenes must be a non-empty list of [[scenes]] tables")
    entries = [_fields_table(f"scenes[{i}]", e) for i, e in enumerate(entries)]
    if not base and entries == [{}] and not grid:
        raise ValueError("nothing to scan: give a base (a built-in scene or a table of Scene "
                         "fields), a [grid] or [[scenes]]")
    points = []
    for entry in entries:
        for combo in itertools.product(*grid.values()):
            over = dict(entry) | dict(zip(grid, combo))
            params = {k: _json_value(v) for k, v in over.items()}
            try:
                scene = scene_from_dict(base | over)
                scene.check_memory()
            except (ValueError, TypeError) as exc:
                shown = ", ".join(f"{k} = {json.dumps(v)}" for k, v in params.items())
                raise ValueError(f"point {len(points) + 1} ({shown or 'the base'}): {exc}") from None
            points.append(Point(params, scene))
    desc = data.get("description", "")
    return Sweep(name=name, points=tuple(points), resolution=float(res), description=str(desc),
                 claim=_claim_table(data.get("claim")))


def _claim_table(claim):
    """The ``[claim]`` table checked: ``claim`` (its text), optional ``paper`` (a strain), ``key``
    and ``also`` (events of a row), ``by`` (``name`` or a grid/scene field to group by)."""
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
    if not isinstance(claim.get("by", "name"), str):
        raise ValueError(f"claim.by must be a field name, got {claim['by']!r}")
    return dict(claim)


def load_sweep(path) -> Sweep:
    """Read and check a SWEEP.toml; ValueError ``"PATH: reason"`` (one line) if it is unusable."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
        return sweep_from_dict(data, name=safe_filename(path.stem, "sweep"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot be read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# -- the table -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class PointResult:
    """One row of a scan's table. Events as validation.scene_analysis.EventValue (value and
    bracket (lo, hi) in strain; written as ``vacfrac validate --json`` gives them), or None when
    not seen; ``wall_s`` is the analysis's own run time when it was computed (a reused point keeps
    it)."""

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

    def to_json(self) -> dict:
        """The row as ``vacfrac sweep --json`` prints it."""
        return {"params": self.params, "scene_key": self.scene_key,
                **{k: _event_json(self.event(k)) for k in EVENT_KEYS}, "wall_s": self.wall_s}

    def entry(self) -> dict:
        """Every field, JSON-ready: the store's entry and a row of the table's record."""
        return {f.name: _event_json(getattr(self, f.name)) if f.name in EVENT_KEYS
                else getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_json(cls, d: dict) -> PointResult:
        """The inverse of :meth:`entry`."""
        return cls(**{**d, **{k: EventValue.from_json(d[k]) for k in EVENT_KEYS}})

    def physics(self) -> dict:
        """Everything but the measured time: what a cluster and a serial run agree on, bit for bit."""
        d = self.entry()
        d.pop("wall_s")
        return d


@dataclass(frozen=True)
class ScanTable:
    """A scan's rows in the sweep's point order, and how many points ran or came from the store."""

    name: str
    rows: tuple
    n_computed: int
    n_reused: int

    def to_json(self) -> dict:
        return {"rows": [r.to_json() for r in self.rows], "n_computed": self.n_computed,
                "n_reused": self.n_reused}

    def to_record(self) -> dict:
        """Everything of the table, JSON-ready (read back by :func:`table_from_record`)."""
        return {"name": self.name, "rows": [r.entry() for r in self.rows],
                "n_computed": self.n_computed, "n_reused": self.n_reused}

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


def table_from_record(record: dict) -> ScanTable:
    """The inverse of :meth:`ScanTable.to_record`."""
    return ScanTable(name=record["name"], rows=tuple(PointResult.from_json(r) for r in record["rows"]),
                     n_computed=record["n_computed"], n_reused=record["n_reused"])


def _event_json(ev):
    return None if ev is None else ev.to_json()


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
        """The stored row, or None if there is none; EntryError if the entry is damaged."""
        path = self.path(scene, resolution)
        data = read_json_entry(path, key=self.key(scene, resolution), version=code_version())
        if data is None:
            return None
        try:
            return PointResult.from_json(data)
        except (TypeError, KeyError):
            raise EntryError(path, "unreadable", "not a scan point entry") from None

    def save(self, row: PointResult, scene: Scene) -> None:
        write_json_entry(self.path(scene, row.resolution), json_safe(row.entry()),
                         key=self.key(scene, row.resolution), version=row.code_version)

    def write_table(self, table: ScanTable, claims=None, folder=None) -> Path:
        """NAME.csv and NAME.json (and NAME-claims.csv, .json with ``claims`` rows) in the store's
        scan folder or ``folder``; returns the CSV's path."""
        from .claims import claims_csv, claims_json
        out = Path(folder) if folder is not None else self.folder / "scan"
        atomic_write_text(out / f"{table.name}.json", json.dumps(json_safe(table.to_record()), indent=1))
        if claims is not None:
            atomic_write_text(out / f"{table.name}-claims.csv", claims_csv(claims))
            atomic_write_text(out / f"{table.name}-claims.json", claims_json(claims))
        atomic_write_text(out / f"{table.name}.csv", table.to_csv())
        return out / f"{table.name}.csv"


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
    from .analysis import analyse_scene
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
    Identical points (same scene key) run once. Raises :class:`ScanError` naming the points that
    failed, after the others are stored.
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
        for fut in as_completed(list(futs)):
            key, p = futs[fut]
            try:
                row, computed = fut.result()
            except Exception as exc:  # noqa: BLE001
                failed[key] = f"{type(exc).__name__}: {exc}"
                continue
            finish(key, p, row, computed)
    if failed:
        why = {}
        for k, e in failed.items():
            why.setdefault(e, []).append(json.dumps(unique[k].params) if unique[k].params else unique[k].scene.name)
        text = "; ".join(f"{e} ({len(ps)}: {', '.join(ps[:3])}{', ...' if len(ps) > 3 else ''})"
                         for e, ps in why.items())
        raise ScanError(f"{len(failed)} of {total} points failed: {text}; the {len(done)} finished "
                        f"points are stored")
    rows = tuple(done[p.scene.key()][0] for p in sweep.points)
    n_comp = sum(1 for row, c in done.values() if c)
    return ScanTable(name=sweep.name, rows=rows, n_computed=n_comp, n_reused=total - n_comp)

