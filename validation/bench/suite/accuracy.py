"""The accuracy benchmark: run time against error on the paper's main scene, for each minimizer
setting (``vacfrac bench accuracy``).

Errors against the reference

    the reference is Newton with tol_abs = 1e-12 on the same scene. At each common strain eps_k:
    relative energy error |U_k - U_ref,k| / |U_ref,k| and position error max_i |x_i,k - x_ref,i,k|
    (units R). "max" is over all steps; "at" lists the energy error at the strains FIXED_STRAINS
    and "fixed_max" is its largest (the small-strain steps, where the energy is tiny, dominate
    "max"); "same branch" only over the steps below the smaller of the two eps_vanish
    (:func:`validation.bench.suite.sweep.eps_vanish`: where both are on the branch with the vacancy),
    so that an early or late vanishing, which shows in ``eps_vanish_error``, does not mask the
    accuracy on the branch.
"""
from __future__ import annotations

import math
import statistics
import time

import numpy as np

from sim.contact import Law
from sim.minimizers.minimize import verify_minimum
from sim.protocol import blas_threads, run
from sim.scene import named_scene

from ..machine import header
from ..records import AccuracyResult
from .sweep import eps_vanish, sweep_numbers, warm_up_kernels

#: The paper's main case for the accuracy study (SCENE.md): m = 20, n = 19, one-point vacancy,
#: 0 to 10 % strain in steps of 0.1 %.
MAIN = dict(name="one-point", m=20, strain_max=0.10, strain_step=1e-3, stop="strain_max")
#: Reference for the accuracy study: Newton to a max force of 1e-12 E R, every state verified.
REFERENCE = dict(minimizer="newton", tol_abs=1e-12, tol_rel=None, verify=True)
#: The paper's steepest descent: step sizes s (units R) and relative tolerances tau.
SD_STEPS = (5e-4, 1e-3, 5e-3)
SD_TAUS = (1e-1, 1e-2, 1e-3, 1e-4)
#: Smaller tau, run for s = 1e-3 only (time: each costs ~10 s on the main scene).
SD_EXTRA_TAUS = (1e-5,)
#: Strains at which the accuracy study also reports the energy error (the vanishing is at ~6.6 %).
FIXED_STRAINS = (0.02, 0.04, 0.06, 0.08, 0.10)
#: Absolute tolerances (E R) for FIRE and Newton.
ABS_TOLS = (1e-6, 1e-8, 1e-10, 1e-12)
#: Iteration cap of one steepest-descent relaxation in the accuracy study: at small tau the
#: descent near the instability needs more; the run then records reason "max_iter" (not dropped).
SD_MAX_ITER = 20000


def pareto_front(cost, error) -> list[bool]:
    """Which points are Pareto optimal when both ``cost`` and ``error`` are to be minimized: a
    point is on the front unless another has cost <= and error <= with at least one strict.
    None or NaN entries are never on the front (and never dominate).

    >>> pareto_front([1, 2, 3, 4], [5, 1, 2, 0.5])
    [True, True, False, True]
    """
    pts = [(float(c), float(e)) if c is not None and e is not None else (math.nan, math.nan)
           for c, e in zip(cost, error)]
    ok = [math.isfinite(c) and math.isfinite(e) for c, e in pts]
    out = []
    for a, (ca, ea) in enumerate(pts):
        if not ok[a]:
            out.append(False)
            continue
        dominated = any(ok[b] and cb <= ca and eb <= ea and (cb < ca or eb < ea)
                        for b, (cb, eb) in enumerate(pts) if b != a)
        out.append(not dominated)
    return out


def accuracy_configs(sd_taus=SD_TAUS, sd_steps=SD_STEPS, abs_tols=ABS_TOLS,
                     sd_extra_taus=SD_EXTRA_TAUS) -> list[dict]:
    """The minimizer settings of the accuracy study (module constants by default), each a dict
    of Scene fields: the paper's steepest descent over step sizes and tau, unverified as the
    paper ran it (``sd_extra_taus`` only for s = 1e-3); FIRE and Newton over absolute tolerances,
    each unverified and verified (verified runs leave saddles, as the reference does, so their
    difference from it is the tolerance's alone)."""
    out = []
    for s in sd_steps:
        for tau in tuple(sd_taus) + (tuple(sd_extra_taus) if s == 1e-3 else ()):
            out.append(dict(minimizer="sd", step_size=s, tol_rel=tau, tol_abs=None,
                            max_iter=SD_MAX_ITER, verify=False))
    for verify in (False, True):
        for mz in ("fire", "newton"):
            for t in abs_tols:
                out.append(dict(minimizer=mz, tol_abs=t, tol_rel=None, verify=verify))
    return out


def _label(c) -> str:
    v = " verified" if c.get("verify", True) else ""
    if c["minimizer"] == "sd":
        return f"sd s={c['step_size']:g} tau={c['tol_rel']:g}{v}"
    return f"{c['minimizer']} tol_abs={c['tol_abs']:g}{v}"


def _certify(scene, state) -> dict:
    """Untimed check of every final state of a sweep run without verification: is its Hessian
    positive definite (a minimum)? Returns counts."""
    law = Law.from_scene(scene)
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    n_min = n_not = 0
    for s in state.steps:
        if s.step not in frames:
            continue
        ok = verify_minimum(frames[s.step], scene.W, s.H, law, scene.skin).positive_definite
        n_min += bool(ok)
        n_not += not ok
    return dict(n_verified_minima=n_min, n_not_minima=n_not)


def _errors(state, ref_state) -> dict:
    e = np.array([s.energy for s in state.steps])
    e_ref = np.array([s.energy for s in ref_state.steps])
    n = min(len(e), len(e_ref))
    rel = np.abs(e[:n] - e_ref[:n]) / np.abs(e_ref[:n])
    f = {fr.step: fr.pos_n2 for fr in state.frames if fr.pos_n2 is not None}
    f_ref = {fr.step: fr.pos_n2 for fr in ref_state.frames if fr.pos_n2 is not None}
    steps = [s.step for s in ref_state.steps[:n]]
    dpos = np.array([float(np.max(np.hypot(*(f[k] - f_ref[k]).T))) if k in f and k in f_ref
                     else math.nan for k in steps])
    ev, ev_ref = eps_vanish(state.steps), eps_vanish(ref_state.steps)
    lim = min(v for v in (ev, ev_ref, math.inf) if v is not None)
    strains = np.array([s.strain for s in ref_state.steps[:n]])
    same = strains < lim - 1e-12
    at = {}
    for eps in FIXED_STRAINS:
        k = int(np.argmin(np.abs(strains - eps))) if n else None
        if k is not None and abs(strains[k] - eps) < 1e-9:
            at[f"{eps:g}"] = float(rel[k])
    return dict(
        energy_rel_error_at=at,
        energy_rel_error_fixed_max=max(at.values()) if at else None,
        energy_rel_error_max=float(np.max(rel)) if n else None,
        energy_rel_error_max_same_branch=float(np.max(rel[same])) if same.any() else None,
        position_error_max=float(np.nanmax(dpos)) if n else None,
        position_error_max_same_branch=float(np.nanmax(dpos[same])) if same.any() else None,
        eps_vanish=ev,
        eps_vanish_error=(None if ev is None or ev_ref is None else float(ev - ev_ref)),
        vanish_missing=(ev is None) != (ev_ref is None),
        n_compared=int(n),
    )


def _timed_runs(scene, repeat, budget_s):
    """``repeat`` timed runs of the scene, fewer if their total passes ``budget_s`` (at least 1)."""
    walls, st = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        st = run(scene)
        walls.append(time.perf_counter() - t0)
        if sum(walls) > budget_s:
            break
    return walls, st


def accuracy_benchmark(configs=None, *, repeat=3, budget_s=10.0, blas=1, progress=None,
                       scene_overrides=None) -> AccuracyResult:
    """Run time against error on the main scene (:data:`MAIN`), for each minimizer setting.

    configs: list of dicts of Scene fields (default :func:`accuracy_configs`); each run has
    allow_unconverged=True (a relaxation that hits max_iter or stalls is recorded, with its
    reason, not dropped); a setting without ``verify`` verifies (the Scene default); the states of
    an unverified run are certified afterwards, untimed (n_verified_minima, n_not_minima). Each
    setting is timed ``repeat`` times (fewer when the
    runs pass ``budget_s``); the reference (:data:`REFERENCE`) once more with positions.
    ``blas``: BLAS threads during the study (default 1, see :func:`sim.protocol.blas_threads`).
    Returns the header, the reference's numbers, one entry per setting (wall_s_median,
    force_evaluations, errors as in the module docstring, Pareto flags) and the Pareto fronts
    of energy_rel_error_max against wall_s_median (``pareto``) and against force evaluations
    (``pareto_evals``, machine independent but blind to Newton's factorizations); the reference
    itself is left out of both. The :class:`~validation.bench.records.AccuracyResult`.
    """
    with blas_threads(blas):
        return AccuracyResult.from_json(_accuracy(configs, repeat, budget_s, progress, scene_overrides)
                                        | dict(blas_threads_requested=blas,
                                               blas_threads_applied=blas is not None))


def _accuracy(configs, repeat, budget_s, progress, scene_overrides):
    say = progress or (lambda msg: None)
    configs = accuracy_configs() if configs is None else list(configs)
    base = dict(MAIN)
    base.update(scene_overrides or {})
    name = base.pop("name")
    m = base.pop("m")
    warm = warm_up_kernels(say)
    ref_scene = named_scene(name, m=m, observables=("positions",), **(base | REFERENCE))
    t0 = time.perf_counter()
    ref = run(ref_scene)
    ref_wall = time.perf_counter() - t0
    say(f"reference {_label(REFERENCE)}: {ref_wall:.2f} s, eps_vanish {eps_vanish(ref.steps)}")
    entries = []
    t_all = time.perf_counter()
    for c in configs:
        c = dict(c)
        c.setdefault("verify", True)
        sc = named_scene(name, m=m, observables=("positions",), allow_unconverged=True,
                         **(base | c))
        walls, st = _timed_runs(sc, repeat, budget_s)
        ent = dict(label=_label(c), minimizer=sc.minimizer, step_size=sc.step_size,
                   tol_rel=sc.tol_rel, tol_abs=sc.tol_abs, max_iter=sc.max_iter,
                   verify=sc.verify, wall_s_median=float(statistics.median(walls)),
                   wall_s_min=float(min(walls)), n_timed=len(walls))
        ent.update(sweep_numbers(st))
        ent.update(_errors(st, ref))
        if not sc.verify:
            ent.update(_certify(sc, st))
        ent["is_reference"] = (sc.minimizer == REFERENCE["minimizer"]
                               and sc.tol_abs == REFERENCE["tol_abs"] and sc.tol_rel is None
                               and sc.verify == REFERENCE["verify"])
        if not ent["all_converged"]:
            ent["note"] = (f"{ent['n_unconverged']} of {ent['steps']} relaxations did not converge "
                           f"(reasons {ent['reasons']}; max_iter {sc.max_iter}): recorded as is")
        entries.append(ent)
        say(f"{ent['label']:<32s} {ent['wall_s_median']:8.3f} s  evals {ent['force_evaluations']:8d}  "
            f"dE/E {ent['energy_rel_error_max']:.2e}  dx {ent['position_error_max']:.2e}  "
            f"eps_v {ent['eps_vanish']}  {'ok' if ent['all_converged'] else 'UNCONVERGED'}")
    cand = [not e["is_reference"] for e in entries]
    flags = pareto_front([e["wall_s_median"] if ok else None for e, ok in zip(entries, cand)],
                         [e["energy_rel_error_max"] if ok else None for e, ok in zip(entries, cand)])
    flags_ev = pareto_front([e["force_evaluations"] if ok else None for e, ok in zip(entries, cand)],
                            [e["energy_rel_error_max"] if ok else None
                             for e, ok in zip(entries, cand)])
    for e, f, fe in zip(entries, flags, flags_ev):
        e["pareto"] = bool(f)
        e["pareto_evals"] = bool(fe)
    front = sorted((e for e in entries if e["pareto"]), key=lambda e: e["wall_s_median"])
    return header() | dict(
        benchmark="accuracy",
        scene=ref_scene.replace(observables=()).to_dict() | {"minimizer": "(per entry)"},
        n_particles=ref_scene.n_particles,
        verify="per entry (key verify); the reference verifies",
        allow_unconverged=True,
        repeat=int(repeat), budget_s_per_setting=float(budget_s),
        warm_up_s=float(warm),
        reference=dict(label=_label(REFERENCE), wall_s=float(ref_wall),
                       **sweep_numbers(ref)),
        entries=entries,
        pareto_front=[dict(label=e["label"], wall_s_median=e["wall_s_median"],
                           energy_rel_error_max=e["energy_rel_error_max"],
                           eps_vanish_error=e["eps_vanish_error"]) for e in front],
        pareto_axes=["wall_s_median", "energy_rel_error_max"],
        pareto_front_evals=[dict(label=e["label"], force_evaluations=e["force_evaluations"],
                                 energy_rel_error_max=e["energy_rel_error_max"])
                            for e in sorted((e for e in entries if e["pareto_evals"]),
                                            key=lambda e: e["force_evaluations"])],
        total_s=float(time.perf_counter() - t_all + ref_wall),
    )
