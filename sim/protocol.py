"""The quasi-static compression protocol (paper, Model and Method; SCENE.md "Protocol").

Each push lowers the piston by one strain step (H = H0 (1 - eps)), maps the positions to the new
height (predictor, below), relaxes to the nearest minimum with the scene's minimizer, verifies that
the state is a minimum (positive-definite Hessian; a saddle is left along its unstable mode, with a
direction fixed by the scene's seed, and relaxed again) and records only what the scene asks for.

Predictor (``Scene.predictor``): every y is rescaled affinely by H_new / H_old ("affine", the
default), or the previous minimum x is moved along the branch's tangent, x - deps H^-1 dG/deps
("tangent": one solve with the previous minimum's factor, exact to first order in the step;
dG/deps from the piston wall, :func:`sim.contact.piston_strain_derivative`), falling back to
the affine start where no factor is kept or the tangent step is far longer than the affine one
(near a fold, where H is nearly singular). Only the start of each relaxation depends on it; the
minimum reached is the one of the basin it lands in.

Push (``Scene.push``): "affine" (the default) is the affine start above; "piston" moves only the
piston and leaves every particle where the last relaxation left it, as the paper words it ("the
piston is pushed downward by a small displacement at each time, and the system is then
relaxed"). Then the top row alone overlaps the piston by the push, the largest force at the start
of a relaxation sits there, far above the affine one, and a relative stopping rule (tol_rel, the
paper's tau) stops at that much larger force: a relaxed state's residual grows with the push and
with tau.

Stop rules: ``strain_max``; or ``after_drop``: ``stop_after`` steps after the last energy drop
(:func:`energy_drops`: energy falling while the piston goes down only happens at a
rearrangement, the vacancy's vanishing), or at strain_max. A caller may add its own rule (``should_stop``).

Interruptions lose nothing: :func:`run` takes a ``checkpoint`` object (see sim.store.checkpoint) that saves
the complete state after every step, and resumes from the last complete step with bit-identical
results.
"""
from __future__ import annotations

import contextlib
import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from .contact import Law, piston_strain_derivative
from .linalg.factor import Factor, factorize, hessian, lowest_mode, zero_mode_floor
from .linalg.sparsity import PatternCache
from .evaluation import StepDrop, energy_drops, evaluate  # noqa: F401 -- the drops, named here too
from .forcefield import energy_forces, energy_forces_piston
from .lattice import lattice_positions
from .minimizers.minimize import force_tolerance, relax
from .neighbours import cell_list_pairs
from .sweep_state import Frame, Step, SweepCache, SweepState


class ConvergenceError(RuntimeError):
    """A relaxation did not converge and the scene does not allow it."""


def initial_state(scene) -> SweepState:
    """The jittered perfect lattice with the scene's vacancies at eps = 0 (step 0, not relaxed)."""
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    if scene.jitter > 0:
        rng = np.random.default_rng(scene.seed)
        pos = pos + scene.jitter * scene.R * rng.uniform(-1.0, 1.0, size=pos.shape)
    return SweepState(step=0, pos_n2=pos)


def _escape_direction(scene, step, v):
    """Sign of the unstable-mode displacement, fixed by the scene's seed and the step."""
    rng = np.random.default_rng([scene.seed, step, 7])
    return v if rng.random() < 0.5 else -v


@dataclass(frozen=True, eq=False)
class MinimumCheck:
    """What :func:`relax_verified` found about the state it returns (units R = E = 1).

    is_minimum: the Hessian is positive definite, or only zero modes keep it from being so (None:
    not checked); lowest_eigenvalue of the Hessian (None unless the scene asks for "eigenvalues");
    n_zero_modes: dofs of rattlers plus a floppy zero mode; saddle_escapes: how many times a saddle
    was left along its unstable mode; n_iter, n_force_evals: of every relaxation (and slide) this
    took; mode_v (2N,): the lowest mode (the next step's warm start) or the one passed in;
    pairs (i_p, j_p): a pair list valid at the state; factor: a positive-definite factor of the
    state's Hessian plus ``shift`` I (shift 0; or, at a minimum with zero modes, the small shift
    that made it positive definite), the next step's chord operator, or None.
    """

    is_minimum: bool | None
    lowest_eigenvalue: float | None
    n_zero_modes: int
    saddle_escapes: int
    n_iter: int
    n_force_evals: int
    mode_v: np.ndarray | None = None
    pairs: tuple = ()
    factor: Factor | None = None
    shift: float = 0.0

    def to_json(self) -> dict:
        return dict(is_minimum=self.is_minimum, lowest_eigenvalue=self.lowest_eigenvalue,
                    n_zero_modes=self.n_zero_modes, saddle_escapes=self.saddle_escapes,
                    n_iter=self.n_iter, n_force_evals=self.n_force_evals, shift=self.shift)


def relax_verified(scene, pos_n2, H, law, step, mode_v=None, max_escapes=8, chord=None,
                   patterns: PatternCache | None = None):
    """Relax at height H, verify the minimum, leave saddles. Returns (Relaxation, MinimumCheck).

    The Hessian of each state checked is assembled once; its Cholesky certifies a minimum (one
    factorization); only when that fails do a shifted Cholesky (zero modes or a saddle?) and, at
    a saddle, the shift ladder follow, on the same assembled Hessian. ``patterns``: the sparse
    factorizations' cache (None: one for this call)."""
    if patterns is None:
        patterns = PatternCache()
    # the scene's tolerance, step and skin are in its units (force_unit, R): as force and lengths
    kw = dict(method=scene.minimizer, tol_abs=scene.force_tol_abs, tol_rel=scene.tol_rel,
              max_iter=scene.max_iter, step_size=scene.step_length, skin=scene.skin_length,
              patterns=patterns)
    if scene.minimizer == "sd":
        kw.update(sd_order=scene.sd_order, sd_seed=sd_seed(scene, step))
    if scene.fire_through is not None:
        kw["fire_through"] = scene.fire_through * scene.force_unit
    rel = relax(pos_n2, scene.W, H, law, chord=chord, **kw)
    n_iter, n_eval = rel.n_iter, rel.n_force_evals
    escapes = 0
    is_min = None
    lam = None
    n_zero = 0
    fac = None
    chord, chord_shift = None, 0.0
    pairs = None
    if scene.verify or scene.wants("eigenvalues"):
        while True:
            pairs = _pairs(rel, scene, H)
            hess = hessian(rel.pos_n2, *pairs, scene.W, H, *law.args())
            fac = hess.factor(patterns=patterns)
            shifted = None  # (factor, shift) of the ladder on this Hessian, once computed
            n_zero = fac.n_zero_modes
            is_min = bool(fac.positive_definite)
            if is_min or not rel.converged or escapes >= max_escapes or not scene.verify:
                break
            # H is not positive definite: zero modes (a floppy particle) or a saddle? One
            # Cholesky of H - floor I decides: positive definite <=> lambda_min > floor
            force_tol = force_tolerance(rel.fmax_initial, scene.force_tol_abs, scene.tol_rel)
            floor = zero_mode_floor(fac.diag_max, force_tol, scene.R)
            fac_z = hess.factor(shift=-floor, patterns=patterns)
            if fac_z.positive_definite:
                is_min = True  # a zero mode (floppy packing), not a saddle: nothing to leave
                n_zero += 1
                chord, chord_shift = fac_z, -floor  # H + (tiny) shift I: the next chord operator
                break
            shifted = hess.factor_shifted(skip_unshifted=True, patterns=patterns)
            fac_s, shift = shifted
            if fac_s is None:
                break
            # a saddle (lambda_min < floor): the direction to leave along; 1e-6 relative is plenty
            _, v = lowest_mode(fac_s, shift=shift, rtol=1e-6)
            v = _escape_direction(scene, step, v).reshape(-1, 2)
            v = v / max(np.max(np.hypot(v[:, 0], v[:, 1])), 1e-300)  # max particle move 1
            # slide down the unstable mode: kick of 1e-3 R (growing fourfold per attempt, so a flat
            # saddle is left too), doubled while the energy keeps falling; then relax, starting
            # with the shifted factor H + shift I as the chord operator (the Levenberg metric of
            # the saddle region: no ladder of new factorizations on the way down)
            start = _slide(rel.pos_n2, v, scene, H, law, 1e-3 * 4.0 ** escapes * scene.R)
            n_eval += start[1]
            rel = relax(start[0], scene.W, H, law, chord=fac_s, sigma0=shift, **kw)
            n_iter += rel.n_iter
            n_eval += rel.n_force_evals
            escapes += 1
        if scene.wants("eigenvalues"):
            if fac.positive_definite:
                lam, mode_v = lowest_mode(fac, v0=mode_v)
            else:  # the unshifted Cholesky of this Hessian failed: straight to the ladder
                if shifted is None:
                    shifted = hess.factor_shifted(skip_unshifted=True, patterns=patterns)
                fac_s, shift = shifted
                if fac_s is not None:
                    lam, mode_v = lowest_mode(fac_s, v0=mode_v, shift=shift)
    if fac is not None and fac.positive_definite:
        chord, chord_shift = fac, 0.0
    return rel, MinimumCheck(is_min, lam, n_zero, escapes, n_iter, n_eval, mode_v,
                             pairs if pairs is not None else _pairs(rel, scene, H), chord,
                             chord_shift)


def sd_seed(scene, step) -> int:
    """The seed of the steepest descent's random sweep orders at ``step`` (Scene.sd_order =
    "random"): a 64-bit integer fixed by the scene's seed and the step, so a run, a resumed run and
    a bisection trial at the same step draw the same permutations."""
    return int(np.random.SeedSequence([scene.seed, step, 13]).generate_state(1, np.uint64)[0])


def _pairs(rel, scene, H):
    """A pair list valid at rel.pos_n2: the minimizer's own (Newton keeps it) or a new one. Pairs
    out of contact add nothing to any sum, so either gives the same numbers bit for bit."""
    if rel.pairs:
        return rel.pairs
    return cell_list_pairs(rel.pos_n2, scene.W, H, 2 * scene.R + scene.skin_length)


def _slide(pos_n2, v, scene, H, law, t0, t_max_r=0.5):
    """The lowest-energy point of pos + t v over t = t0, 2 t0, 4 t0, ... (t0 and t at most
    t_max_r R; doubling stops at the first rise). v has max particle norm 1. Returns (positions, force
    evaluations). At a saddle the energy along its unstable mode falls as -|lambda| t^2 / 2 until
    the next valley, so the Newton relaxation that follows starts near that valley, not on the
    saddle's flat top."""
    rcut = 2.0 * scene.R + scene.skin_length
    f = np.empty_like(pos_n2)
    t0 = min(t0, t_max_r * scene.R)
    best_t, best_e = 0.0, math.inf
    t, n = t0, 0
    while t <= t_max_r * scene.R:
        trial = pos_n2 + t * v
        i_p, j_p = cell_list_pairs(trial, scene.W, H, rcut)
        e = energy_forces(trial, i_p, j_p, scene.W, H, *law.args(), f)
        n += 1
        if not e < best_e:
            break
        best_t, best_e = t, e
        t *= 2.0
    return pos_n2 + max(best_t, t0) * v, n


def chord_factor(scene, state, law, cache: SweepCache | None = None):
    """The Hessian factor the next step's Newton reuses as its chord operator: with verification,
    the factor of the previous minimum; without, the last one Newton made. Taken from ``cache``
    when this process computed it, else recomputed from ``state.chord_at`` = (positions, H, i_p,
    j_p, shift, pattern_pairs): the same positions, the same pair list, the same shift (nonzero at
    a minimum with zero modes) and the same sparse pattern (the pair list it was made from, or
    None on the banded path: the sparse factorization's ordering follows the pattern), so the same
    numbers and a resumed run stays bit for bit the same."""
    if scene.minimizer != "newton" or state.step == 0:
        return None
    if cache is not None and cache.step == state.step:
        return cache.factor
    if getattr(state, "chord_at", None) is None:
        return None
    pos, H, i_p, j_p, shift, pattern_pairs = state.chord_at
    patterns = PatternCache() if cache is None else cache.patterns
    if pattern_pairs is not None:  # the pattern the factor was made on: the same round-off
        patterns.seed(*pattern_pairs, pos.shape[0])
    fac = factorize(pos, i_p, j_p, scene.W, H, *law.args(), shift=shift, patterns=patterns)
    return fac if fac.positive_definite else None


#: the tangent start is used only when its largest particle move is at most this many times
#: the affine one's (|H_new - H_old|)
TANGENT_MAX_RATIO = 10.0


def predict(scene, pos_n2, H_old, H, law, factor=None):
    """The start of the relaxation at height H from the minimum ``pos_n2`` at H_old (see the
    module docstring; ``factor``: the positive-definite factor of the Hessian at pos_n2, None
    gives the affine start). With ``Scene.push = "piston"`` only the piston has moved: the
    positions are returned unchanged. Returns new positions (N, 2)."""
    pos = pos_n2.copy()
    if scene.push == "piston":
        return pos
    if scene.predictor == "tangent" and factor is not None and factor.positive_definite:
        deps = (H_old - H) / scene.H0
        g = piston_strain_derivative(pos_n2, H_old, scene.H0, law.R, law.alpha, law.c_pw)
        d = (-deps * factor.solve(g)).reshape(-1, 2)
        if np.all(np.isfinite(d)) and (np.max(np.hypot(d[:, 0], d[:, 1]))
                                       <= TANGENT_MAX_RATIO * abs(H - H_old)):
            return pos + d
    pos[:, 1] *= H / H_old
    return pos


def advance(scene, state: SweepState, law: Law | None = None,
            cache: SweepCache | None = None) -> SweepState:
    """Do one push and relaxation from ``state``; returns the new state.

    The new state holds ``state``'s own record lists, ``steps`` and ``frames``, with this push's
    records appended (copying them at every push made a sweep quadratic in its pushes: ~25 min of
    copies at 1e6 pushes); ``state``'s other fields are unchanged. A caller that keeps ``state``
    and wants its records as they were copies them first.
    ``cache``: kept between calls by :func:`run` (the last minimum's Hessian factor; updated)."""
    law = law or Law.from_scene(scene)
    if cache is None:
        cache = SweepCache()
    t0 = time.perf_counter()
    k = state.step + 1
    eps = k * scene.strain_step
    H_old = scene.height(state.step * scene.strain_step)
    H = scene.height(eps)
    chord = chord_factor(scene, state, law, cache)
    pos = predict(scene, state.pos_n2, H_old, H, law, chord)
    rel, check = relax_verified(scene, pos, H, law, k, state.mode_v, chord=chord,
                                patterns=cache.patterns)
    if scene.verify:
        new_chord = check.factor
        chord_at = (rel.pos_n2, H, *check.pairs, check.shift,
                    None if new_chord is None else new_chord.pattern_pairs)
    elif rel.last_factor:
        new_chord = rel.last_factor[0]
        chord_at = (rel.last_factor[1], H, *rel.last_factor[2], 0.0, new_chord.pattern_pairs)
    else:  # no new factorization: keep the old chord operator
        new_chord, chord_at = chord, getattr(state, "chord_at", None)
    cache.step, cache.factor = k, new_chord
    if not rel.converged and not scene.allow_unconverged:
        raise ConvergenceError(
            f"step {k} (strain {eps:.6g}): {scene.minimizer} did not converge ({rel.reason}, "
            f"max force {rel.fmax:.3g}, tolerance abs={scene.tol_abs} x force unit "
            f"{scene.force_unit:.3g}, rel={scene.tol_rel}); raise max_iter, loosen tol_abs or "
            f"tol_rel, or set allow_unconverged = true to record and go on")
    if scene.verify and rel.converged and check.is_minimum is False and not scene.allow_unconverged:
        raise ConvergenceError(
            f"step {k} (strain {eps:.6g}): the relaxed state is a saddle and "
            f"{check.saddle_escapes} "
            f"escapes along its unstable mode did not reach a minimum; set allow_unconverged = "
            f"true to record it and go on")
    want_e = scene.wants("energy_per_particle")
    want_v = scene.wants("virial")
    i_p, j_p = check.pairs
    if want_e or want_v:
        ev = evaluate(rel.pos_n2, i_p, j_p, scene.W, H, *law.args(), per_particle=want_e,
                      virial=want_v)
        energy, piston = ev.energy, ev.piston_force
    else:  # energy and piston force only: the hot path, no validation or extra arrays
        energy, piston = energy_forces_piston(rel.pos_n2, i_p, j_p, scene.W, H, *law.args(),
                                              np.empty_like(rel.pos_n2))
    rec = Step(k, eps, H, float(energy), float(piston), float(rel.fmax), check.n_iter,
               check.n_force_evals, bool(rel.converged), rel.reason, check.is_minimum,
               check.lowest_eigenvalue, check.saddle_escapes, check.n_zero_modes,
               time.perf_counter() - t0)
    frames = state.frames
    if want_e or want_v or scene.wants("positions"):
        frames.append(Frame(k, rel.pos_n2.copy() if scene.wants("positions") else None,
                            np.array(ev.e_n) if want_e else None,
                            np.array(ev.virial_n22) if want_v else None))
    steps = state.steps
    steps.append(rec)
    last_drop = state.last_drop
    if len(steps) >= 2 and energy_drops((steps[-2].strain, rec.strain),
                                        (steps[-2].energy, rec.energy)):
        last_drop = k
    new = SweepState(k, rel.pos_n2, steps, frames, check.mode_v, last_drop,
                     chord_at if new_chord is not None else None)
    if eps >= scene.strain_max - 1e-12:
        new.finished, new.stop_reason = True, "strain_max"
    elif scene.stop == "after_drop" and last_drop is not None and k - last_drop >= scene.stop_after:
        new.finished, new.stop_reason = True, f"{scene.stop_after} steps after the energy drop"
    return new


def run(scene, *, checkpoint=None, progress=None, should_stop=None) -> SweepState:
    """Run the whole quasi-static sweep of ``scene``.

    checkpoint: an object with ``load() -> SweepState | None`` and ``save(state)`` (sim.store.checkpoint), or
    None; progress: callable(state) after each step; should_stop: callable(state) -> bool, a
    caller's extra stop rule (e.g. "some steps after the last topological event").
    """
    with blas_threads(1):
        return _run(scene, checkpoint, progress, should_stop)


def blas_threads(n):
    """Context manager limiting BLAS/LAPACK to ``n`` threads (threadpoolctl); ``None`` leaves the
    libraries as loaded. Sweeps run with one: the factorizations here are small, and small BLAS
    calls made often are where threads hurt: on a busy 2-core machine two OpenBLAS threads made
    LAPACK's banded Cholesky (used here before) 5 to 200 times slower than one (a thread waiting
    for a descheduled partner). Newton's banded Cholesky is jitted code and uses no BLAS; CHOLMOD
    (wide boxes) and the eigensolvers do."""
    if n is None:
        return contextlib.nullcontext()
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"blas_threads must be None or an integer >= 1, got {n!r}")
    return _thread_pools().limit(limits=n, user_api="blas")


@functools.lru_cache(maxsize=1)
def _thread_pools():
    """threadpoolctl's controller of the loaded libraries, made once: finding them costs 1-2 ms
    (100 ms the first time), a twentieth of the main sweep. The libraries a sweep uses are
    loaded first (scipy's own OpenBLAS, CHOLMOD's through cvxopt in sim.linalg.factor): a controller
    knows only those loaded when it is made."""
    import scipy.linalg.lapack  # noqa: F401
    import scipy.sparse.linalg  # noqa: F401
    from threadpoolctl import ThreadpoolController
    return ThreadpoolController()


def _run(scene, checkpoint, progress, should_stop):
    law = Law.from_scene(scene)
    state = checkpoint.load() if checkpoint is not None else None
    if state is None:
        state = initial_state(scene)
    cache = SweepCache()
    while not state.finished:
        state = advance(scene, state, law, cache)
        if should_stop is not None and not state.finished and should_stop(state):
            state.finished, state.stop_reason = True, "caller's stop rule"
        if checkpoint is not None:
            checkpoint.save(state)
        if progress is not None:
            progress(state)
    return state
