"""What the report computes and the computing of it: the plan of scenes, each analysed once
(cached, in parallel processes), and the linear-regime stress analysis beside them.

Plan (``report_plan``): the paper's cases at the main size (m = 20, n = 19; quick: m = 8), the
size series of the one-point vacancy (n = m - 1), and the Table-1 grid of the paper's steepest
descent (tol_rel = tau, step s). Every scene goes through :func:`validation.analysis.scene.analyse_scene`,
which caches its result by scene key and code version; a scene that fails is recorded as an
:class:`validation.analysis.records.AnalysisError` (and remembered in the cache folder for that code
version, so a warm build does not retry it; ``force`` does).
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import queue
from dataclasses import dataclass, field
from pathlib import Path

CASES = ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point")
FULL_SIZES = (10, 12, 14, 16, 18, 20, 24, 28, 32, 36, 40)
#: Extra jitter seeds of each paper case (seed 0 is the case itself): the spread of its critical
#: strains over the symmetry-breaking noise (validation.paper.claims reports it beside each claim).
FULL_SEEDS = tuple(range(1, 8))
QUICK_SEEDS = (1,)
QUICK_SIZES = (6, 8, 10)
#: sizes of the same series relaxed by the paper's own protocol (validation.paper.table1.paper_protocol_scene)
FULL_PAPER_SIZES = (10, 20, 30, 40)
QUICK_PAPER_SIZES = (6, 8)
#: Size of the linear-regime stress analysis in the quick report (m = 8 leaves no far field).
STRESS_M_QUICK = 14


@dataclass(frozen=True)
class Plan:
    """What one report computes. ``scenes``: label -> Scene; the rest says which labels play
    which part."""

    quick: bool
    main_m: int
    scenes: dict = field(default_factory=dict)
    sizes: tuple = ()
    grid: tuple = ()          # ((tau, s, label), ...): the Table-1 steepest-descent scenes
    table1_refs: tuple = ()   # labels of the converged newton runs shown beside them
    seeds: tuple = ()         # the extra jitter seeds of every case

    def size_label(self, m: int) -> str:
        return "one-point" if m == self.main_m else f"size-m{m}"

    @property
    def stress_m(self) -> int:
        return STRESS_M_QUICK if self.quick else self.main_m


def report_plan(quick: bool = False) -> Plan:
    """The scenes of the full report (m = 20, n = 19; sizes m = 10..40) or of the quick one
    (m = 8, n = 7; two one-point vacancies need m = 10 to fit 4 sites apart; sizes m in
    {6, 8, 10}), each paper case again with the jitter seeds FULL_SEEDS / QUICK_SEEDS (the spread
    of its critical strains), and part of that series relaxed by the paper's steepest descent (m in
    FULL_PAPER_SIZES / QUICK_PAPER_SIZES); the Table-1 grid is :func:`validation.paper.table1.table1_scenes`
    at the main size (the paper's 1 % pushes, steepest descent at each tau and s, and newton at the
    same pushes)."""
    from sim.scene import named_scene

    from .table1 import paper_protocol_scene, table1_scenes
    main_m = 8 if quick else 20
    seeds = QUICK_SEEDS if quick else FULL_SEEDS
    scenes = {}
    for name in CASES:
        m = main_m + 2 if (quick and name == "two-vacancies") else main_m
        scenes[name] = named_scene(name, m=m)
    for name in CASES:
        m = main_m + 2 if (quick and name == "two-vacancies") else main_m
        for seed in seeds:
            scenes[f"{name}-seed{seed}"] = named_scene(name, m=m, seed=seed)
    sizes = QUICK_SIZES if quick else FULL_SIZES
    for m in sizes:
        if m != main_m:
            scenes[f"size-m{m}"] = named_scene("one-point", m=m)
    for m in (QUICK_PAPER_SIZES if quick else FULL_PAPER_SIZES):
        scenes[f"paper-sd-m{m}"] = paper_protocol_scene(m)
    t1 = table1_scenes(m=main_m)
    scenes.update(t1)
    glabels = [(sc.tol_rel, sc.step_size, lab) for lab, sc in t1.items() if sc.minimizer == "sd"]
    refs = tuple(lab for lab, sc in t1.items() if sc.minimizer != "sd") + ("one-point",)
    return Plan(quick=quick, main_m=main_m, scenes=scenes, sizes=tuple(sizes), grid=tuple(glabels),
                table1_refs=refs, seeds=tuple(seeds))


# -- computing the scenes ------------------------------------------------------------------------
def _failure_path(cache_dir, scene):
    from sim.version import code_version
    return Path(cache_dir) / f"{scene.name}-{scene.key()}-{code_version()}-failed.json"


def analyse_one(scene, cache_dir, force: bool, on_step=None):
    """``analyse_scene`` of one scene. Returns (SceneAnalysis or AnalysisError, computed), computed =
    the sweep ran in this call (not a cache hit). A failure is stored beside the cache for this
    code version. ``on_step()`` is called after every push of a sweep that runs."""
    from sim.entry import read_cache_entry, write_cache_entry
    from sim.version import code_version

    from ..analysis.scene import analyse_scene
    from ..analysis.records import AnalysisError
    fail = _failure_path(cache_dir, scene)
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
        res = analyse_scene(scene, cache_dir=cache_dir, force=force, progress=tick)
    except Exception as exc:  # noqa: BLE001 -- shown in the report, not swallowed
        err = AnalysisError(f"{type(exc).__name__}: {exc}", scene.to_dict(), scene.key())
        write_cache_entry(fail, err.to_json(), key=scene.key(), version=code_version())
        return err, True
    if fail.is_file():
        fail.unlink()
    return res, ran[0] > 0


_EVENTS = None      # the worker's queue of progress events, set by _worker_init


def _worker_init(events):
    global _EVENTS
    _EVENTS = events


def _analyse_in_worker(label, scene, cache_dir, force):
    """analyse_one in a pool process, telling the parent when it starts and after every push."""
    _EVENTS.put(("started", label))
    return analyse_one(scene, cache_dir, force, on_step=lambda: _EVENTS.put(("step", label)))


def _cost(scene) -> float:
    """Rough relative cost for scheduling the longest scenes first."""
    return scene.n_particles ** 1.4 * (3.0 if scene.minimizer == "sd" else 1.0) * (
        1.5 if scene.alpha > 3 else 1.0)


def compute_scenes(scenes: dict, cache_dir, force=False, jobs=None, progress=None, client=None):
    """Every scene of ``scenes`` (label -> Scene) through :func:`analyse_one`, each distinct scene
    once (labels sharing a scene key share the result), in ``jobs`` processes (default
    os.cpu_count(); 1 = in this process). Returns (results: label -> SceneAnalysis or
    AnalysisError, computed: label -> bool).

    ``progress(event, label)`` hears ``"started"`` and ``"done"`` of every distinct scene (its first
    label), ``"step"`` after each push of a running sweep and ``"tick"`` (label None) at least once a
    second while waiting, so a display can keep its clock running. ``client``: a
    ``distributed.Client`` whose workers run the scenes instead (as ``vacfrac sweep`` does; a task
    lost with its worker is retried); ``cache_dir`` must then be a folder they can write."""
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs}")
    from sim.version import code_version
    code_version()   # fixed once per process: forked workers inherit it, so one build = one version
    say = progress or (lambda event, label: None)
    by_key = {}
    for label, sc in scenes.items():
        by_key.setdefault(sc.key(), []).append(label)
    order = sorted(by_key, key=lambda k: -_cost(scenes[by_key[k][0]]))
    out, computed = {}, {}

    def store(key, res, comp):
        for lab in by_key[key]:
            out[lab], computed[lab] = res, comp
        say("done", by_key[key][0])
    if client is not None:
        from distributed import as_completed
        futs = {}
        for i, key in enumerate(order):
            say("started", by_key[key][0])
            futs[client.submit(analyse_one, scenes[by_key[key][0]], cache_dir, force, retries=2,
                               priority=-i, pure=False)] = key
        for fu in as_completed(list(futs)):
            store(futs[fu], *fu.result())
    elif jobs == 1 or len(order) == 1:
        for key in order:
            label = by_key[key][0]
            say("started", label)
            store(key, *analyse_one(scenes[label], cache_dir, force,
                                    on_step=lambda label=label: say("step", label)))
    else:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
        events = ctx.Queue()
        with cf.ProcessPoolExecutor(max_workers=min(jobs, len(order)), mp_context=ctx,
                                    initializer=_worker_init, initargs=(events,)) as pool:
            futs = {pool.submit(_analyse_in_worker, by_key[k][0], scenes[by_key[k][0]], cache_dir,
                                force): k for k in order}
            pending = set(futs)
            while pending:
                done, pending = cf.wait(pending, timeout=0.5, return_when=cf.FIRST_COMPLETED)
                _drain(events, say)
                for fu in done:
                    store(futs[fu], *fu.result())
                say("tick", None)
        _drain(events, say)
    return {lab: out[lab] for lab in scenes}, {lab: computed[lab] for lab in scenes}


def _drain(events, say):
    while True:
        try:
            event, label = events.get_nowait()
        except queue.Empty:
            return
        say(event, label)


def stress_result(main_result, stress_m: int, cache_dir, force: bool):
    """``validation.stress.linear_regime.stress_analysis`` at m = ``stress_m``, n = m - 1, cached beside the
    scenes by code version; ``main_result`` (an analyse_scene result of the same size) adds the
    critical load. Returns the validation.stress.records.StressAnalysis (read back from the cache
    entry's JSON when cached), or an AnalysisError when it fails."""
    from sim.entry import read_cache_entry, write_cache_entry
    from sim.version import code_version

    from ..analysis.records import AnalysisError, ok
    from ..stress.linear_regime import stress_analysis
    from ..stress.records import StressAnalysis
    crit = main_result if ok(main_result) and main_result.scene["m"] == stress_m else None
    key = "none" if crit is None else crit.scene_key
    path = Path(cache_dir) / f"stress-m{stress_m}-{code_version()}-{key}.json"
    tag = f"stress-m{stress_m}-{key}"
    cached = None if force else read_cache_entry(path, key=tag, version=code_version(),
                                                 decode=StressAnalysis.from_json)
    if cached is not None:  # checksummed and keyed like the results
        return cached
    try:
        res = stress_analysis(m=stress_m, n=stress_m - 1, critical=crit)
    except ValueError as exc:
        return AnalysisError(str(exc))
    write_cache_entry(path, res.to_json(), key=tag, version=code_version())
    return res
