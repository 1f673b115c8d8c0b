"""The plan computed: every scene of :func:`validation.paper.plan.report_plan` through
:func:`validation.analysis.scene.analyse_one` (cached by scene key and code version, a failure
recorded as an :class:`validation.failure.AnalysisError` and remembered for that code version)
on the executor (:mod:`validation.executor`), and the linear-regime stress analysis beside them,
cached too.
"""
from __future__ import annotations

from pathlib import Path

from sim.version import code_version

from ..analysis.scene import analyse_one
from ..cache import cached
from ..executor import run_tasks
from ..failure import AnalysisError, ok
from ..stress.linear_regime import stress_analysis
from ..stress.records import StressAnalysis


#: the strain by which a sweep that stops after its vacancy vanished has usually stopped
TYPICAL_STOP_STRAIN = 0.12


def expected_cost(scene) -> float:
    """Rough relative cost of a scene's analysis (any unit: only ratios count), for running the
    costliest first and weighting the report's progress bar: particles^1.4 per push, times the
    pushes (to strain_max, or to the strain by which a stop-after-drop sweep has usually stopped),
    the paper's steepest descent 3x, alpha > 3 1.5x."""
    end = scene.strain_max if scene.stop == "strain_max" else min(scene.strain_max, TYPICAL_STOP_STRAIN)
    pushes = max(end / scene.strain_step, 1.0)
    return scene.n_particles ** 1.4 * pushes * (3.0 if scene.minimizer == "sd" else 1.0) * (
        1.5 if scene.alpha > 3 else 1.0)


def task_labels(scenes: dict) -> dict:
    """scene key -> the labels of ``scenes`` that share it (the task is named by the first)."""
    by_key = {}
    for label, sc in scenes.items():
        by_key.setdefault(sc.key(), []).append(label)
    return by_key


def compute_scenes(scenes: dict, cache_dir, force=False, jobs=None, progress=None, client=None):
    """Every scene of ``scenes`` (label -> Scene) through :func:`analyse_one`, each distinct scene
    once (labels sharing a scene key share the result; the task is named by its first label),
    the costliest first, on :func:`validation.executor.run_tasks` (``jobs`` processes, or the
    workers of ``client``, whose ``cache_dir`` they must be able to write). Returns (results:
    label -> SceneAnalysis or AnalysisError, computed: label -> bool). ``progress(event, label)``:
    as run_tasks says."""
    by_key = task_labels(scenes)
    order = sorted(by_key, key=lambda k: -expected_cost(scenes[by_key[k][0]]))
    tasks = {by_key[k][0]: (scenes[by_key[k][0]], cache_dir, force) for k in order}
    done = run_tasks(analyse_one, tasks, jobs=jobs, client=client, progress=progress)
    out, computed = {}, {}
    for key in order:
        res = done[by_key[key][0]]
        res, comp = (res, False) if isinstance(res, AnalysisError) else res
        for lab in by_key[key]:
            out[lab], computed[lab] = res, comp
    return {lab: out[lab] for lab in scenes}, {lab: computed[lab] for lab in scenes}


def stress_result(main_result, stress_m: int, cache_dir, force: bool):
    """``validation.stress.linear_regime.stress_analysis`` at m = ``stress_m``, n = m - 1, cached
    beside the scenes by code version; ``main_result`` (an analyse_scene result of the same size)
    adds the critical load. Returns the StressAnalysis, or an AnalysisError when it fails."""
    crit = main_result if ok(main_result) and main_result.scene["m"] == stress_m else None
    key = "none" if crit is None else crit.scene_key
    path = Path(cache_dir) / f"stress-m{stress_m}-{code_version()}-{key}.json"
    try:
        res, _ = cached(path, f"stress-m{stress_m}-{key}",
                        lambda: stress_analysis(m=stress_m, n=stress_m - 1, critical=crit),
                        StressAnalysis.from_json, force=force)
    except ValueError as exc:
        return AnalysisError(str(exc))
    return res
