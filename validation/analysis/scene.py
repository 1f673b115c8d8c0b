"""One scene from sweep to verdict-ready numbers, cached.

:func:`analyse_scene` runs the scene's sweep (recording positions and, for the instability,
the lowest Hessian eigenvalue), reads every step topologically, separates and brackets the critical
strains, fits the energy branches, and keeps the per-particle data of a few "story" steps for the
figures. The result is a :class:`validation.analysis.records.SceneAnalysis` record, its JSON stored
under ``cache_dir`` keyed by the scene's key and the code version; a second call with the same
inputs reads it back instead of recomputing.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from sim.evaluation import evaluate
from sim.contact import Law
from sim.neighbours import cell_list_pairs
from sim.protocol import energy_drops, run
from sim.store.entry import read_cache_entry, write_cache_entry
from sim.version import code_version

from ..cache import cached
from ..failure import AnalysisError
from ..vocabulary import DEFAULT_RESOLUTION, EVENTS
from .critical import critical_strains
from .energetics import branch_fits
from .order import count_rows
from .records import EnergyDrop, Event, EventValue, SceneAnalysis, StoryFrame, Timing
from .topology import describe_sweep


def prepare(scene):
    """The scene as the analysis runs it: positions and eigenvalues recorded. The stop rule is the
    analysis's own (:func:`rows_stop_rule`), so the sim-level rule is set to strain_max."""
    obs = tuple(sorted(set(scene.observables) | {"positions", "eigenvalues"}))
    return scene.replace(observables=obs, stop="strain_max")


def rows_stop_rule(scene, after: int):
    """Stop ``after`` steps after the rows first dropped below their starting count (the vacancy
    has vanished), rather than after any energy drop: a two- or three-point hole reconstructs
    with small energy drops long before it fissions."""
    memo = {}

    def should_stop(state):
        f = state.frames[-1] if state.frames else None
        if f is None or f.pos_n2 is None:
            return False
        rows = count_rows(f.pos_n2, scene.R)
        memo.setdefault("rows0", rows)
        if rows < memo["rows0"] and "gone" not in memo:
            memo["gone"] = state.step
        return "gone" in memo and state.step - memo["gone"] >= after
    return should_stop


#: the story steps' labels, in the order the report names them (:func:`_story_steps`)
STORY_LABELS = ("bound pair", "split", "before vanishing", "vanished", "end")


def _story_steps(rows, events):
    """Steps to draw (the paper's Fig. 2 panels): early bound pair, just before and after the
    split, just before the vanishing, just after it, and the last step."""
    picks = {"bound pair": min(len(rows) - 1, max(0, int(0.3 * len(rows))))}
    strain = np.array([r["strain"] for r in rows])

    def last_before(eps):  # the last recorded step at or below eps (the event has not happened)
        below = np.flatnonzero(strain <= eps + 1e-12)
        return int(below[-1]) if len(below) else 0

    def first_after(eps):  # the first recorded step at or above eps (the event has happened)
        above = np.flatnonzero(strain >= eps - 1e-12)
        return int(above[0]) if len(above) else len(rows) - 1
    sp = events.get("split")
    va = events.get("vanish")
    if sp:
        picks["split"] = first_after(sp["bracket"][1])
    if va:
        picks["before vanishing"] = last_before(va["bracket"][0])
        picks["vanished"] = first_after(va["bracket"][1])
    picks["end"] = len(rows) - 1
    return picks


def scene_tag(scene, resolution, events) -> str:
    """The cache key of an analysis: the prepared scene's key, the code version, the resolution
    and the events (also the entry's file name, after the scene's name)."""
    return f"{scene.key()}-{code_version()}-r{resolution:g}-{'.'.join(events)}"


def analyse_scene(scene, *, resolution=DEFAULT_RESOLUTION, events=EVENTS, cache_dir=None,
                  force=False, progress=None, on_stage=None) -> SceneAnalysis:
    """Analyse ``scene`` (see the module docstring), its record cached in the folder ``cache_dir``
    (None: not cached); ``force`` recomputes even if cached. ``progress(state)`` after each push
    of a sweep that runs; ``on_stage("bisecting")`` once the sweep is done and the bisections
    begin."""
    sc = prepare(scene)
    tag = scene_tag(sc, resolution, events)
    path = Path(cache_dir) / f"{sc.name}-{tag}.json" if cache_dir else None
    result, _ = cached(path, tag, lambda: _analysis(sc, scene.stop_after, resolution, events, progress,
                                                    on_stage),
                       SceneAnalysis.from_json, force=force)
    return result


def _analysis(sc, stop_after, resolution, events, progress, on_stage=None) -> SceneAnalysis:
    """The analysis of the prepared scene ``sc`` (uncached): sweep, topology, bisections, fits,
    story frames, timing."""
    t0 = time.perf_counter()
    state = run(sc, progress=progress, should_stop=rows_stop_rule(sc, stop_after))
    t_run = time.perf_counter() - t0
    if on_stage is not None:
        on_stage("bisecting")  # the sweep is done: the bisections begin
    rows = describe_sweep(sc, state)
    t_desc = time.perf_counter() - t0 - t_run
    crit = critical_strains(sc, state, rows, resolution=resolution, events=events)
    t_crit = time.perf_counter() - t0 - t_run - t_desc
    strain = [r["strain"] for r in rows]
    energy = [r["energy"] for r in rows]
    va = crit.get("vanish") or crit.get("instability")
    reconf = crit.pop("reconfigurations", None)
    found = {k: None if e is None else Event.from_json(e) for k, e in crit.items()}
    return SceneAnalysis(
        scene=sc.to_dict(), scene_key=sc.key(), code_version=code_version(), resolution=resolution,
        steps=tuple(rows), events=found, reconfigurations=None if reconf is None else tuple(reconf),
        **{f"eps_{k}": None if found.get(k) is None else EventValue(found[k].value, found[k].bracket)
           for k in EVENTS},
        energy_drop=_drop_at(rows, va),
        energy_drops=tuple(EnergyDrop(after, d) for _, after, d in energy_drops(strain, energy)),
        rows_before=rows[0].get("n_rows") if rows else None,
        rows_after=rows[-1].get("n_rows") if rows else None,
        fits=branch_fits(strain, energy, va["value"]) if va else None,
        story=_story_frames(sc, state, rows, crit), all_minima=all(r["is_minimum"] for r in rows),
        timing=Timing(run_s=t_run, describe_s=t_desc, critical_s=t_crit,
                      total_s=time.perf_counter() - t0, n_steps=len(rows)),
    )


def _drop_at(rows, va):
    """The energy drop between the two recorded steps around the event ``va`` (None without)."""
    if not va:
        return None
    k = va["seen_at_step"]
    by = {r["step"]: r for r in rows}
    return by[k - 1]["energy"] - by[k]["energy"] if k in by and k - 1 in by else None


def _story_frames(sc, state, rows, crit) -> dict:
    """label -> StoryFrame of the story steps: positions and per-particle energies."""
    law = Law.from_scene(sc)
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    story = {}
    for label, a in _story_steps(rows, crit).items():
        r = rows[a]
        pos = frames[r["step"]]
        i_p, j_p = cell_list_pairs(pos, sc.W, r["H"], 2 * sc.R + sc.skin)
        ev = evaluate(pos, i_p, j_p, sc.W, r["H"], *law.args(), per_particle=True)
        story[label] = StoryFrame(step=r["step"], strain=r["strain"], H=r["H"], pos=pos.tolist(),
                                  e_n=np.asarray(ev.e_n).tolist())
    return story


def failure_path(cache_dir, scene) -> Path:
    """Where the failure of ``scene``'s analysis is remembered for this code version."""
    return Path(cache_dir) / f"{scene.name}-{scene.key()}-{code_version()}-failed.json"


def analyse_one(scene, cache_dir, force: bool, on_step=None):
    """``analyse_scene`` of one scene, its failure remembered: (SceneAnalysis or AnalysisError,
    computed), computed = the sweep ran in this call (not a cache hit). A failure is stored beside
    the cache for this code version, so a warm build does not retry it (``force`` does).
    ``on_step()`` is called after every push of a sweep that runs, ``on_step("bisecting")`` when
    the sweep is done and its bisections begin."""
    fail = failure_path(cache_dir, scene)
    failed = None if force else read_cache_entry(fail, key=scene.key(), version=code_version(),
                                                 decode=AnalysisError.from_json)
    if failed is not None:  # checksummed and keyed like the results
        return failed, False
    ran = [0]

    def tick(_state):
        ran[0] += 1
        if on_step is not None:
            on_step()
    try:
        res = analyse_scene(scene, cache_dir=cache_dir, force=force, progress=tick,
                            on_stage=on_step)
    except Exception as exc:  # noqa: BLE001 -- shown in the report, not swallowed
        err = AnalysisError.of(exc, scene)
        write_cache_entry(fail, err.to_json(), key=scene.key(), version=code_version())
        return err, True
    if fail.is_file():
        fail.unlink()
    return res, ran[0] > 0
