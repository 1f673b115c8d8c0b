"""The report's branch study, computed once and cached: the special points (validation.branches)
of every paper case and the perfect lattice at the main size and of the one-point size series, the
perfect lattice's bisected events (the other scenes' are in the report's plan), and the
demonstration of the saddle-branch mechanism: the suite's minimizers without the minimum check from
the exactly symmetric start (:func:`validation.branches.unchecked_symmetric_run`).

Each task is a checksummed cache entry (validation.cache) keyed by its scene and the code version, as the
scenes' analyses are, in the cache's ``branches/`` folder; a task that fails is recorded as a
validation.failure.AnalysisError (validation.executor) and shown as such.
"""
from __future__ import annotations

from pathlib import Path

from sim.scene import named_scene
from sim.store.files import json_safe
from sim.version import code_version

from ..analysis.scene import analyse_one
from ..branches.records import Branches, UncheckedRun
from ..branches.scene import scene_branches
from ..branches.unchecked import unchecked_symmetric_run
from ..cache import cached
from ..executor import run_tasks
from .plan import CASES, Plan

#: scenes whose branches the report computes at the main size (mirror-symmetric or not)
BRANCH_CASES = CASES + ("perfect",)
#: the mirror-symmetric scenes drawn as bifurcation diagrams
DIAGRAM_SCENES = ("one-point", "stiff-one-point", "perfect")
#: the suite's minimizers run without the minimum check from the symmetric start
UNCHECKED_MINIMIZERS = ("newton", "fire", "sd")
UNCHECKED_STRAIN_MAX = 0.2
#: how deep the size series switches branches (validation.branches.diagram): the tines of the
#: symmetric branch's pitchforks only (the main size's one-point case goes two deep)
SIZE_DEPTH = 1


def branch_tasks(plan: Plan) -> dict:
    """label -> (kind, Scene, minimizer or switching depth or None): ``branches-NAME`` for every
    case and the perfect lattice at the main size, ``branches-size-mM`` for the size series (the
    main size is the one-point case; SIZE_DEPTH), ``analysis-perfect`` (its bisected events) and
    ``unchecked-MINIMIZER`` for the one-point vacancy at the main size."""
    out = {}
    for name in BRANCH_CASES:
        sc = plan.scenes.get(name) or named_scene(name, m=plan.main_m)
        out[f"branches-{name}"] = ("branches", sc, None)
    for m in plan.sizes:
        if m != plan.main_m:
            out[f"branches-size-m{m}"] = ("branches", plan.scenes[plan.size_label(m)], SIZE_DEPTH)
    out["analysis-perfect"] = ("analysis", out["branches-perfect"][1], None)
    for mz in UNCHECKED_MINIMIZERS:
        out[f"unchecked-{mz}"] = ("unchecked", plan.scenes["one-point"], mz)
    return out


def _cost(task) -> float:
    kind, sc, mz = task
    return sc.n_particles ** 1.5 * (8.0 if mz == "sd" else 1.0) * (0.2 if kind == "analysis" else 1.0)


def _run(kind, sc, opt):
    if kind == "branches":
        return scene_branches(sc) if opt is None else scene_branches(sc, depth=opt)
    return unchecked_symmetric_run(sc, minimizer=opt, strain_max=UNCHECKED_STRAIN_MAX)


def run_task(task, cache_dir, force: bool, on_step=None):
    """One task of :func:`branch_tasks`, read from or written to the cache (validation.cache).
    Returns its record (validation.branches.records.Branches or UncheckedRun, as read back from
    the JSON the cache holds whether just computed or not; the analysis task's SceneAnalysis);
    an exception propagates (validation.executor turns it into an AnalysisError)."""
    kind, sc, mz = task
    if kind == "analysis":
        return analyse_one(sc, cache_dir, force)[0]
    record = Branches if kind == "branches" else UncheckedRun
    tag = f"{kind}-{mz or ''}-{sc.key()}-{code_version()}"
    folder = Path(cache_dir) / "branches"  # apart from the scenes' analyses
    folder.mkdir(parents=True, exist_ok=True)
    rec, computed = cached(folder / f"{kind}-{sc.name}-{tag}.json", tag,
                           lambda: _run(kind, sc, mz), record.from_json, force=force)
    return record.from_json(json_safe(rec.to_json())) if computed else rec


def compute_branch_study(plan: Plan, cache_dir, force=False, jobs=None, progress=None) -> dict:
    """label -> record of every task of :func:`branch_tasks` (an AnalysisError for a task that
    failed: validation.executor's policy), in ``jobs`` processes (default os.cpu_count()), the
    costliest first, on :func:`validation.executor.run_tasks` (a Ctrl-C cancels the pending tasks
    and ends the workers at once); ``progress(event, label)`` as run_tasks says."""
    tasks = branch_tasks(plan)
    order = sorted(tasks, key=lambda lab: -_cost(tasks[lab]))
    return run_tasks(run_task, {lab: (tasks[lab], cache_dir, force) for lab in order}, jobs=jobs,
                     progress=progress)
