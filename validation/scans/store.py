"""The store of a scan's points.

The store (:class:`PointStore`) holds one checksummed JSON entry per scene and resolution
(:mod:`sim.store.entry`: written atomically, sha256, scene key and code version), next to the analysis
cache of ``analyse_scene``. An entry holds the scene's results only (no params: it is keyed by the
scene, whichever scan asked), and is type-checked after its checksum. A point whose entry reads
back is reused and never recomputed; a damaged entry is reported and recomputed. Workers write
each entry the moment their point finishes and the client writes it again on receipt (same point,
same physics, one atomic rename each), so a scan killed at any moment reruns without recomputing a
finished point, and two scans on one store never see half an entry.
"""
from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

from sim.store.entry import read_json_entry, write_json_entry
from sim.store.files import EntryError
from sim.scene import Scene
from sim.store.files import json_safe
from sim.version import code_version

from ..vocabulary import EVENT_KEYS
from .table import PointResult, ScanTable, write_table


class PointStore:
    """The scan entries of a store folder: ``DIR/scan/points/<scene key>-r<resolution>.json``, one
    checksummed entry (sim.store.entry) per point for the current code version; tables go to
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
        """The table's files (:func:`validation.scans.table.write_table`) in the store's scan
        folder or ``folder``; returns the CSV's path."""
        return write_table(table, self.folder / "scan" if folder is None else folder, claims)


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _entry_problem(d, scene: Scene, resolution: float) -> str | None:
    """What is wrong with the data of a point entry (after its checksum), or None."""
    want = {f.name for f in fields(PointResult)} - {"params"}
    if not isinstance(d, dict) or not want <= set(d) <= want | {"params"}:
        return f"fields {sorted(d) if isinstance(d, dict) else type(d).__name__}, not {sorted(want)}"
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
