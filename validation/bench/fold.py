"""The fold benchmark (``vacfrac bench fold``): the strain at which the vacancy vanishes, located
by continuation to 1e-9 against the bisection to 1e-4 that validation.analysis.critical does, timed in one
run from the same state.

Both start from the same sweep (sim.protocol, positions recorded): the last recorded minimum
before the push after which the packing has fewer rows than at the start. The bisection
(:func:`validation.analysis.critical.bisect_event`, event "vanish") halves (eps_lo, eps_hi] with a verified
relaxation per trial; the continuation (validation.branches' path) follows the branch from that
state to its fold and locates it by the minimally augmented system. Timings are wall-clock seconds
after an untimed warm-up run of both (numba kernels compiled or loaded), the sweep's own time
reported apart; ``repeat`` timed runs, the median quoted.
"""
from __future__ import annotations

import statistics
import time

from sim.continuation import continue_branch
from sim.equilibria import Packing
from sim.protocol import blas_threads, run
from sim.scene import named_scene

from ..branches.path import sweep_for_branches
from ..branches.scene import DEFAULT_STEP, RESIDUAL_TOL
from ..analysis.critical import bisect_event
from ..analysis.order import count_rows
from .machine import header
from .records import FoldResult

BISECTION_RESOLUTION = 1e-4
FOLD_TOLERANCE = 1e-9


class NoFold(RuntimeError):
    """The continuation from the last minimum before the vanishing met no fold before the next
    push: the scene's vacancy does not vanish at a fold of its stable branch."""


def _last_before_vanish(scene, state):
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    steps = [s for s in state.steps if s.step in frames]
    rows0 = count_rows(frames[steps[0].step], scene.R)
    for k in range(1, len(steps)):
        if count_rows(frames[steps[k].step], scene.R) < rows0:
            return steps[k - 1], steps[k], frames[steps[k - 1].step], rows0
    raise ValueError(f"scene {scene.name!r}: the vacancy does not vanish within the sweep")


def _bisect(scene, lo, hi, pos, rows0):
    a, b, trials = bisect_event(scene, "vanish", pos, lo.strain, hi.strain, rows0=rows0,
                                resolution=BISECTION_RESOLUTION)
    return dict(bracket=[a, b], value=0.5 * (a + b), error=0.5 * (b - a), trials=trials)


def _continue(scene, lo, hi, pos):
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    x0 = pos.ravel()
    br = continue_branch(packing.system(x0), x0, lo.strain, ds=DEFAULT_STEP / 8,
                         p_max=hi.strain + scene.strain_step, max_folds=1, tol=RESIDUAL_TOL)
    if not br.folds or br.folds[0] is None:
        raise NoFold(f"no fold between the strains {lo.strain:g} and {hi.strain:g} (the continuation "
                     f"stopped: {br.stop_reason}): this scene's vacancy does not vanish at a fold "
                     "of its stable branch")
    f = br.folds[0]
    return dict(value=f.p, error=f.error, residual=f.residual, converged=f.converged,
                points=len(br.points), newton_iterations=f.n_iter)


def fold_benchmark(name="one-point", m=None, *, repeat=3, progress=None) -> FoldResult:
    """Time both methods on the named scene (module docstring). Returns the header, the sweep's
    time, each method's median time, value, error estimate and (bisection) bracket, whether the
    fold lies in the bracket, and the speed-up (a :class:`~validation.bench.records.FoldResult`)."""
    repeat = int(repeat)
    if repeat < 1:
        raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
    say = progress or (lambda msg: None)
    scene = named_scene(name, m=m)
    with blas_threads(1):
        head = header()
        say("warm-up (kernels)")
        run(named_scene(name, m=6, strain_max=0.02, stop="strain_max"))
        t0 = time.perf_counter()
        sc, state = sweep_for_branches(scene)
        t_sweep = time.perf_counter() - t0
        lo, hi, pos, rows0 = _last_before_vanish(sc, state)
        _bisect(sc, lo, hi, pos, rows0)
        _continue(sc, lo, hi, pos)
        times = {"bisection": [], "continuation": []}
        for r in range(repeat):
            t0 = time.perf_counter()
            bis = _bisect(sc, lo, hi, pos, rows0)
            times["bisection"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            con = _continue(sc, lo, hi, pos)
            times["continuation"].append(time.perf_counter() - t0)
            say(f"run {r + 1}/{repeat}: bisection {times['bisection'][-1]:.3f} s, "
                f"continuation {times['continuation'][-1]:.3f} s")
    med = {k: float(statistics.median(v)) for k, v in times.items()}
    a, b = bis["bracket"]
    return FoldResult.from_json(head | dict(
        benchmark="fold", scene=sc.to_dict(), n_particles=sc.n_particles, sweep_s=t_sweep,
        start_strain=lo.strain, next_strain=hi.strain,
        bisection=bis | dict(wall_s_median=med["bisection"], wall_s_all=times["bisection"],
                             resolution=BISECTION_RESOLUTION),
        continuation=con | dict(wall_s_median=med["continuation"],
                                wall_s_all=times["continuation"], tolerance=FOLD_TOLERANCE),
        fold_in_bracket=bool(a < con["value"] <= b),
        speedup=med["bisection"] / med["continuation"],
        finer_by=bis["error"] / max(con["error"], 1e-300),
        meets_target=bool(med["continuation"] < med["bisection"] and con["error"] < FOLD_TOLERANCE),
        repeat=repeat))
