"""The scaling benchmark: cost against the number of particles N (``vacfrac bench scaling``).

Per force evaluation, per cell-list build and per relaxation from the affinely compressed jittered
lattice, with log-log exponents fitted over N; one relaxation of N = 100 013 particles; and the
protocol's own relaxation of one quasi-static push at that N (:func:`quasi_static_push_record`).
Timings as in :mod:`validation.bench.suite.sweep` (kernels compiled first).
"""
from __future__ import annotations

import math
import resource
import statistics
import sys
import time
import tracemalloc
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.contact import Law
from sim.linalg.factor import factorize
from sim.forcefield import energy_forces
from sim.minimizers.minimize import relax
from sim.neighbours import cell_list_pairs
from sim.protocol import advance, blas_threads, chord_factor, initial_state, run
from sim.sweep_state import SweepCache
from sim.scene import named_scene
from sim.store.checkpoint import Checkpoint

from validation.analysis.order import count_rows
from ..machine import header
from ..records import ScalingResult
from .sweep import warm_up_kernels

#: Lattice widths m of the scaling study (n = m - 1): N = 105 ... 100 013 particles.
SCALING_MS = (11, 23, 45, 71, 100, 142, 224, 317, 1000)  # m = 1000: N = 1e6 (kernels only)
#: Largest N of the scaling series for which each minimizer's relaxation is timed (FIRE needs
#: ~N^0.7 iterations, Newton from the affine start ~N^0.5 iterations each with a ladder of shifted
#: factorizations; beyond these sizes one relaxation takes minutes).
RELAX_MAX_N = {"fire": 1.1e4, "newton": 1.1e4, "sd": 3e3}
#: Iteration cap of one relaxation of the scaling series (the Scene default): FIRE from the affine
#: start needs ~4e4 iterations at N = 1e4 and more than 2e5 at N = 1e5.
SERIES_MAX_ITER = 200000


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


def compressed_start(m, strain=0.02, name="one-point", **overrides):
    """The scene ``named_scene(name, m=m)`` (n = m - 1) and its start for one relaxation at
    ``strain``: the jittered lattice (sim.protocol.initial_state) with every y scaled by H / H0.
    Returns (scene, pos_n2 (N, 2), H)."""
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
    """Time one ``sim.minimizers.minimize.relax`` of pos_n2 at height H with the scene's law; with
    ``trace_memory``, a second, untimed relaxation under tracemalloc gives the peak of the
    Python/numpy allocations (numba's, CHOLMOD's and QDLDL's own are not seen: see peak_rss_mb)."""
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
    """Time one Hessian assembly + factorization (sim.linalg.factor.factorize) at pos_n2: the unit cost
    of a Newton iteration (an indefinite Hessian costs a ladder of up to 12 more); then one
    LDL^T of the same Hessian (``inertia=True``), which counts its negative eigenvalues."""
    law = Law.from_scene(scene)
    i_p, j_p = cell_list_pairs(pos_n2, scene.W, H, 2.0 * scene.R + scene.skin)
    names = {"banded": "banded Cholesky (sim.linalg.band.band_cholesky)",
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
    (``rearrangement``: rows before and after by validation.analysis.order.count_rows, the rows of the
    built lattice, and how many particles moved more than R / 2 and R / 10 from the previous
    minimum)."""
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
        ck = Checkpoint(folder, prep, stale="restart")  # a cache: a stale one is recomputed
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
        prep_steps = list(state.steps)  # advance appends the new step to state's lists
        t0 = time.perf_counter()
        new = advance(sc, state, law, cache)
        wall = time.perf_counter() - t0
    s = new.steps[-1]
    walls = [st.wall_s for st in prep_steps]
    moved = np.hypot(*(new.pos_n2 - state.pos_n2).T)  # from the previous minimum, not the push
    rearrangement = dict(rows_before=int(count_rows(state.pos_n2, prep.R)),
                         rows_after=int(count_rows(new.pos_n2, prep.R)),
                         rows_at_start=int(prep.n),
                         energy_before_push=float(prep_steps[-1].energy),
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
                                 strain=[float(st.strain) for st in prep_steps],
                                 wall_s=[float(w) for w in walls],
                                 n_iter=[int(st.n_iter) for st in prep_steps],
                                 saddle_escapes=int(sum(st.saddle_escapes for st in prep_steps)),
                                 all_minima=bool(all(st.is_minimum for st in prep_steps))))


@dataclass(frozen=True)
class ScalingSettings:
    """What :func:`scaling_benchmark` measures: the widths ``ms`` of the series (n = m - 1), the
    ``strain`` of the compressed start, the ``minimizers`` timed in the series with their max
    force ``tol_abs`` and largest N (``relax_max_n``: {minimizer: N}, over RELAX_MAX_N; None: those
    alone), the single large relaxation (width ``big_m``, ``big_minimizer``, at most
    ``big_max_iter`` iterations), the BLAS threads ``blas`` (None: as loaded) and whether the
    protocol's own push (``push``) is timed."""

    ms: tuple = SCALING_MS
    strain: float = 0.02
    minimizers: tuple = ("fire", "newton")
    tol_abs: float = 1e-9
    relax_max_n: dict | None = None
    big_m: int = 317
    big_minimizer: str = "fire"
    big_max_iter: int = 20000
    blas: int | None = 1
    push: bool = True


def scaling_benchmark(settings: ScalingSettings = ScalingSettings(), *, cache_dir=None,
                      progress=None) -> ScalingResult:
    """Cost against N (``settings``: :class:`ScalingSettings`): per force evaluation, per
    cell-list build and per relaxation (from the affinely compressed jittered lattice at
    ``strain``, each minimizer in ``minimizers`` up to N = ``relax_max_n[minimizer]``, at most
    SERIES_MAX_ITER iterations), with log-log exponents fitted over the measured N (converged
    relaxations only); peak memory. Then the single relaxation of the ``big_m`` scene (N = 100 013
    for m = 317) with ``big_minimizer``, capped at ``big_max_iter`` iterations (an unconverged
    result says so and gives the max force reached). ``blas``: BLAS threads (default 1, see
    :func:`sim.protocol.blas_threads`). ``push``: also the protocol's own relaxation at ``strain``
    of the ``big_m`` scene (:func:`quasi_static_push_record`, its preparation sweep cached under
    ``cache_dir``), as "big_push". The :class:`~validation.bench.records.ScalingResult`.
    """
    s = settings
    with blas_threads(s.blas):
        out = _scaling(s, progress)
        if s.push:
            out["big_push"] = quasi_static_push_record(s.big_m, s.strain, cache_dir=cache_dir,
                                                       progress=progress)
        return ScalingResult.from_json(out | dict(blas_threads_requested=s.blas,
                                                  blas_threads_applied=s.blas is not None))


def _scaling(settings: ScalingSettings, progress):
    ms, strain, minimizers, tol_abs = settings.ms, settings.strain, settings.minimizers, settings.tol_abs
    relax_max_n, big_m = settings.relax_max_n, settings.big_m
    big_minimizer, big_max_iter = settings.big_minimizer, settings.big_max_iter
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
