"""Benchmarks of the relaxer: sweep wall time, run time against accuracy, and scaling with N.

Everything here measures and returns JSON-friendly dicts (numbers, strings, lists, None); the
command line (``vacfrac bench``, :mod:`report.cmd_bench`) writes them to ``report/bench/``.
Timings are wall-clock seconds (``time.perf_counter``) of work done in this process after the
numba kernels are compiled (loaded from the on-disk cache or compiled by a warm-up call), so they
measure the computation, not compilation. The machine may be shared: every result carries the load
average seen when it was taken (:func:`machine_info`).

Definitions used throughout

eps_vanish
    the strain of the first recorded step whose energy is below the previous step's (energy falls
    while the piston goes down only at a rearrangement: the vacancy's vanishing), or None.
force evaluations
    the sum over steps of ``Step.n_force_evals`` (energy + forces of the whole packing; a
    steepest-descent sweep over particles counts as one).
errors against the reference
    the reference is Newton with tol_abs = 1e-12 on the same scene. At each common strain eps_k:
    relative energy error |U_k - U_ref,k| / |U_ref,k| and position error max_i |x_i,k - x_ref,i,k|
    (units R). "max" is over all steps; "at" lists the energy error at the strains FIXED_STRAINS
    and "fixed_max" is its largest (the small-strain steps, where the energy is tiny, dominate
    "max"); "same branch" only over the steps below the smaller of the
    two eps_vanish (where both are on the branch with the vacancy), so that an early or late
    vanishing, which shows in ``eps_vanish_error``, does not mask the accuracy on the branch.
"""
from __future__ import annotations

import contextlib
import datetime
import math
import os
import platform
import resource
import statistics
import sys
import time
import tracemalloc

import numpy as np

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
#: Lattice widths m of the scaling study (n = m - 1): N = 105 ... 100 013 particles.
SCALING_MS = (11, 23, 45, 71, 100, 142, 224, 317, 1000)  # m = 1000: N = 1e6 (kernels only)


def _now():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def versions() -> dict:
    """Versions of Python, numpy, scipy, numba and of this code (sim.version.code_version)."""
    import numba
    import scipy

    from sim.version import code_version
    return dict(python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
                numba=numba.__version__, vacfrac=code_version())


def machine_info() -> dict:
    """The machine: platform, CPU, logical CPU count, load average (1, 5, 15 min) now, and the
    thread-count environment variables that change BLAS/LAPACK timings."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = [round(v, 2) for v in os.getloadavg()]
    except OSError:
        load = None
    threads = {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                          "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
               if k in os.environ}
    return dict(platform=platform.platform(), cpu=cpu, cpu_count=os.cpu_count(),
                load_average=load, thread_env=threads)


def blas_info() -> list | str:
    """The BLAS/LAPACK libraries loaded and their thread counts (threadpoolctl), or a string
    saying why that is unknown."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return "unknown (threadpoolctl not installed)"
    return [dict(library=d.get("internal_api"), version=d.get("version"),
                 num_threads=d.get("num_threads"), file=os.path.basename(d.get("filepath", "")))
            for d in threadpool_info() if d.get("user_api") == "blas"]


def blas_limit_available() -> bool:
    """True when BLAS threads can be limited at run time (threadpoolctl is importable)."""
    try:
        import threadpoolctl  # noqa: F401
    except ImportError:
        return False
    return True


def blas_threads(n):
    """Context manager limiting BLAS/LAPACK to ``n`` threads (threadpoolctl); ``None`` leaves the
    libraries as loaded, and so does a missing threadpoolctl (then set OPENBLAS_NUM_THREADS before
    starting; :func:`blas_info` in the result shows what was in force). Newton's banded Cholesky
    is jitted code and uses no BLAS; CHOLMOD (wide boxes) and the eigensolvers do. Small BLAS
    calls made often are where threads hurt: on a busy 2-core machine two OpenBLAS threads made
    LAPACK's banded Cholesky (used here before) 5 to 200 times slower than one (a thread waiting
    for a descheduled partner), so the benchmarks say which they used."""
    if n is None:
        return contextlib.nullcontext()
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"blas_threads must be None or an integer >= 1, got {n!r}")
    if not blas_limit_available():
        return contextlib.nullcontext()
    import scipy.linalg.lapack  # noqa: F401  load scipy's own OpenBLAS first: threadpoolctl
    import scipy.sparse.linalg  # noqa: F401  limits only the libraries loaded when it is called
    from threadpoolctl import threadpool_limits
    return threadpool_limits(n, user_api="blas")


def header() -> dict:
    """The common head of every benchmark result: date, machine, versions, BLAS threads."""
    return dict(date=_now(), machine=machine_info(), versions=versions(), blas=blas_info())


def eps_vanish(steps) -> float | None:
    """Strain of the first step whose energy is below the previous step's (see module docstring).

    steps: sequence of records with ``.strain`` and ``.energy`` (sim.protocol.Step), in order.

    >>> from types import SimpleNamespace as S
    >>> eps_vanish([S(strain=0.01, energy=1.0), S(strain=0.02, energy=2.0), S(strain=0.03, energy=1.5)])
    0.03
    >>> eps_vanish([S(strain=0.01, energy=1.0)]) is None
    True
    """
    for a, b in zip(steps, steps[1:]):
        if b.energy < a.energy:
            return float(b.strain)
    return None


def loglog_fit(x, y) -> dict:
    """Least-squares fit log y = p log x + log c; returns {"exponent": p, "prefactor": c}.

    >>> f = loglog_fit([10, 100, 1000], [2e-3, 2e-1, 2e1])
    >>> round(f["exponent"], 12), round(f["prefactor"], 12)
    (2.0, 2e-05)
    """
    lx = np.log(np.asarray(x, dtype=float))
    ly = np.log(np.asarray(y, dtype=float))
    if lx.size < 2 or not (np.all(np.isfinite(lx)) and np.all(np.isfinite(ly))):
        raise ValueError("loglog_fit: x and y need >= 2 positive finite points")
    p, b = np.polyfit(lx, ly, 1)
    return dict(exponent=float(p), prefactor=float(math.exp(b)))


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


# -- 1. the sweep --------------------------------------------------------------------------------
def sweep_scene(name="one-point", m=None, *, minimizer=None, tol_abs="default", tol_rel=None,
                verify=True, **overrides):
    """The scene a sweep benchmark times: ``named_scene(name, m=m, strain_max=0.10,
    stop="strain_max", ...)``: always the whole 0 to 10 % (the named cases otherwise stop 10 steps
    after the energy drop, which would make the work depend on where the drop falls).

    minimizer None keeps the Scene default ("newton"); tol_abs "default" keeps the Scene default
    (1e-9 E R) unless only ``tol_rel`` is given, which then is the only criterion (the paper's tau).
    """
    from sim.scene import named_scene
    kw = dict(strain_max=0.10, stop="strain_max", verify=bool(verify))
    if minimizer is not None:
        kw["minimizer"] = minimizer
    if tol_abs == "default":
        if tol_rel is not None:
            kw["tol_abs"] = None
    else:
        kw["tol_abs"] = tol_abs
    if tol_rel is not None:
        kw["tol_rel"] = tol_rel
    kw.update(overrides)
    return named_scene(name, m=m, **kw)


def _sweep_numbers(state) -> dict:
    steps = state.steps
    return dict(
        steps=len(steps),
        force_evaluations=int(sum(s.n_force_evals for s in steps)),
        iterations=int(sum(s.n_iter for s in steps)),
        final_energy=float(steps[-1].energy) if steps else None,
        eps_vanish=eps_vanish(steps),
        all_converged=bool(all(s.converged for s in steps)),
        n_unconverged=int(sum(not s.converged for s in steps)),
        reasons=sorted({s.reason for s in steps}),
        all_minima=(None if any(s.is_minimum is None for s in steps)
                    else bool(all(s.is_minimum for s in steps))),
        saddle_escapes=int(sum(s.saddle_escapes for s in steps)),
        max_fmax=float(max(s.fmax for s in steps)) if steps else None,
    )


def time_sweep(scene, repeat=3, warmup=True, progress=None) -> dict:
    """Time ``sim.protocol.run(scene)``: an untimed warm-up run (compiles or loads the kernels),
    then ``repeat`` timed runs. Returns wall_s_median, wall_s_min, wall_s_all, the counts of the
    last run (steps, force_evaluations, final_energy, eps_vanish, ...), whether the repeats were
    bit-identical (energies and final positions), the scene and the tolerances used."""
    from sim.protocol import run
    repeat = int(repeat)
    if repeat < 1:
        raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
    say = progress or (lambda msg: None)
    if warmup:
        say(f"warm-up run of {scene.name} m={scene.m} ({scene.minimizer})")
        run(scene)
    walls, states = [], []
    for r in range(repeat):
        t0 = time.perf_counter()
        st = run(scene)
        walls.append(time.perf_counter() - t0)
        states.append(st)
        say(f"run {r + 1}/{repeat}: {walls[-1]:.3f} s")
    ref = states[0]
    identical = all(np.array_equal([s.energy for s in st.steps], [s.energy for s in ref.steps])
                    and np.array_equal(st.pos_n2, ref.pos_n2) for st in states[1:])
    out = dict(wall_s_median=float(statistics.median(walls)), wall_s_min=float(min(walls)),
               wall_s_all=[float(w) for w in walls], repeat=repeat, warmup=bool(warmup),
               bit_identical_repeats=bool(identical))
    out.update(_sweep_numbers(states[-1]))
    out.update(minimizer=scene.minimizer, tolerances=dict(tol_abs=scene.tol_abs,
                                                           tol_rel=scene.tol_rel,
                                                           max_iter=scene.max_iter,
                                                           step_size=scene.step_size),
               verify=scene.verify, scene=scene.to_dict(), scene_key=scene.key(),
               n_particles=scene.n_particles)
    return out


def sweep_benchmark(name="one-point", m=None, *, minimizer=None, tol_abs="default", tol_rel=None,
                    verify=True, repeat=3, blas=None, progress=None, **overrides) -> dict:
    """``vacfrac bench sweep``: :func:`time_sweep` of :func:`sweep_scene` with ``blas`` BLAS
    threads (None: as loaded), with the header."""
    sc = sweep_scene(name, m, minimizer=minimizer, tol_abs=tol_abs, tol_rel=tol_rel,
                     verify=verify, **overrides)
    with blas_threads(blas):
        head = header()
        out = time_sweep(sc, repeat=repeat, progress=progress)
    return head | dict(benchmark="sweep", blas_threads_requested=blas,
                       blas_threads_applied=blas is not None and blas_limit_available()) | out


# -- 2. accuracy -------------------------------------------------------------------------------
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
    from sim.contact import Law
    from sim.minimize import verify_minimum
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
    from sim.protocol import run
    walls, st = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        st = run(scene)
        walls.append(time.perf_counter() - t0)
        if sum(walls) > budget_s:
            break
    return walls, st


def warm_up_kernels(progress=None) -> float:
    """Compile (or load from the numba cache) every kernel the sweeps use, on a tiny scene with each
    minimizer; returns the seconds it took."""
    from sim.protocol import run
    from sim.scene import named_scene
    t0 = time.perf_counter()
    for mz in ("newton", "fire", "sd"):
        run(named_scene("one-point", m=4, strain_step=1e-2, strain_max=0.02, minimizer=mz,
                        observables=("positions",), allow_unconverged=True))
    if progress:
        progress(f"kernels ready ({time.perf_counter() - t0:.1f} s)")
    return time.perf_counter() - t0


def accuracy_benchmark(configs=None, *, repeat=3, budget_s=10.0, blas=1, progress=None,
                       scene_overrides=None) -> dict:
    """Run time against error on the main scene (:data:`MAIN`), for each minimizer setting.

    configs: list of dicts of Scene fields (default :func:`accuracy_configs`); each run has
    allow_unconverged=True (a relaxation that hits max_iter or stalls is recorded, with its
    reason, not dropped); a setting without ``verify`` verifies (the Scene default); the states of
    an unverified run are certified afterwards, untimed (n_verified_minima, n_not_minima). Each
    setting is timed ``repeat`` times (fewer when the
    runs pass ``budget_s``); the reference (:data:`REFERENCE`) once more with positions.
    ``blas``: BLAS threads during the study (default 1, see :func:`blas_threads`).
    Returns the header, the reference's numbers, one entry per setting (wall_s_median,
    force_evaluations, errors as in the module docstring, Pareto flags) and the Pareto fronts
    of energy_rel_error_max against wall_s_median (``pareto``) and against force evaluations
    (``pareto_evals``, machine independent but blind to Newton's factorizations); the reference
    itself is left out of both.
    """
    with blas_threads(blas):
        return _accuracy(configs, repeat, budget_s, progress, scene_overrides) | dict(
            blas_threads_requested=blas,
            blas_threads_applied=blas is not None and blas_limit_available())


def _accuracy(configs, repeat, budget_s, progress, scene_overrides):
    from sim.protocol import run
    from sim.scene import named_scene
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
        ent.update(_sweep_numbers(st))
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
                       **_sweep_numbers(ref)),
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


# -- 3. scaling --------------------------------------------------------------------------------
def compressed_start(m, strain=0.02, name="one-point", **overrides):
    """The scene ``named_scene(name, m=m)`` (n = m - 1) and its start for one relaxation at
    ``strain``: the jittered lattice (sim.protocol.initial_state) with every y scaled by H / H0.
    Returns (scene, pos_n2 (N, 2), H)."""
    from sim.protocol import initial_state
    from sim.scene import named_scene
    sc = named_scene(name, m=m, **overrides)
    pos = initial_state(sc).pos_n2
    H = sc.height(strain)
    pos[:, 1] *= H / sc.H0
    return sc, pos, H


def _per_call(fun, min_time=0.2, max_calls=10000):
    """Seconds per call of fun(): median of batches, calls repeated until min_time is spent."""
    fun()
    t0 = time.perf_counter()
    fun()
    one = max(time.perf_counter() - t0, 1e-7)
    per_batch = max(1, min(max_calls, int(0.05 / one)))
    samples = []
    spent = 0.0
    while spent < min_time or len(samples) < 3:
        t0 = time.perf_counter()
        for _ in range(per_batch):
            fun()
        dt = time.perf_counter() - t0
        samples.append(dt / per_batch)
        spent += dt
    return float(statistics.median(samples)), float(min(samples))


def _rss_mb():
    """Peak resident set size of this process so far (MB; Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / (1024.0 if sys.platform != "darwin"
                                                                 else 1024.0 ** 2)


def relaxation_record(scene, pos_n2, H, *, minimizer="fire", tol_abs=1e-9, tol_rel=None,
                      max_iter=2_000_000, trace_memory=False) -> dict:
    """Time one ``sim.minimize.relax`` of pos_n2 at height H with the scene's law; with
    ``trace_memory``, a second, untimed relaxation under tracemalloc gives the peak of the
    Python/numpy allocations (numba's, CHOLMOD's and QDLDL's own are not seen: see peak_rss_mb)."""
    from sim.contact import Law
    from sim.minimize import relax
    law = Law.from_scene(scene)
    kw = dict(method=minimizer, tol_abs=tol_abs, tol_rel=tol_rel, max_iter=max_iter,
              skin=scene.skin)
    t0 = time.perf_counter()
    r = relax(pos_n2, scene.W, H, law, **kw)
    wall = time.perf_counter() - t0
    out = dict(minimizer=minimizer, tol_abs=tol_abs, tol_rel=tol_rel, wall_s=float(wall),
               n_iter=int(r.n_iter), force_evaluations=int(r.n_force_evals),
               converged=bool(r.converged), reason=r.reason, fmax=float(r.fmax),
               fmax_initial=float(r.fmax_initial), energy=float(r.energy),
               n_fallback=int(r.n_fallback), peak_rss_mb=float(_rss_mb()))
    if trace_memory:
        tracemalloc.start()
        relax(pos_n2, scene.W, H, law, **kw)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        out["tracemalloc_peak_mb"] = float(peak / 2 ** 20)
    return out


def newton_factorization_record(scene, pos_n2, H) -> dict:
    """Time one Hessian assembly + factorization (sim.factor.factorize) at pos_n2: the unit cost
    of a Newton iteration (an indefinite Hessian costs a ladder of up to 12 more); then one
    LDL^T of the same Hessian (``inertia=True``), which counts its negative eigenvalues."""
    from sim.contact import Law
    from sim.factor import factorize
    from sim.neighbours import cell_list_pairs
    law = Law.from_scene(scene)
    i_p, j_p = cell_list_pairs(pos_n2, scene.W, H, 2.0 * scene.R + scene.skin)
    names = {"banded": "banded Cholesky (sim.band.band_cholesky)",
             "cholmod": "supernodal sparse Cholesky, AMD order (CHOLMOD via cvxopt)",
             "ldl": "sparse LDL^T, AMD order (QDLDL)"}
    t0 = time.perf_counter()
    fac = factorize(pos_n2, i_p, j_p, scene.W, H, *law.args())
    wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    ldl = factorize(pos_n2, i_p, j_p, scene.W, H, *law.args(), inertia=True)
    wall_ldl = time.perf_counter() - t0
    return dict(wall_s=float(wall), kind=fac.kind, factorization=names[fac.kind],
                positive_definite=bool(fac.positive_definite), n_dof=int(fac.n_dof),
                n_negative_eigenvalues=int(ldl.n_negative), inertia_by=names["ldl"],
                inertia_wall_s=float(wall_ldl), half_bandwidth=int(fac.kd))


def kernel_timings(scene, pos_n2, H) -> dict:
    """Seconds per force evaluation (sim.forcefield.energy_forces, pair list prebuilt once) and per
    cell-list build (sim.neighbours.cell_list_pairs, rcut = 2R + skin), and the pair count."""
    from sim.contact import Law
    from sim.forcefield import energy_forces
    from sim.neighbours import cell_list_pairs
    law = Law.from_scene(scene)
    rcut = 2.0 * scene.R + scene.skin
    i_p, j_p = cell_list_pairs(pos_n2, scene.W, H, rcut)
    f = np.zeros_like(pos_n2)
    args = law.args()
    t_f, t_f_min = _per_call(lambda: energy_forces(pos_n2, i_p, j_p, scene.W, H, *args, f))
    t_c, t_c_min = _per_call(lambda: cell_list_pairs(pos_n2, scene.W, H, rcut))
    tracemalloc.start()
    cell_list_pairs(pos_n2, scene.W, H, rcut)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return dict(force_eval_s=t_f, force_eval_s_min=t_f_min, cell_list_s=t_c,
                cell_list_s_min=t_c_min, n_pairs=int(len(i_p)),
                cell_list_tracemalloc_mb=float(peak / 2 ** 20))


def quasi_static_push_record(m=317, strain=0.02, step=1e-3, *, cache_dir=None,
                             progress=None) -> dict:
    """The protocol's own relaxation at ``strain`` of the one-point scene of width m (n = m - 1;
    N = 100 013 for m = 317): the verified minimum at ``strain - step``, reached by the
    quasi-static sweep from eps = 0 (sim.protocol.run, checkpointed under ``cache_dir`` so it is
    computed once per code version and resumed if interrupted), pushed by one step (every y
    rescaled by H_new / H_old) and relaxed by Newton to a max force of 1e-9 with the minimum
    verified (one sim.protocol.advance, timed). The chord operator of that push (the factor of
    the previous minimum's Hessian, which a running sweep has from verifying it) is computed
    before the clock starts and timed on its own (chord_factor_s). Also returns the cost of
    every push of the preparation sweep as measured when it ran, and what the push did
    (``rearrangement``: rows before and after by validation.order.count_rows, the rows of the
    built lattice, and how many particles moved more than R / 2 and R / 10 from the previous
    minimum)."""
    from pathlib import Path

    from sim.contact import Law
    from sim.protocol import SweepCache, advance, blas_threads, chord_factor, run
    from sim.scene import named_scene
    from sim.store import Checkpoint
    say = progress or (lambda msg: None)
    n_prep = int(round(strain / step)) - 1
    if n_prep < 1:
        raise ValueError(f"strain / step must be >= 2 (a push from a relaxed state), got "
                         f"strain={strain}, step={step}")
    prep = named_scene("one-point", m=m, strain_step=step, strain_max=n_prep * step,
                       stop="strain_max")
    law = Law.from_scene(prep)
    ck = None
    if cache_dir is not None:
        folder = Path(cache_dir) / f"push-{prep.key()}"
        folder.mkdir(parents=True, exist_ok=True)
        ck = Checkpoint(folder, prep)
    done = ck.load() if ck is not None else None
    cached = done is not None and done.finished
    say(f"quasi-static push at N = {prep.n_particles}: preparation sweep to "
        f"{n_prep * step * 100:g} % ({'cached' if cached else 'running'})")

    def tick(st):
        s = st.steps[-1]
        say(f"  prep {s.strain * 100:5.2f} %: {s.wall_s:6.2f} s, {s.n_iter} iterations, "
            f"minimum {s.is_minimum}")
    t0 = time.perf_counter()
    state = run(prep, checkpoint=ck, progress=tick)
    prep_wall = time.perf_counter() - t0
    sc = prep.replace(strain_max=(n_prep + 1) * step)
    with blas_threads(1):
        t0 = time.perf_counter()
        cache = SweepCache()
        chord = chord_factor(sc, state, law, cache)
        chord_s = time.perf_counter() - t0
        cache.step, cache.factor = state.step, chord
        t0 = time.perf_counter()
        new = advance(sc, state, law, cache)
        wall = time.perf_counter() - t0
    s = new.steps[-1]
    walls = [st.wall_s for st in state.steps]
    from .order import count_rows
    moved = np.hypot(*(new.pos_n2 - state.pos_n2).T)  # from the previous minimum, not the push
    rearrangement = dict(rows_before=int(count_rows(state.pos_n2, prep.R)),
                         rows_after=int(count_rows(new.pos_n2, prep.R)),
                         rows_at_start=int(prep.n),
                         energy_before_push=float(state.steps[-1].energy),
                         moved_over_half_R=int(np.sum(moved > 0.5 * prep.R)),
                         moved_over_tenth_R=int(np.sum(moved > 0.1 * prep.R)),
                         max_move_R=float(np.max(moved) / prep.R))
    say(f"  push to {s.strain * 100:g} %: {wall:.2f} s, {s.n_iter} iterations, "
        f"{s.n_force_evals} force evaluations, minimum {s.is_minimum}")
    return dict(N=int(prep.n_particles), m=int(m), n=int(prep.n), strain=float(s.strain),
                strain_step=float(step), wall_s=float(wall), chord_factor_s=float(chord_s),
                n_iter=int(s.n_iter), force_evaluations=int(s.n_force_evals),
                converged=bool(s.converged), reason=s.reason, is_minimum=s.is_minimum,
                saddle_escapes=int(s.saddle_escapes), fmax=float(s.fmax), energy=float(s.energy),
                tol_abs=prep.tol_abs, target_s=30.0, rearrangement=rearrangement,
                meets_target=bool(s.converged and s.is_minimum and wall < 30.0),
                start=f"the verified minimum at {n_prep * step * 100:g} % of the quasi-static "
                      f"sweep, y rescaled by H_new / H_old (sim.protocol.advance)",
                preparation=dict(steps=len(walls), cached=bool(cached),
                                 wall_s_this_run=float(prep_wall), wall_s_sum=float(sum(walls)),
                                 wall_s_median=float(statistics.median(walls)),
                                 wall_s_max=float(max(walls)),
                                 strain=[float(st.strain) for st in state.steps],
                                 wall_s=[float(w) for w in walls],
                                 n_iter=[int(st.n_iter) for st in state.steps],
                                 saddle_escapes=int(sum(st.saddle_escapes for st in state.steps)),
                                 all_minima=bool(all(st.is_minimum for st in state.steps))))


def scaling_benchmark(ms=SCALING_MS, *, strain=0.02, minimizers=("fire", "newton"),
                      tol_abs=1e-9, relax_max_n=None, big_m=317, big_minimizer="fire",
                      big_max_iter=20000, blas=1, push=True, cache_dir=None,
                      progress=None) -> dict:
    """Cost against N: per force evaluation, per cell-list build and per relaxation (from the
    affinely compressed jittered lattice at ``strain``, each minimizer in ``minimizers`` up to
    N = ``relax_max_n[minimizer]``, at most SERIES_MAX_ITER iterations), with log-log exponents
    fitted over the measured N (converged relaxations only); peak memory. Then the single relaxation of the ``big_m`` scene (N = 100 013 for m = 317) with
    ``big_minimizer``, capped at ``big_max_iter`` iterations (an unconverged result says so and
    gives the max force reached). ``blas``: BLAS threads (default 1, see :func:`blas_threads`).
    ``push``: also the protocol's own relaxation at ``strain`` of the ``big_m`` scene
    (:func:`quasi_static_push_record`, its preparation sweep cached under ``cache_dir``), as
    "big_push".
    """
    with blas_threads(blas):
        out = _scaling(ms, strain, minimizers, tol_abs, relax_max_n, big_m, big_minimizer,
                       big_max_iter, progress)
        if push:
            out["big_push"] = quasi_static_push_record(big_m, strain, cache_dir=cache_dir,
                                                       progress=progress)
        return out | dict(
            blas_threads_requested=blas,
            blas_threads_applied=blas is not None and blas_limit_available())


#: Largest N of the scaling series for which each minimizer's relaxation is timed (FIRE needs
#: ~N^0.7 iterations, Newton from the affine start ~N^0.5 iterations each with a ladder of shifted
#: factorizations; beyond these sizes one relaxation takes minutes).
RELAX_MAX_N = {"fire": 1.1e4, "newton": 1.1e4, "sd": 3e3}
#: Iteration cap of one relaxation of the scaling series (the Scene default): FIRE from the affine
#: start needs ~4e4 iterations at N = 1e4 and more than 2e5 at N = 1e5.
SERIES_MAX_ITER = 200000


def _scaling(ms, strain, minimizers, tol_abs, relax_max_n, big_m, big_minimizer, big_max_iter,
             progress):
    say = progress or (lambda msg: None)
    limits = dict(RELAX_MAX_N)
    limits.update(relax_max_n or {})
    warm_up_kernels(say)
    head = header()
    rows = []
    t_all = time.perf_counter()
    for m in ms:
        sc, pos, H = compressed_start(m, strain)
        row = dict(m=int(m), n=int(sc.n), N=int(len(pos)), strain=float(strain))
        row.update(kernel_timings(sc, pos, H))
        say(f"N = {row['N']:6d}: force eval {row['force_eval_s'] * 1e3:.3f} ms, "
            f"cell list {row['cell_list_s'] * 1e3:.3f} ms")
        row["relax"] = {}
        for mz in minimizers:
            if row["N"] > limits.get(mz, math.inf):
                continue
            rec = relaxation_record(sc, pos, H, minimizer=mz, tol_abs=tol_abs,
                                    max_iter=SERIES_MAX_ITER, trace_memory=row["N"] <= 5e3)
            row["relax"][mz] = rec
            say(f"           relax {mz}: {rec['wall_s']:.2f} s, {rec['n_iter']} iterations, "
                f"{rec['reason']}")
        row["peak_rss_mb"] = float(_rss_mb())
        rows.append(row)
    N = [r["N"] for r in rows]
    fits = dict(force_eval=loglog_fit(N, [r["force_eval_s"] for r in rows]),
                cell_list=loglog_fit(N, [r["cell_list_s"] for r in rows]))
    for mz in minimizers:
        done = [r for r in rows if mz in r["relax"] and r["relax"][mz]["converged"]]
        if len(done) >= 2:  # converged relaxations only
            fits[f"relax_{mz}"] = loglog_fit([r["N"] for r in done],
                                             [r["relax"][mz]["wall_s"] for r in done])
            fits[f"relax_{mz}"]["N_range"] = [done[0]["N"], done[-1]["N"]]
            fits[f"iterations_{mz}"] = loglog_fit([r["N"] for r in done],
                                                  [r["relax"][mz]["n_iter"] for r in done])
    sc, pos, H = compressed_start(big_m, strain)
    say(f"big relaxation N = {len(pos)} with {big_minimizer} (at most {big_max_iter} iterations)")
    big = relaxation_record(sc, pos, H, minimizer=big_minimizer, tol_abs=tol_abs,
                            max_iter=big_max_iter)
    big.update(N=int(len(pos)), m=int(big_m), n=int(sc.n), strain=float(strain),
               max_iter=int(big_max_iter), s_per_iteration=big["wall_s"] / max(big["n_iter"], 1),
               start="affinely compressed jittered lattice (sim.protocol.initial_state, y scaled "
               "by H/H0), one-point vacancy", target_s=30.0,
               meets_target=bool(big["converged"] and big["wall_s"] < 30.0))
    say(f"           {big['wall_s']:.1f} s, {big['n_iter']} iterations, {big['reason']}, "
        f"max force {big['fmax']:.3g} (from {big['fmax_initial']:.3g})")
    big["newton_one_factorization"] = newton_factorization_record(sc, pos, H)
    say(f"           one Newton factorization at this N: "
        f"{big['newton_one_factorization']['wall_s']:.1f} s "
        f"({big['newton_one_factorization']['kind']}; "
        f"{big['newton_one_factorization']['n_negative_eigenvalues']} negative eigenvalues at "
        f"the start)")
    return head | dict(benchmark="scaling", strain=float(strain), tol_abs=tol_abs,
                       relax_max_n=limits, rows=rows, fits=fits, big_relaxation=big,
                       total_s=float(time.perf_counter() - t_all),
                       memory_note="peak_rss_mb is the process's peak resident set so far "
                       "(sizes run in increasing order, so it bounds the peak at that N); "
                       "tracemalloc_peak_mb counts Python/numpy allocations only (not numba's, "
                       "CHOLMOD's or QDLDL's)")
