"""Newton's method on the exact Hessian: the loop, its named steps and the line search's trial point.

:func:`newton` is the ``"newton"`` method of :func:`sim.minimizers.minimize.relax`: each iteration
solves (H + sigma I) d = f with a factorization of :mod:`sim.linalg.factor` (or reuses an earlier
one as a chord operator, Anderson-accelerated: :mod:`sim.minimizers.anderson`), and a backtracking
line search takes the step (:func:`trial_point`). It returns the raw outcome;
:mod:`sim.minimizers.minimize` makes the record.

The method (:func:`newton`; each step is a function of its own). Each iteration solves
(H + sigma I) d = f (f = -grad U) by a symmetric factorization, sigma = 0 when H is positive
definite, else the smallest of a geometric ladder that makes it so (so a saddle is left along its
unstable mode); the step is capped at ``max_step`` R for any particle and halved until the energy
falls (Armijo, c = 1e-4) or, once energy differences are below round-off, until the max force falls
(:func:`_line_search`). If the Hessian is not positive definite even shifted, or the line search
fails, FIRE runs for up to ``fallback_iter`` iterations (``fire_args``:
:func:`sim.minimizers.descent.fire2`'s parameters; :func:`_fallback`) and Newton resumes. Stalls
(in ``stall_window`` iterations neither the max force halved nor the energy fell beyond round-off:
the tolerance is below round-off) stop with reason "stalled" (:func:`_stalled`).

Factor reuse (``chord_rate`` > 0, :func:`_keep_chord`): an unshifted factor, and the ``chord``
passed in, are used again for the following iterations (d = C^-1 f, no new factorization) while
each cuts the max force to below ``chord_rate`` times the previous one; the first that does not is
followed by a new factorization at the next iterate. Chord iterations after a full step (t = 1:
the local regime) are Anderson-accelerated (:func:`sim.minimizers.anderson.anderson_step`, depth 2:
a truncated GMRES on C^-1 H, about a fifth fewer solves over the paper's sweep); after a capped or
backtracked step the history restarts, so a slide far from the factor's point is not
extrapolated. The shift ladder starts from a quarter of the last shift that worked
(Levenberg-Marquardt memory), or of ``sigma0`` at the first iteration.

``fire_through``: None (default), or a max force: at the first iteration of a relaxation whose
Hessian is not positive definite (a rearrangement: the shift ladder was needed), FIRE
(``fire_args``, time step times SLIDE_DT_FACTOR) relaxes from there to that max force (or to
``tol`` if larger), once, and Newton resumes from FIRE's end (:func:`_slide`). Newton's capped,
backtracked steps through a long slide cost a solve each; FIRE's cost a force evaluation (at 1e5
particles a tenth of a solve), and it is Newton that finishes and the caller that certifies the
minimum. In a glassy landscape the two paths may end in different minima.

``quasi_newton_phase``: where a new factorization would be made, first run
:func:`sim.minimizers.quasi_newton.lbfgs_phase` preconditioned by the last factor at hand (the
chord passed in, or the last one made here, shifted or not; :func:`_lbfgs`), and factorize only
when that phase stops paying; None (default) does so on the sparse path only (a factor of kind
"cholmod", where one factorization costs 15 to 20 solves; on the banded path a factorization
costs a few solves and Newton runs as without it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import descent, quasi_newton
from .anderson import anderson_step, step_stats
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
    quasi_newton_phase, fire_through: as the module docstring says."""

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


@dataclass(frozen=True, eq=False)
class _Box:
    """What every step of one :func:`newton` relaxation reads and none changes: the box (W, H),
    the contact law's kernel arguments, the settings, the pair list's cutoff, the largest step
    (a length) and the sparse factorizations' pattern cache."""

    W: float
    H: float
    args: tuple
    settings: NewtonSettings
    rcut: float
    max_step: float
    patterns: PatternCache


class _Run:
    """The state one :func:`newton` loop carries from step to step (mutated in place by the
    steps): the iterate (pos, f, e, fm, pair list i_p, j_p built at pos_ref, work arrays trial,
    f_t), the counters, the residuals, the best max force and energy so far, the chord and the
    preconditioner, the Anderson history and the Levenberg shift memory."""

    def __init__(self, pos, i_p, j_p, f, e, chord, sigma0):
        self.pos, self.i_p, self.j_p, self.f, self.e = pos, i_p, j_p, f, e
        self.pos_ref = pos.copy()
        self.f_t = np.zeros_like(pos)
        self.trial = np.empty_like(pos)
        self.x_hist = np.empty((3, pos.size))
        self.g_hist = np.empty((3, pos.size))
        self.n_hist = 0
        self.full_step = False
        self.n_eval = 1
        self.fm = float(fmax(f))
        self.fmax0 = self.fm  # the start's max force: the scale of the stall test's round-off
        self.residuals = [self.fm]
        self.n_fallback = 0
        self.last_sigma = 0.0 if sigma0 is None else sigma0
        self.best = self.fm
        self.e_best = e
        self.since_best = 0
        self.it = 0
        self.fired = False  # fire_through: the slide is made once per relaxation
        self.precond = chord
        self.chord = None if chord is None else (chord, 0.0)
        self.qn_tried = False  # a phase ran since the last factorization: the next one factorizes
        self.last_factor = ()

    def restart(self):
        """After a phase or a slide: the best so far taken from here, the Anderson history
        dropped."""
        self.best, self.e_best, self.since_best = min(self.best, self.fm), min(self.e_best, self.e), 0
        self.n_hist, self.full_step = 0, False


def _phase_due(r: _Run, qn) -> bool:
    """Whether an L-BFGS phase runs before the next factorization (``qn``: the settings'
    quasi_newton_phase)."""
    return (r.chord is None and r.precond is not None and not r.qn_tried
            and (qn or (qn is None and r.precond.kind == "cholmod")))


def _lbfgs(r: _Run, b: _Box) -> bool:
    """One :func:`sim.minimizers.quasi_newton.lbfgs_phase` from the iterate, preconditioned by
    ``r.precond``; False if it ended on a non-finite value."""
    r.qn_tried = True
    skin, (W, H, args) = b.settings.skin, (b.W, b.H, b.args)
    at, n_qn, n_ev, qn_code, qn_res = quasi_newton.lbfgs_phase(
        quasi_newton.Iterate(r.pos, r.f, r.e, r.fm, r.i_p, r.j_p, r.pos_ref, r.trial, r.f_t),
        r.precond.solve,
        lambda p_, d_, t_, i_, j_, r_, tr_, ft_: trial_point(
            p_, d_.ravel(), t_, i_, j_, r_, skin, W, H, *args, tr_, ft_),
        b.settings.tol, b.max_step)
    r.pos, r.f, r.e, r.fm, r.i_p, r.j_p = at.pos, at.f, at.e, at.fm, at.i_p, at.j_p
    r.pos_ref, r.trial, r.f_t = at.pos_ref, at.trial, at.f_t
    r.it += n_qn
    r.n_eval += n_ev
    r.residuals.extend(qn_res)
    if qn_code == quasi_newton.NON_FINITE:
        return False
    if n_qn:
        r.best, r.e_best, r.since_best = min(r.best, r.fm), min(r.e_best, r.e), 0
    r.n_hist, r.full_step = 0, False
    return True


def _slide(r: _Run, b: _Box) -> bool:
    """The first indefinite Hessian of this relaxation, a rearrangement: FIRE slides through it
    to a max force fire_through, once, and Newton resumes from there (the L-BFGS phase on the
    chord passed in, where there is one, then a fresh factorization). False if FIRE ended on a
    non-finite value."""
    s = b.settings
    r.fired = True
    r.n_fallback += 1
    r.e, r.fm, nev, code_f, r.i_p, r.j_p = _fire(
        r.pos, b.W, b.H, b.args, s.skin, max(s.tol, s.fire_through), SLIDE_MAX_ITER,
        (SLIDE_DT_FACTOR * s.fire_args[0],) + tuple(s.fire_args[1:]), r.f, b.rcut)
    r.n_eval += nev
    r.pos_ref = r.pos.copy()
    r.residuals.append(r.fm)
    if code_f == descent.NON_FINITE:
        return False
    r.restart()
    return True


def _line_search(r: _Run, b: _Box, fac, fresh, accelerate) -> bool:
    """The step d = fac^-1 f (Anderson-accelerated when ``accelerate`` and not ``fresh``, if that
    is a descent direction), capped at the largest step and halved until the energy falls (Armijo,
    c = 1e-4) or, below round-off, the max force falls; the iterate moves there. False if 40
    halvings found no such point."""
    d = fac.solve(r.f.ravel())
    if fresh or not accelerate:
        r.n_hist = 0
        md, slope = step_stats(d, r.f)
    else:  # the chord iteration, Anderson-accelerated (if that is a descent direction)
        d_aa, r.n_hist = anderson_step(r.x_hist, r.g_hist, r.n_hist, r.pos, d)
        md, slope = step_stats(d_aa, r.f)
        if slope > 0.0:
            d = d_aa
        else:
            md, slope = step_stats(d, r.f)
    t = 1.0 if md <= b.max_step else b.max_step / md
    e, fm = r.e, r.fm
    for _ in range(40):
        e_t, fm_t, rebuilt, r.i_p, r.j_p = trial_point(r.pos, d, t, r.i_p, r.j_p, r.pos_ref,
                                                       b.settings.skin, b.W, b.H, *b.args,
                                                       r.trial, r.f_t)
        if rebuilt:
            r.pos_ref = r.trial.copy()
        r.n_eval += 1
        if e_t <= e - 1e-4 * t * slope or (fm_t < fm and e_t <= e + 1e-12 * abs(e)):
            r.full_step = t == 1.0
            r.pos, r.trial = r.trial, r.pos
            r.e, r.fm = e_t, fm_t
            r.f, r.f_t = r.f_t, r.f
            return True
        t *= 0.5
    return False


def _fallback(r: _Run, b: _Box) -> bool:
    """FIRE for up to fallback_iter iterations where Newton made no step; False if it ended on a
    non-finite value."""
    s = b.settings
    r.n_fallback += 1
    r.e, r.fm, nev, code_f, r.i_p, r.j_p = _fire(r.pos, b.W, b.H, b.args, s.skin, s.tol,
                                                 s.fallback_iter, s.fire_args, r.f, b.rcut)
    r.n_eval += nev
    r.pos_ref = r.pos.copy()
    return code_f != descent.NON_FINITE


def _keep_chord(r: _Run, b: _Box, fresh, fac, sigma, step_ok, at):
    """After a step: a fresh factor of H itself (no shift) is kept as the chord operator of the
    next iterations (and as last_factor with ``at``, the positions and pair list it was made
    at); a reused one is dropped once it no longer contracts fast (refactorize at the next
    iterate)."""
    chord_rate = b.settings.chord_rate
    if fresh:
        r.chord = (fac, sigma) if (step_ok and sigma == 0.0 and fac is not None
                                   and chord_rate > 0.0) else None
        if r.chord is not None:
            r.last_factor = (fac, at[0].copy(), at[1])
    elif not (step_ok and r.fm < chord_rate * r.residuals[-1]):
        r.chord = None


def _stalled(r: _Run, b: _Box) -> bool:
    """The progress test after an iteration: the best so far updated, True on a stall (near
    round-off stall_window iterations without the max force halved nor the energy fallen beyond
    round-off; far above it, a slow slide off a saddle, stall_window_far)."""
    if r.fm < 0.5 * r.best or r.e < r.e_best - 1e-13 * abs(r.e_best):
        r.best = min(r.best, r.fm)
        r.e_best = min(r.e_best, r.e)
        r.since_best = 0
        return False
    r.since_best += 1
    s = b.settings
    window = s.stall_window if r.fm < 1e-6 * max(r.fmax0, 1e-300) else s.stall_window_far
    return r.since_best >= window


def newton(pos, W, H, law, settings: NewtonSettings, *, start=None, chord=None, sigma0=None,
           patterns: PatternCache | None = None):
    """Relax ``pos`` (N, 2; the array is used as work space) in the box (W, H) with the contact
    ``law`` to a max force ``settings.tol`` by Newton with a backtracking line search, a Levenberg
    shift where the Hessian is not positive definite, and FIRE where even that makes no progress
    (the method: the module docstring; the knobs: fields of ``settings``, :class:`NewtonSettings`).

    ``start``: (i_p, j_p, forces, energy) already computed at ``pos`` (None: computed here).
    ``chord``: a factor to use as the chord operator (and the L-BFGS phase's preconditioner) from
    the first iteration, or None. ``sigma0``: the shift that made a saddle's Hessian positive
    definite, when leaving it (the shift ladder starts from a quarter of it). ``patterns``: the
    sparse factorizations' :class:`sim.linalg.factor.PatternCache` (None: one for this
    relaxation). The loop's state travels through the named steps as one mutable :class:`_Run`.

    Returns (pos, energy, max force, iterations, force evaluations, code (as sim.minimizers.descent),
    residuals (max force after each iteration, the start first), FIRE fallbacks, the final pair
    list (i_p, j_p), last_factor: (Factor, positions, pair list) of the last unshifted factor kept
    as a chord operator, or ()).

    Nine parameters: the caller (:func:`sim.minimizers.minimize.relax`, issue 26's) passes start,
    chord, sigma0 and patterns apart from the settings.
    """
    args = law.args()
    rcut = 2.0 * law.R + settings.skin
    b = _Box(W, H, args, settings, rcut, settings.max_step * law.R,
             PatternCache() if patterns is None else patterns)
    if start is None:
        i_p, j_p = cell_list_pairs(pos, W, H, rcut)
        f = np.zeros_like(pos)
        e = energy_forces(pos, i_p, j_p, W, H, *args, f)
    else:  # the pair list and forces relax() already computed at pos
        i_p, j_p, f, e = start
    r = _Run(pos, i_p, j_p, f, e, chord, sigma0)
    code = descent.MAX_ITER
    while r.it < settings.max_iter:
        if not (math.isfinite(r.e) and math.isfinite(r.fm)):
            code = descent.NON_FINITE
            break
        if r.fm <= settings.tol:
            code = descent.CONVERGED
            break
        if _phase_due(r, settings.quasi_newton_phase):
            if not _lbfgs(r, b):
                code = descent.NON_FINITE
                break
            continue
        r.it += 1
        fresh = r.chord is None
        if fresh:
            fac, sigma = factorize_shifted(r.pos, r.i_p, r.j_p, W, H, *args,
                                           sigma_start=0.25 * r.last_sigma, patterns=b.patterns)
            r.last_sigma = sigma
            r.qn_tried = False
            if settings.fire_through is not None and sigma > 0.0 and not r.fired:
                if not _slide(r, b):
                    code = descent.NON_FINITE
                    break
                continue
            if fac is not None:
                r.precond = fac
        else:
            fac, sigma = r.chord
        accelerate, r.full_step = r.full_step, False  # Anderson only while full steps are taken
        at = (r.pos, (r.i_p, r.j_p))
        step_ok = fac is not None and _line_search(r, b, fac, fresh, accelerate)
        if not step_ok and not _fallback(r, b):
            code = descent.NON_FINITE
            break
        _keep_chord(r, b, fresh, fac, sigma, step_ok, at)
        r.residuals.append(r.fm)
        if _stalled(r, b):
            code = descent.STALLED
            break
    return (r.pos, float(r.e), float(r.fm), r.it, r.n_eval, code, tuple(r.residuals), r.n_fallback,
            (r.i_p, r.j_p), r.last_factor)
