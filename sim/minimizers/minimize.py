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
from ..contact import Law
from ..linalg.factor import Factor, factorize
from ..linalg.sparsity import PatternCache
from ..forcefield import energy_forces, fmax
from ..neighbours import cell_list_pairs
from .newton import NewtonSettings, newton
from ..scene import MINIMIZERS

METHODS = MINIMIZERS  # the minimizers a scene may name (sim.scene)

#: FIRE 2.0 parameters of Guenole et al. (2020), Table 1 (also LAMMPS min_style fire defaults);
#: dt0 = None picks 0.1 sqrt(m / k0) with k0 = c_pp R^(alpha - 2) (the law's stiffness scale at an
#: overlap of R; unit masses); dmax is in units of R.
FIRE_DEFAULTS = dict(dt0=None, dtmax_factor=10.0, dtmin_factor=0.02, n_delay=20, f_inc=1.1,
                     f_dec=0.5, alpha0=0.25, f_alpha=0.99, n_negative_max=2000, dmax=0.1,
                     initial_delay=True)
_REASONS = {descent.MAX_ITER: "max_iter", descent.STALLED: "stalled",
            descent.NON_FINITE: "non_finite"}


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
          reuse=True, sigma0=None, patterns: PatternCache | None = None,
          fire_through=None, sd_order="index", sd_seed=0) -> Relaxation:
    """Relax ``pos_n2`` (N, 2; not modified) in the box (W, H) to the nearest minimum.

    method: "newton" (default), "fire" or "sd" (the paper's steepest descent with step
    ``step_size`` in R). Tolerances as in the module docstring. ``fire``: overrides of
    FIRE_DEFAULTS (also used by Newton's fallback). ``skin``: Verlet skin in R.
    ``chord``: for Newton, a positive-definite :class:`sim.linalg.factor.Factor` of a nearby Hessian (the
    previous step's minimum): iterations first reuse it (chord Newton, no new factorization) while
    each one cuts the max force to below 0.7 of the previous one, then refactorize.
    ``reuse``: Newton keeps each new positive-definite factor as its chord operator while every
    iteration cuts the max force to below 0.7 of the previous one, and refactorizes only then (a
    Shamanskii-type method: the factorization, not the force evaluation, is the cost here);
    ``reuse=False`` factorizes at every iteration (plain Newton, quadratic convergence).
    ``sigma0``: for Newton, a Levenberg shift (>= 0, units E / R^2) known to make the Hessian
    near the start positive definite (after a saddle escape): the shift ladder of the first
    indefinite iteration starts from a quarter of it instead of from the smallest shift.
    ``patterns``: for Newton, the :class:`sim.linalg.factor.PatternCache` its sparse factorizations
    share (a caller relaxing again on a similar pair list passes the same one; None: a new one).
    ``fire_through``: for Newton, None (default) or a max force (units E R, > 0): FIRE slides
    through the first indefinite Hessian of the relaxation down to it, then Newton finishes
    (:func:`sim.minimizers.newton.newton`).
    ``sd_order``: for sd, the order of its individual sweep, one of ``descent.ORDER_CODES``
    ("index", "reversed", "random", "collective"); ``sd_seed`` (an integer in [0, 2^64)) seeds
    the permutations of "random".
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    check_tolerances(tol_abs, tol_rel, max_iter)
    if sigma0 is not None and not (math.isfinite(sigma0) and sigma0 >= 0.0):
        raise ValueError(f"sigma0 must be None or a finite shift >= 0, got {sigma0!r}")
    if sd_order not in descent.ORDER_CODES:
        raise ValueError(f"sd_order must be one of {tuple(descent.ORDER_CODES)}, got {sd_order!r}")
    if isinstance(sd_seed, bool) or not isinstance(sd_seed, (int, np.integer)) or not (
            0 <= int(sd_seed) < 2 ** 64):
        raise ValueError(f"sd_seed must be an integer in [0, 2^64), got {sd_seed!r}")
    if fire_through is not None and not (math.isfinite(fire_through) and fire_through > 0.0):
        raise ValueError(f"fire_through must be None or a finite max force > 0, got "
                         f"{fire_through!r}")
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
    fmax0 = float(fmax(f0))
    tol = force_tolerance(fmax0, tol_abs, tol_rel)
    if method == "newton":
        settings = NewtonSettings(tol, max_iter, skin, _fire_args(fp),
                                  chord_rate=0.7 if reuse else 0.0, fire_through=fire_through)
        pos, e, fm, it, nev, code, residuals, n_fallback, pairs, last_factor = newton(
            pos, W, H, law, settings, start=(i_p, j_p, f0, e0), chord=chord, sigma0=sigma0,
            patterns=patterns)
        return Relaxation(pos, e, fm, fmax0, it, nev, code == descent.CONVERGED,
                          _reason(fm, tol_abs, tol_rel, fmax0, code), method, residuals,
                          n_fallback, pairs, last_factor)
    if method == "fire":
        e, fm, it, nev, code = descent.fire2(pos, W, H, *law.args(), skin, tol, int(max_iter),
                                             *_fire_args(fp))
    else:
        e, fm, it, nev, code = descent.steepest_descent(
            pos, W, H, *law.args(), skin, tol, int(max_iter), float(step_size),
            descent.ORDER_CODES[sd_order], np.uint64(sd_seed))
    return Relaxation(pos, float(e), float(fm), fmax0, int(it), int(nev) + 1,
                      code == descent.CONVERGED, _reason(fm, tol_abs, tol_rel, fmax0, code), method)


def _fire_args(fp):
    return (float(fp["dt0"]), float(fp["dtmax_factor"]), float(fp["dtmin_factor"]),
            int(fp["n_delay"]), float(fp["f_inc"]), float(fp["f_dec"]), float(fp["alpha0"]),
            float(fp["f_alpha"]), int(fp["n_negative_max"]), float(fp["dmax"]),
            bool(fp["initial_delay"]))


def verify_minimum(pos_n2, W, H, law: Law, skin=0.3,
                   patterns: PatternCache | None = None) -> Factor:
    """Factorize the Hessian at ``pos_n2``: ``.positive_definite`` certifies a minimum."""
    i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * law.R + skin)
    return factorize(pos_n2, i_p, j_p, W, H, *law.args(), patterns=patterns)
