"""Newton's method on the exact Hessian: the loop and its jitted helpers.

:func:`newton` is the ``"newton"`` method of :func:`sim.minimizers.minimize.relax`: each iteration solves
(H + sigma I) d = f with a factorization of :mod:`sim.linalg.factor` (or reuses an earlier one as a chord
operator, Anderson-accelerated), and a backtracking line search takes the step
(:func:`trial_point`). It returns the raw outcome; :mod:`sim.minimizers.minimize` makes the record.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import descent, quasi_newton
from ..linalg.factor import factorize_shifted
from ..linalg.sparsity import PatternCache
from ..forcefield import energy_forces, fmax
from ..neighbours import cell_list_pairs, needs_rebuild


#: fire_through's slide: FIRE's iterations at most, and its time step as a fraction of fire_args'
#: dt0 (0.5: 0.05 sqrt(m / k0), 0.109 for the Hertz scenes, near LAMMPS FIRE's fastest converging
#: dt 0.1 of validation.bench.peers.benchmark; its dt 0.2 was 6.6 times slower at m = 20)
SLIDE_MAX_ITER = 400000
SLIDE_DT_FACTOR = 0.5


@njit(cache=True)
def anderson_step(x_hist, g_hist, n_hist, pos_n2, g):
    """Anderson acceleration of the chord iteration x <- x + g(x), g = C^-1 f(x) with a fixed
    factor C (type II, depth m = x_hist.shape[0] - 1, 1 or 2).

    ``x_hist``, ``g_hist`` (m + 1, 2N): the last iterates and their g, oldest first, ``n_hist``
    of them valid; the current (pos_n2, g) is appended (the oldest dropped when full). With k >= 1
    earlier ones, the step is d = g - (dX + dG) gamma, gamma minimizing |g - dG gamma| over the
    k <= m last differences (normal equations, solved directly for k <= 2); for the linearized
    problem that is GMRES on C^-1 H, so the iterates converge faster than the chord's linear rate.
    Falls back to d = g when the differences are (near) dependent. Returns (d, n_hist)."""
    m1, n = x_hist.shape
    if not 2 <= m1 <= 3:
        raise ValueError("anderson_step: depth (x_hist.shape[0] - 1) must be 1 or 2")
    if n_hist == m1:
        for q in range(m1 - 1):
            x_hist[q, :] = x_hist[q + 1, :]
            g_hist[q, :] = g_hist[q + 1, :]
        n_hist -= 1
    xr = pos_n2.ravel()
    for i in range(n):
        x_hist[n_hist, i] = xr[i]
        g_hist[n_hist, i] = g[i]
    n_hist += 1
    k = n_hist - 1  # differences available, at most the depth
    d = g.copy()
    if k == 0:
        return d, n_hist
    a = np.zeros((2, 2))
    b = np.zeros(2)
    last = n_hist - 1
    for p in range(k):
        for q in range(p, k):
            s = 0.0
            for i in range(n):
                s += ((g_hist[last - p, i] - g_hist[last - p - 1, i])
                      * (g_hist[last - q, i] - g_hist[last - q - 1, i]))
            a[p, q] = s
            a[q, p] = s
        s = 0.0
        for i in range(n):
            s += (g_hist[last - p, i] - g_hist[last - p - 1, i]) * g[i]
        b[p] = s
    if k == 1:
        if not a[0, 0] > 0.0:
            return d, n_hist
        gam0, gam1 = b[0] / a[0, 0], 0.0
    else:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1]
        if not det > 1e-12 * a[0, 0] * a[1, 1]:  # (near) dependent differences: depth 1
            if not a[0, 0] > 0.0:
                return d, n_hist
            gam0, gam1 = b[0] / a[0, 0], 0.0
        else:
            gam0 = (a[1, 1] * b[0] - a[0, 1] * b[1]) / det
            gam1 = (a[0, 0] * b[1] - a[0, 1] * b[0]) / det
    for i in range(n):
        c = gam0 * ((x_hist[last, i] - x_hist[last - 1, i])
                    + (g_hist[last, i] - g_hist[last - 1, i]))
        if k == 2:
            c += gam1 * ((x_hist[last - 1, i] - x_hist[last - 2, i])
                         + (g_hist[last - 1, i] - g_hist[last - 2, i]))
        d[i] -= c
    return d, n_hist


@njit(cache=True)
def step_stats(d, f_n2):
    """(largest particle displacement of the step ``d`` (2N,), slope f . d): what the line
    search needs."""
    slope = 0.0
    for a in range(f_n2.shape[0]):
        slope += f_n2[a, 0] * d[2 * a]
        slope += f_n2[a, 1] * d[2 * a + 1]
    return _max_disp(d), slope


@njit(cache=True)
def trial_point(pos_n2, d, t, i_p, j_p, pos_ref, skin, W, H, R, alpha, c_pp, c_pw, trial, f_t):
    """The line search's trial point pos + t d (written into ``trial``), its pair list (rebuilt
    when a particle moved more than skin / 2 from ``pos_ref``), energy and forces (into
    ``f_t``). Returns (energy, max force, rebuilt, i_p, j_p)."""
    n = pos_n2.shape[0]
    for a in range(n):
        trial[a, 0] = pos_n2[a, 0] + t * d[2 * a]
        trial[a, 1] = pos_n2[a, 1] + t * d[2 * a + 1]
    rebuilt = needs_rebuild(trial, pos_ref, skin)
    if rebuilt:
        i_p, j_p = cell_list_pairs(trial, W, H, 2.0 * R + skin)
    e = energy_forces(trial, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f_t)
    return e, fmax(f_t), rebuilt, i_p, j_p


@njit(cache=True)
def _max_disp(d):
    m = 0.0
    for i in range(d.shape[0] // 2):
        a = d[2 * i] * d[2 * i] + d[2 * i + 1] * d[2 * i + 1]
        if a > m:
            m = a
    return math.sqrt(m)


def _fire(pos, W, H, args, skin, tol, n_iter, fire_args, f, rcut):
    """FIRE (:func:`sim.minimizers.descent.fire2`) on ``pos`` in place to max force ``tol``, then a fresh pair
    list and the forces there (into ``f``). Returns (energy, max force, force evaluations, code,
    i_p, j_p)."""
    _, _, _, nev, code = descent.fire2(pos, W, H, *args, skin, tol, n_iter, *fire_args)
    i_p, j_p = cell_list_pairs(pos, W, H, rcut)
    e = energy_forces(pos, i_p, j_p, W, H, *args, f)
    return e, float(fmax(f)), nev, code, i_p, j_p


@dataclass(frozen=True)
class NewtonSettings:
    """How one :func:`newton` relaxation runs (:func:`sim.minimizers.minimize.relax` fills it from the scene).

    tol: the max force to reach (E / R); max_iter: iterations at most; skin: the pair list's Verlet
    skin (R); fire_args: :func:`sim.minimizers.descent.fire2`'s parameters after max_iter (dt0 ...
    initial_delay), for the fallback and the slide; max_step: the largest particle move of one
    step (R); fallback_iter: FIRE's iterations in one fallback; stall_window, stall_window_far:
    iterations without progress that make a stall near round-off and far above it; chord_rate:
    the contraction a reused factor must keep (0: factorize at every iteration);
    quasi_newton_phase, fire_through: as :func:`newton` says."""

    tol: float
    max_iter: int
    skin: float
    fire_args: tuple
    max_step: float = 0.2
    fallback_iter: int = 2000
    stall_window: int = 8
    stall_window_far: int = 60
    chord_rate: float = 0.7
    quasi_newton_phase: bool | None = None
    fire_through: float | None = None


def newton(pos, W, H, law, settings: NewtonSettings, *, start=None, chord=None, sigma0=None,
           patterns: PatternCache | None = None):
    """Newton with a backtracking line search, a Levenberg shift where the Hessian is not
    positive definite, and FIRE where even that makes no progress: relax ``pos`` (N, 2; the array
    is used as work space) in the box (W, H) with the contact ``law`` to a max force
    ``settings.tol`` (the other knobs below are fields of ``settings``, :class:`NewtonSettings`).
    ``start``: (i_p, j_p, forces, energy) already computed at ``pos`` (None: computed here).

    Each iteration solves (H + sigma I) d = f (f = -grad U) by a symmetric factorization, sigma = 0
    when H is positive definite, else the smallest of a geometric ladder that makes it so (so a
    saddle is left along its unstable mode); the step is capped
    at ``max_step`` R for any particle and halved until the energy falls (Armijo, c = 1e-4) or, once
    energy differences are below round-off, until the max force falls. If the Hessian is not
    positive definite even shifted, or the line search fails, FIRE runs for up to
    ``fallback_iter`` iterations (``fire_args``: :func:`sim.minimizers.descent.fire2`'s parameters) and
    Newton resumes. Stalls (in ``stall_window`` iterations neither the max force halved nor the
    energy fell beyond round-off: the tolerance is below round-off) stop with reason "stalled".
    Factor reuse (``chord_rate`` > 0): an unshifted factor, and the ``chord`` passed in, are used
    again for the following iterations (d = C^-1 f, no new factorization) while each cuts the max
    force to below ``chord_rate`` times the previous one; the first that does not is followed by a
    new factorization at the next iterate. Chord iterations after a full step (t = 1: the local
    regime) are Anderson-accelerated (:func:`anderson_step`, depth 2: a truncated
    GMRES on C^-1 H, about a fifth fewer solves over the paper's sweep); after a capped or
    backtracked step the history restarts, so a slide far from the factor's point is not
    extrapolated. The shift ladder starts from a quarter of the last shift that worked
    (Levenberg-Marquardt memory), or of ``sigma0`` at the first iteration (the shift that made
    a saddle's Hessian positive definite, when leaving it). ``patterns``: the sparse
    factorizations' :class:`sim.linalg.factor.PatternCache` (None: one for this relaxation).
    ``fire_through``: None (default), or a max force: at the first iteration of this relaxation
    whose Hessian is not positive definite (a rearrangement: the shift ladder was needed), FIRE
    (``fire_args``, time step times SLIDE_DT_FACTOR) relaxes from there to that max force (or to
    ``tol`` if larger), once, and Newton resumes from FIRE's end. Newton's capped, backtracked
    steps through a long slide cost a solve each; FIRE's cost a force evaluation (at 1e5
    particles a tenth of a solve), and it is Newton that finishes and the caller that certifies
    the minimum. In a glassy landscape the two paths may end in different minima.
    ``quasi_newton_phase``: where a new factorization would be made, first run
    :func:`sim.minimizers.quasi_newton.lbfgs_phase` preconditioned by the last factor at hand (the chord
    passed in, or the last one made here, shifted or not), and factorize only when that phase
    stops paying; None (default) does so on the sparse path only (a factor of kind "cholmod",
    where one factorization costs 15 to 20 solves; on the banded path a factorization costs a few
    solves and Newton runs as without it).

    Returns (pos, energy, max force, iterations, force evaluations, code (as sim.minimizers.descent),
    residuals (max force after each iteration, the start first), FIRE fallbacks, the final pair
    list (i_p, j_p), last_factor: (Factor, positions, pair list) of the last unshifted factor kept
    as a chord operator, or ()).

    One loop of about 190 lines, on purpose: each of its branches (the L-BFGS phase, the slide,
    a chord or a fresh factor, the line search, the FIRE fallback, the stall test) updates the
    same dozen locals (positions, forces, pair list and the positions it was built at, chord,
    Anderson history, the best so far); split into functions, that state would travel through
    each in a mutable record, which hides what each step changes.
    """
    tol, max_iter, skin, fire_args = settings.tol, settings.max_iter, settings.skin, settings.fire_args
    max_step, fallback_iter, chord_rate = settings.max_step, settings.fallback_iter, settings.chord_rate
    stall_window, stall_window_far = settings.stall_window, settings.stall_window_far
    quasi_newton_phase, fire_through = settings.quasi_newton_phase, settings.fire_through
    args = law.args()
    if patterns is None:
        patterns = PatternCache()
    precond = chord
    chord = None if chord is None else (chord, 0.0)
    qn_tried = False  # a phase ran since the last factorization: the next iteration factorizes
    last_factor = ()
    rcut = 2.0 * law.R + skin
    max_step = max_step * law.R
    if start is None:
        i_p, j_p = cell_list_pairs(pos, W, H, rcut)
        f = np.zeros_like(pos)
        e = energy_forces(pos, i_p, j_p, W, H, *args, f)
    else:  # the pair list and forces relax() already computed at pos
        i_p, j_p, f, e = start
    pos_ref = pos.copy()
    f_t = np.zeros_like(pos)
    trial = np.empty_like(pos)
    x_hist = np.empty((3, pos.size))
    g_hist = np.empty((3, pos.size))
    n_hist = 0
    full_step = False
    n_eval = 1
    fm = float(fmax(f))
    fmax0 = fm  # the start's max force: the scale of the stall test's round-off
    residuals = [fm]
    n_fallback = 0
    last_sigma = 0.0 if sigma0 is None else sigma0
    best = fm
    e_best = e
    since_best = 0
    it = 0
    fired = False  # fire_through: the slide is made once per relaxation
    code = descent.MAX_ITER
    while it < max_iter:
        if not (math.isfinite(e) and math.isfinite(fm)):
            code = descent.NON_FINITE
            break
        if fm <= tol:
            code = descent.CONVERGED
            break
        if (chord is None and precond is not None and not qn_tried
                and (quasi_newton_phase or (quasi_newton_phase is None
                                            and precond.kind == "cholmod"))):
            qn_tried = True
            at, n_qn, n_ev, qn_code, qn_res = quasi_newton.lbfgs_phase(
                quasi_newton.Iterate(pos, f, e, fm, i_p, j_p, pos_ref, trial, f_t), precond.solve,
                lambda p_, d_, t_, i_, j_, r_, tr_, ft_: trial_point(
                    p_, d_.ravel(), t_, i_, j_, r_, skin, W, H, *args, tr_, ft_),
                tol, max_step)
            pos, f, e, fm, i_p, j_p = at.pos, at.f, at.e, at.fm, at.i_p, at.j_p
            pos_ref, trial, f_t = at.pos_ref, at.trial, at.f_t
            it += n_qn
            n_eval += n_ev
            residuals.extend(qn_res)
            if qn_code == quasi_newton.NON_FINITE:
                code = descent.NON_FINITE
                break
            if n_qn:
                best, e_best, since_best = min(best, fm), min(e_best, e), 0
            n_hist, full_step = 0, False
            continue
        it += 1
        fresh = chord is None
        if fresh:
            fac, sigma = factorize_shifted(pos, i_p, j_p, W, H, *args,
                                           sigma_start=0.25 * last_sigma, patterns=patterns)
            last_sigma = sigma
            qn_tried = False
            if fire_through is not None and sigma > 0.0 and not fired:
                # the first indefinite Hessian of this relaxation, a rearrangement: FIRE slides
                # through it to a max force fire_through, once, and Newton resumes from there
                # (the L-BFGS phase on the chord passed in, where there is one, then a fresh
                # factorization)
                fired = True
                n_fallback += 1
                e, fm, nev, code_f, i_p, j_p = _fire(
                    pos, W, H, args, skin, max(tol, fire_through), SLIDE_MAX_ITER,
                    (SLIDE_DT_FACTOR * fire_args[0],) + tuple(fire_args[1:]), f, rcut)
                n_eval += nev
                pos_ref = pos.copy()
                residuals.append(fm)
                if code_f == descent.NON_FINITE:
                    code = descent.NON_FINITE
                    break
                best, e_best, since_best = min(best, fm), min(e_best, e), 0
                n_hist, full_step = 0, False
                continue
            if fac is not None:
                precond = fac
        else:
            fac, sigma = chord
        step_ok = False
        accelerate, full_step = full_step, False  # Anderson only while full steps are taken
        pos_at, pairs_at = pos, (i_p, j_p)
        if fac is not None:
            d = fac.solve(f.ravel())
            if fresh or not accelerate:
                n_hist = 0
                md, slope = step_stats(d, f)
            else:  # the chord iteration, Anderson-accelerated (if that is a descent direction)
                d_aa, n_hist = anderson_step(x_hist, g_hist, n_hist, pos, d)
                md, slope = step_stats(d_aa, f)
                if slope > 0.0:
                    d = d_aa
                else:
                    md, slope = step_stats(d, f)
            t = 1.0 if md <= max_step else max_step / md
            for _ in range(40):
                e_t, fm_t, rebuilt, i_p, j_p = trial_point(pos, d, t, i_p, j_p, pos_ref, skin, W,
                                                           H, *args, trial, f_t)
                if rebuilt:
                    pos_ref = trial.copy()
                n_eval += 1
                if e_t <= e - 1e-4 * t * slope or (fm_t < fm and e_t <= e + 1e-12 * abs(e)):
                    full_step = t == 1.0
                    pos, trial = trial, pos
                    e, fm = e_t, fm_t
                    f, f_t = f_t, f
                    step_ok = True
                    break
                t *= 0.5
        if not step_ok:
            n_fallback += 1
            e, fm, nev, code_f, i_p, j_p = _fire(pos, W, H, args, skin, tol, fallback_iter,
                                                 fire_args, f, rcut)
            n_eval += nev
            pos_ref = pos.copy()
            if code_f == descent.NON_FINITE:
                code = descent.NON_FINITE
                break
        if fresh:
            # a factor of H itself (no shift) is kept as the chord operator of the next iterations
            chord = (fac, sigma) if (step_ok and sigma == 0.0 and fac is not None
                                     and chord_rate > 0.0) else None
            if chord is not None:
                last_factor = (fac, pos_at.copy(), pairs_at)
        elif not (step_ok and fm < chord_rate * residuals[-1]):
            chord = None  # the factor no longer contracts fast: refactorize at the next iterate
        residuals.append(fm)
        if fm < 0.5 * best or e < e_best - 1e-13 * abs(e_best):
            best = min(best, fm)
            e_best = min(e_best, e)
            since_best = 0
        else:
            since_best += 1
            # near round-off a few iterations without progress mean a stall; far above it (a slow
            # slide off a saddle) allow many more
            window = stall_window if fm < 1e-6 * max(fmax0, 1e-300) else stall_window_far
            if since_best >= window:
                code = descent.STALLED
                break
    return (pos, float(e), float(fm), it, n_eval, code, tuple(residuals), n_fallback, (i_p, j_p),
            last_factor)
