"""Scans: a grid of scenes, one :func:`validation.analysis.scene.analyse_scene` per point, serial or on
a dask.distributed cluster, with every finished point kept in a store.

:func:`run_scan` runs the same task function, :func:`compute_point`, either in this process or on
a ``distributed.Client``; the table's numbers are bit-identical either way (each point is one
deterministic analysis; only ``wall_s`` is a measurement).
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from sim.store.files import EntryError
from sim.version import code_version

from ..analysis.records import EventValue
from ..analysis.scene import analyse_scene
from ..executor import RETRIES, run_tasks
from ..failure import AnalysisError
from ..vocabulary import EVENT_KEYS
from .files import Point, Scan
from .store import PointStore
from .table import PointResult, ScanTable


def _event(ev):
    """A row's event from an analysis's event: its value and bracket only, as floats."""
    return None if ev is None else EventValue(float(ev.value), tuple(float(x) for x in ev.bracket))


def compute_point(point: Point, resolution: float, store, version: str, force: bool = False,
                  on_step=None):
    """The task of one point: its analysis (``analyse_scene``, cached in ``store``), the row, and
    the row's entry written to ``store``. Returns ``(row, computed)``, computed = the sweep ran
    here (not read from the analysis cache). Refuses to run under another code version than the
    client's ``version`` (a cluster must run one code). The entry is written here so that it
    survives the client; a worker that cannot reach the store leaves that to the client.
    ``on_step()``: after each push of a sweep that runs (None: not told)."""
    if code_version() != version:
        raise RuntimeError(f"this worker runs code version {code_version()}, the scan {version}: "
                           f"start the workers from the same source")
    ran = []

    def tick(_state):
        ran.append(1)
        if on_step is not None:
            on_step()
    t0 = time.perf_counter()
    res = analyse_scene(point.scene, resolution=resolution, cache_dir=store, force=force,
                        progress=tick)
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


class ScanError(RuntimeError):
    """Some points failed (after retries); the others are stored. ``str()`` lists them."""


def _stored(scan: Scan, pstore: PointStore, force: bool, warn):
    """The scan's distinct points (scene key -> its first point), the rows the store holds for
    them (key -> (row, False)) and the points to compute (key -> force)."""
    unique = {}
    for p in scan.points:
        unique.setdefault(p.scene.key(), p)
    done, todo = {}, {}
    for key, p in unique.items():
        try:
            row = None if force else pstore.load(p.scene, scan.resolution)
        except EntryError as exc:
            if warn is not None:
                warn(f"{exc}; recomputing that point")
            todo[key] = True
            continue
        if row is None:
            todo[key] = force
        else:
            done[key] = (row, False)
    return unique, done, todo


def run_scan(scan: Scan, store, *, client=None, force=False, retries=RETRIES, progress=None,
             warn=None) -> ScanTable:
    """Every point of ``scan`` not already in ``store``, computed by :func:`compute_point` in this
    process (``client=None``) or on ``client`` (a ``distributed.Client``), by
    :func:`validation.executor.run_tasks`; the table.

    ``force``: recompute every point. ``progress(done, total, point)``: called as each distinct
    point is reused or finishes. ``warn(text)``: told of each damaged entry (recomputed).
    Points that make one scene (same scene key) run once; each keeps its own row, with its own
    params (a row's params are always its point's, never a stored entry's). Raises
    :class:`ScanError` naming the points that failed, after the others are stored.
    """
    store = Path(store)
    pstore = PointStore(store)
    version = code_version()
    res = scan.resolution
    unique, done, todo = _stored(scan, pstore, force, warn)
    total = len(unique)
    if progress is not None:
        progress(len(done), total, None)
    order = list(todo) if client is None else sorted(todo, key=lambda k: -unique[k].scene.n_particles)
    tasks = {k: (unique[k], res, str(store), version, todo[k]) for k in order}
    failed = {}

    def finish(key, got):
        if isinstance(got, AnalysisError):
            failed[key] = got.error
            return
        row, computed = got
        pstore.save(row, unique[key].scene)  # again on the client: the worker may not see this store
        done[key] = (row, computed)
        if progress is not None:
            progress(len(done), total, unique[key])
    run_tasks(compute_point, tasks, jobs=1, client=client, on_result=finish, retries=retries,
              task_key=lambda k: f"vacfrac-point-{pstore.key(unique[k].scene, res)}-{version}")
    if failed:
        raise ScanError(_failed_text(failed, unique, len(done)))
    rows = tuple(replace(done[p.scene.key()][0], params=p.params) for p in scan.points)
    n_comp = sum(1 for row, c in done.values() if c)
    return ScanTable(name=scan.name, rows=rows, n_computed=n_comp, n_reused=total - n_comp)


def _failed_text(failed, unique, n_done) -> str:
    """The one line of a scan whose points ``failed`` (key -> error): each error with its points."""
    why = {}
    for k, e in failed.items():
        why.setdefault(e, []).append(json.dumps(unique[k].params) if unique[k].params
                                     else unique[k].scene.name)
    text = "; ".join(f"{e} ({len(ps)}: {', '.join(ps[:3])}{', ...' if len(ps) > 3 else ''})"
                     for e, ps in why.items())
    return (f"{len(failed)} of {len(unique)} points failed: {text}; the {n_done} finished points "
            f"are stored")
