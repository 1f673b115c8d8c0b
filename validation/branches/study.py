"""The report's branch study, computed once and cached: the special points (validation.branches)
of every paper case and the perfect lattice at the main size and of the one-point size series, the
perfect lattice's bisected events (the other scenes' are in the report's plan), and the
demonstration of the saddle-branch mechanism: the suite's minimizers without the minimum check from
the exactly symmetric start (:func:`validation.branches.unchecked_symmetric_run`).

Each task is a checksummed cache entry (sim.entry) keyed by its scene and the code version, as the
scenes' analyses are, in the cache's ``branches/`` folder; a task that fails is recorded as a
validation.analysis.records.AnalysisError and shown as such.
"""
from __future__ import annotations

from pathlib import Path

from sim.scene import named_scene
from sim.store.entry import read_cache_entry, write_cache_entry
from sim.store.files import json_safe
from sim.version import code_version

from ..analysis.scene import analyse_one
from ..executor import run_tasks
from ..failure import AnalysisError
from ..paper.plan import CASES, Plan
from .records import Branches, UncheckedRun
from .scene import scene_branches
from .unchecked import unchecked_symmetric_run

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


def run_task(task, cache_dir, force: bool):
    """One task of :func:`branch_tasks`, read from or written to the cache. Returns its record
    (validation.branches.records.Branches or UncheckedRun, read back from the JSON the cache
    holds whether just computed or not; the analysis task's SceneAnalysis), or an AnalysisError."""
    kind, sc, mz = task
    if kind == "analysis":
        return analyse_one(sc, cache_dir, force)[0]
    record = Branches if kind == "branches" else UncheckedRun
    tag = f"{kind}-{mz or ''}-{sc.key()}-{code_version()}"
    folder = Path(cache_dir) / "branches"  # apart from the scenes' analyses
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{kind}-{sc.name}-{tag}.json"
    cached = None if force else read_cache_entry(path, key=tag, version=code_version(),
                                                 decode=record.from_json)
    if cached is not None:
        return cached
    try:
        res = _run(kind, sc, mz)
    except Exception as exc:  # noqa: BLE001 -- shown in the report, not swallowed
        return AnalysisError(f"{type(exc).__name__}: {exc}")
    data = json_safe(res.to_json())
    write_cache_entry(path, data, key=tag, version=code_version())
    return record.from_json(data)


def compute_branch_study(plan: Plan, cache_dir, force=False, jobs=None, progress=None) -> dict:
    """label -> record of every task of :func:`branch_tasks`, in ``jobs`` processes (default
    os.cpu_count()), the costliest first, on :func:`validation.executor.run_tasks` (a Ctrl-C
    cancels the pending tasks and ends the workers at once); ``progress(event, label)`` as
    run_tasks says."""
    tasks = branch_tasks(plan)
    order = sorted(tasks, key=lambda lab: -_cost(tasks[lab]))
    return run_tasks(_study_task, {lab: (tasks[lab], cache_dir, force) for lab in order},
                     jobs=jobs, progress=progress)


def _study_task(task, cache_dir, force, on_step=None):
    """:func:`run_task` as :func:`validation.executor.run_tasks` calls it (no per-push events)."""
    return run_task(task, cache_dir, force)
