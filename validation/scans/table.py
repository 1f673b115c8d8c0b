"""A scan's table: one row per point (:class:`PointResult`), the table (:class:`ScanTable`), its
files and the check of the folder they go to.

Rows and params: the table has one row per point, in the sweep's order, and each row carries the
``params`` of the point that asked for it (the fields its scene entry and grid set, as the file
spells them). Points that make the same scene (``m = 8`` and ``m = 8.0``; a grid crossing that
meets itself) are computed once and each keeps its own row and params. A table's numbers depend
on the sweep alone, never on what the store held before: the only fields that do are ``wall_s``
(the analysis's run time, measured when the point was computed and kept by the store) and the
record's ``n_computed``/``n_reused`` (what this run did).

Tables: NAME.csv and NAME.json (and NAME-claims.csv, .json) in the store's ``scan`` folder (the
store's latest table of that name) and in an output folder (``vacfrac sweep --out``), which
:func:`table_folder_conflict` checks: it must not hold a vacfrac run, nor those files of another
sweep (another name's files are left alone). The JSON written is always valid JSON (no NaN or
Infinity tokens: a non-finite number would be written as null, meaning "not a finite number";
the checks above keep every stored number finite).
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path

from sim.store.files import read_regular
from sim.store.files import atomic_write_text
from sim.store.run_folder import RUN_FILES

from ..analysis.records import EventValue
from ..claim import claims_csv
from ..record import Record, json_text, read_json
from ..vocabulary import EVENT_KEYS
from .files import Scan

#: A table record read back from an output folder (to tell this sweep's from another's) is at
#: most this large: a row is ~0.6 kB, so MAX_POINTS rows are ~6 MB.
MAX_RECORD_BYTES = 64 << 20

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


def write_table(table: ScanTable, folder, claims=None) -> Path:
    """NAME.csv and NAME.json (and NAME-claims.csv, .json with ``claims`` rows) in ``folder``;
    returns the CSV's path."""
    out = Path(folder)
    atomic_write_text(out / f"{table.name}.json", json_text(table.to_json(), indent=1))
    if claims is not None:
        atomic_write_text(out / f"{table.name}-claims.csv", claims_csv(claims))
        atomic_write_text(out / f"{table.name}-claims.json", json_text(claims, indent=1))
    atomic_write_text(out / f"{table.name}.csv", table.to_csv())
    return out / f"{table.name}.csv"


def read_tables(folder, names) -> list:
    """The rows (:class:`PointResult`) of the tables ``folder/NAME.json`` of ``names`` that are
    there, in that order (none: [])."""
    rows = []
    for name in names:
        data = read_json(Path(folder) / f"{name}.json")
        if data is not None:
            rows += ScanTable.from_json(data).rows
    return rows


TABLE_FILES = ("{}.csv", "{}.json", "{}-claims.csv", "{}-claims.json")


def _same_scan(raw: bytes, sweep: Scan) -> bool:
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


def table_folder_conflict(folder, sweep: Scan) -> str | None:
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
        if there and _same_scan(read_regular(record, MAX_RECORD_BYTES, "table"), sweep):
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
