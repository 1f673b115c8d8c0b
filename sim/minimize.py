"""Relaxation to the nearest energy minimum: one entry point, three methods, one record.

:func:`relax` runs the paper's steepest descent (``"sd"``), FIRE 2.0 (``"fire"``) or Newton on the
exact Hessian (``"newton"``, the default), and returns a frozen :class:`Relaxation`. Every method
takes a relative stop (the paper's tau: max force <= tol_rel times its value at the start of this
relaxation) and an absolute one (max force <= tol_abs, units E R) and stops at whichever comes
first; the record says which (``reason``). Non-convergence is never silent: ``converged`` is False
and ``reason`` names why ("max_iter", "stalled", "non_finite").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import descent
from .contact import contact_prefactors
from .forcefield import energy_forces
from .neighbours import cell_list_pairs
from .newton import (Factor, _fmax, anderson_step, factorize, factorize_shifted, step_stats,
                     trial_point)

METHODS = ("newton", "fire", "sd")

#: FIRE 2.0 parameters of Guenole et al. (2020), Table 1 (also LAMMPS min_style fire defaults);
#: dt0 = None picks 0.1 sqrt(m / k0) with k0 = c_pp R^(alpha - 2) (the law's stiffness scale at an
#: overlap of R; unit masses); dmax is in units of R.
FIRE_DEFAULTS = dict(dt0=None, dtmax_factor=10.0, dtmin_factor=0.02, n_delay=20, f_inc=1.1,
                     f_dec=0.5, alpha0=0.25, f_alpha=0.99, n_negative_max=2000, dmax=0.1,
                     initial_delay=True)
_REASONS = {descent.MAX_ITER: "max_iter", descent.STALLED: "stalled",
            descent.NON_FINITE: "non_finite"}


@dataclass(frozen=True)
class Law:
    """The contact law: radius R, exponent alpha, pair and wall prefactors (see sim.contact)."""

    R: float = 1.0
    alpha: float = 2.5
    c_pp: float = 0.0
    c_pw: float = 0.0

    @classmethod
    def hertz(cls, E=1.0, nu=1.0 / 3.0, R=1.0, alpha=2.5) -> "Law":
        c_pp, c_pw = contact_prefactors(E, nu, R)
        return cls(float(R), float(alpha), c_pp, c_pw)

    @classmethod
    def from_scene(cls, scene) -> "Law":
        return cls.hertz(scene.E, scene.nu, scene.R, scene.alpha)

    def args(self):
        return (self.R, self.alpha, self.c_pp, self.c_pw)


@dataclass(frozen=True, eq=False)
class Relaxation:
    """Result of one relaxation.

    pos_n2 (N, 2) final positions; energy (E R^2); fmax final max force magnitude (E R);
    fmax_initial at the start; n_iter iterations; n_force_evals force evaluations; converged;
    reason: "tol_abs", "tol_rel" (converged) or "max_iter", "stalled", "non_finite";
    method; residuals: max force after each Newton iteration (empty for other methods);
    n_fallback: Newton iterations handed to FIRE because the Hessian was not positive definite;
    pairs: (i_p, j_p), a pair list valid at pos_n2 (built with rcut 2R + skin at positions
    within skin/2 of pos_n2, so it holds every contact), or () when the method keeps none;
    last_factor: (Factor, positions, pair list) of the last positive-definite Hessian factorization Newton
    made (at an iterate, not at pos_n2), or () if it made none: a chord operator for a next
    relaxation nearby.
    """

    pos_n2: np.ndarray
    energy: float
    fmax: float
    fmax_initial: float
    n_iter: int
    n_force_evals: int
    converged: bool
    reason: str
    method: str
    residuals: tuple = ()
    n_fallback: int = 0
    pairs: tuple = ()
    last_factor: tuple = ()


def force_tolerance(fmax0, tol_abs, tol_rel):
    """The max force a relaxation stops at: the larger of tol_abs and tol_rel x fmax0 (either
    may be None)."""
    t = 0.0
    if tol_abs is not None:
        t = max(t, tol_abs)
    if tol_rel is not None:
        t = max(t, tol_rel * fmax0)
    return t


def _reason(fmax, tol_abs, tol_rel, fmax0, code):
    if code != descent.CONVERGED:
        return _REASONS[code]
    if tol_abs is not None and fmax <= tol_abs:
        return "tol_abs"
    return "tol_rel" if tol_rel is not None else "tol_abs"


def check_tolerances(tol_abs, tol_rel, max_iter):
    if tol_abs is None and tol_rel is None:
        raise ValueError("tol_abs and tol_rel: at least one stopping tolerance must be set")
    if tol_abs is not None and not (math.isfinite(tol_abs) and tol_abs > 0):
        raise ValueError(f"tol_abs must be finite and > 0, got {tol_abs!r}")
    if tol_rel is not None and not (math.isfinite(tol_rel) and 0 < tol_rel < 1):
        raise ValueError(f"tol_rel must be in (0, 1), got {tol_rel!r}")
    if int(max_iter) < 1:
        raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")


def relax(pos_n2, W, H, law: Law, *, method="newton", tol_abs=1e-9, tol_rel=None,
          max_iter=200000, step_size=1e-3, skin=0.3, fire=None, chord=None,
          reuse=True, sigma0=None) -> Relaxation:
    """Relax ``pos_n2`` (N, 2; not modified) in the box (W, H) to the nearest minimum.

    method: "newton" (default), "fire" or "sd" (the paper's steepest descent with step
    ``step_size`` in R). Tolerances as in the module docstring. ``fire``: overrides of
    FIRE_DEFAULTS (also used by Newton's fallback). ``skin``: Verlet skin in R.
    ``chord``: for Newton, a positive-definite :class:`sim.newton.Factor` of a nearby Hessian (the
    previous step's minimum): iterations first reuse it (chord Newton, no new factorization) while
    each one cuts the max force to below 0.7 of the previous one, then refactorize.
    ``reuse``: Newton keeps each new positive-definite factor as its chord operator while every
    iteration cuts the max force to below 0.7 of the previous one, and refactorizes only then (a
    Shamanskii-type method: the factorization, not the force evaluation, is the cost here);
    ``reuse=False`` factorizes at every iteration (plain Newton, quadratic convergence).
    ``sigma0``: for Newton, a Levenberg shift (>= 0, units E / R^2) known to make the Hessian
    near the start positive definite (after a saddle escape): the shift ladder of the first
    indefinite iteration starts from a quarter of it instead of from the smallest shift.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    check_tolerances(tol_abs, tol_rel, max_iter)
    if sigma0 is not None and not (math.isfinite(sigma0) and sigma0 >= 0.0):
        raise ValueError(f"sigma0 must be None or a finite shift >= 0, got {sigma0!r}")
    pos = np.array(pos_n2, dtype=np.float64, copy=True)
    if pos.ndim != 2 or pos.shape[1] != 2:
        raise ValueError(f"pos_n2 must have shape (N, 2), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("pos_n2 must be finite (found NaN or inf)")
    fp = dict(FIRE_DEFAULTS)
    if fire:
        unknown = set(fire) - set(fp)
        if unknown:
            raise ValueError(f"fire: unknown parameter(s) {sorted(unknown)}; valid: {sorted(fp)}")
        fp.update(fire)
    if fp["dt0"] is None:
        fp["dt0"] = 0.1 / math.sqrt(max(law.c_pp * law.R ** (law.alpha - 2.0), 1e-300))
    fp["dmax"] = float(fp["dmax"]) * law.R
    f0 = np.zeros_like(pos)
    i_p, j_p = cell_list_pairs(pos, W, H, 2.0 * law.R + skin)
    e0 = energy_forces(pos, i_p, j_p, W, H, *law.args(), f0)
    fmax0 = float(_fmax(f0))
    tol = force_tolerance(fmax0, tol_abs, tol_rel)
    if method == "newton":
        return _newton(pos, W, H, law, tol, tol_abs, tol_rel, fmax0, max_iter, skin, fp, chord,
                       start=(i_p, j_p, f0, e0), chord_rate=0.7 if reuse else 0.0,
                       sigma0=sigma0)
    if method == "fire":
        e, fm, it, nev, code = descent.fire2(pos, W, H, *law.args(), skin, tol, int(max_iter),
                                             *_fire_args(fp))
    else:
        e, fm, it, nev, code = descent.steepest_descent(pos, W, H, *law.args(), skin, tol,
                                                        int(max_iter), float(step_size))
    return Relaxation(pos, float(e), float(fm), fmax0, int(it), int(nev) + 1,
                      code == descent.CONVERGED, _reason(fm, tol_abs, tol_rel, fmax0, code), method)


def _fire_args(fp):
    return (float(fp["dt0"]), float(fp["dtmax_factor"]), float(fp["dtmin_factor"]),
            int(fp["n_delay"]), float(fp["f_inc"]), float(fp["f_dec"]), float(fp["alpha0"]),
            float(fp["f_alpha"]), int(fp["n_negative_max"]), float(fp["dmax"]),
            bool(fp["initial_delay"]))


def _newton(pos, W, H, law, tol, tol_abs, tol_rel, fmax0, max_iter, skin, fp, chord=None,
            max_step=0.2, fallback_iter=2000, stall_window=8, start=None, stall_window_far=60,
            chord_rate=0.7, sigma0=None):
    """Newton with a backtracking line search, a Levenberg shift where the Hessian is not
    positive definite, and FIRE where even that makes no progress.

    Each iteration solves (H + sigma I) d = f (f = -grad U) by a symmetric factorization, sigma = 0
    when H is positive definite, else the smallest of a geometric ladder that makes it so (so a
    saddle is left along its unstable mode); the step is capped
    at ``max_step`` R for any particle and halved until the energy falls (Armijo, c = 1e-4) or, once
    energy differences are below round-off, until the max force falls. If the Hessian is not
    positive definite even shifted, or the line search fails, FIRE runs for up to
    ``fallback_iter`` iterations and Newton resumes. Stalls (in ``stall_window`` iterations neither the max force
    halved nor the energy fell beyond round-off: the tolerance is below round-off) stop with
    reason "stalled".
    Factor reuse (``chord_rate`` > 0): an unshifted factor, and the ``chord`` passed in, are used
    again for the following iterations (d = C^-1 f, no new factorization) while each cuts the max
    force to below ``chord_rate`` times the previous one; the first that does not is followed by a
    new factorization at the next iterate. Chord iterations after a full step (t = 1: the local
    regime) are Anderson-accelerated (:func:`sim.newton.anderson_step`, depth 2: a truncated
    GMRES on C^-1 H, about a fifth fewer solves over the paper's sweep); after a capped or
    backtracked step the history restarts, so a slide far from the factor's point is not
    extrapolated. The shift ladder starts from a quarter of the last shift that worked
    (Levenberg-Marquardt memory), or of ``sigma0`` at the first iteration (the shift that made
    a saddle's Hessian positive definite, when leaving it).
    """
    args = law.args()
    chord = None if chord is None else (chord, 0.0)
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
    fm = float(_fmax(f))
    residuals = [fm]
    n_fallback = 0
    last_sigma = 0.0 if sigma0 is None else sigma0
    best = fm
    e_best = e
    since_best = 0
    it = 0
    fire_args = _fire_args(fp)
    code = descent.MAX_ITER
    while it < max_iter:
        if not (math.isfinite(e) and math.isfinite(fm)):
            code = descent.NON_FINITE
            break
        if fm <= tol:
            code = descent.CONVERGED
            break
        it += 1
        fresh = chord is None
        if fresh:
            fac, sigma = factorize_shifted(pos, i_p, j_p, W, H, *args,
                                           sigma_start=0.25 * last_sigma)
            last_sigma = sigma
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
            e, fm, _, nev, code_f = descent.fire2(pos, W, H, *args, skin, tol, fallback_iter,
                                                  *fire_args)
            n_eval += nev
            i_p, j_p = cell_list_pairs(pos, W, H, rcut)
            pos_ref = pos.copy()
            e = energy_forces(pos, i_p, j_p, W, H, *args, f)
            fm = float(_fmax(f))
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
    return Relaxation(pos, float(e), float(fm), fmax0, it, n_eval, code == descent.CONVERGED,
                      _reason(fm, tol_abs, tol_rel, fmax0, code), "newton", tuple(residuals),
                      n_fallback, (i_p, j_p), last_factor)


def verify_minimum(pos_n2, W, H, law: Law, skin=0.3) -> Factor:
    """Factorize the Hessian at ``pos_n2``: ``.positive_definite`` certifies a minimum."""
    i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * law.R + skin)
    return factorize(pos_n2, i_p, j_p, W, H, *law.args())
