"""L-BFGS preconditioned by a Hessian factor: Newton's cheap phase where factorizations are dear.

On the sparse path (boxes wider than the banded Cholesky serves, m > 37) one factorization of the
Hessian costs as much as 15 to 20 solves with it (m = 100: 29 ms against 1.9 ms; m = 317: 0.50 s
against 0.05 s), and a push that rearranges the packing took Newton 50 to 200 of them, most on
indefinite Hessians (a Levenberg shift ladder, each rung a factorization). Through such a stretch
:func:`lbfgs_phase` keeps one factor P (the last minimum's Hessian, or a shifted Hessian of the
iterate) fixed and runs limited-memory BFGS with P^-1 as the initial inverse Hessian (Nocedal and
Wright, Numerical Optimization, 2nd ed., Algorithm 7.4 with H_0 = P^-1): each iteration costs one
solve with P and one force evaluation per line-search trial. P carries the far field of the
packing, whose Hessian barely changes; the BFGS pairs learn the few soft, changing modes of the
rearranging region. The phase ends when the max force is at the tolerance, or when it has stopped
paying (see :func:`lbfgs_phase`); Newton then factorizes at the iterate, which also gives the next
phase a better P.

Every step is an Armijo-backtracked descent step (the energy falls), capped at a largest particle
move, so the phase walks downhill and cannot settle on a saddle except on a set of starts of
measure zero; the minimum it reaches is certified afterwards by the caller (a Cholesky of the
Hessian there), as every Newton minimum is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: stopping codes of :func:`lbfgs_phase`
CONVERGED, SLOW, LINE_SEARCH, NON_FINITE = 0, 1, 2, 3
#: BFGS pairs kept
MEMORY = 10
#: the phase ends (Newton refactorizes) when in this many iterations the max force has not fallen
#: below REFRESH_GAIN times its value at the start of that window
REFRESH_WINDOW = 10
REFRESH_GAIN = 0.1
#: iterations at most in one phase
MAX_PHASE_ITER = 400


def two_loop(q, s_hist, y_hist, rho_hist, precond_solve):
    """H_k q for the L-BFGS inverse-Hessian H_k built from the pairs (s_i, y_i), oldest first,
    on H_0 = P^-1 (``precond_solve``). q (n,) is not modified."""
    q = q.copy()
    alphas = []
    for s, y, rho in zip(reversed(s_hist), reversed(y_hist), reversed(rho_hist)):
        a = rho * float(s @ q)
        q -= a * y
        alphas.append(a)
    r = precond_solve(q)
    for (s, y, rho), a in zip(zip(s_hist, y_hist, rho_hist), reversed(alphas)):
        b = rho * float(y @ r)
        r += (a - b) * s
    return r


@dataclass(frozen=True, eq=False)
class Iterate:
    """A point of a relaxation with its work space: positions ``pos`` (N, 2), forces ``f`` (N, 2),
    energy ``e``, max force ``fm``, the pair list (``i_p``, ``j_p``) built at ``pos_ref`` (N, 2),
    and two work arrays of pos's shape, ``trial`` and ``f_t`` (the line search's trial point and
    its forces)."""

    pos: np.ndarray
    f: np.ndarray
    e: float
    fm: float
    i_p: np.ndarray
    j_p: np.ndarray
    pos_ref: np.ndarray
    trial: np.ndarray
    f_t: np.ndarray


@dataclass(frozen=True)
class PhaseLimits:
    """When one L-BFGS phase stops (:func:`lbfgs_phase`): ``memory`` BFGS pairs kept; the phase
    is SLOW when in ``window`` iterations the max force has not fallen below ``gain`` times its
    value at the window's start (nor the energy by more than the model promised), or after
    ``max_iter`` iterations (an integer >= 1)."""

    memory: int = MEMORY
    window: int = REFRESH_WINDOW
    gain: float = REFRESH_GAIN
    max_iter: int = MAX_PHASE_ITER


class _Pairs:
    """The BFGS pairs (s_i, y_i, rho_i = 1 / s_i . y_i), oldest first, at most ``memory``."""

    def __init__(self, memory):
        self.memory = memory
        self.clear()

    def clear(self):
        self.s, self.y, self.rho = [], [], []

    def direction(self, g, precond_solve):
        return two_loop(g, self.s, self.y, self.rho, precond_solve)

    def add(self, s, y):
        """Store (s, y) unless s . y <= 1e-12 |s| |y| (the update would not stay positive
        definite), dropping the oldest beyond ``memory``."""
        sy = float(s @ y)
        if sy > 1e-12 * math.sqrt(float(s @ s) * float(y @ y)):
            self.s.append(s)
            self.y.append(y)
            self.rho.append(1.0 / sy)
            if len(self.s) > self.memory:
                del self.s[0], self.y[0], self.rho[0]


def _step(at: Iterate, pairs: _Pairs, precond_solve, trial_point, max_step):
    """One line search from ``at`` on the L-BFGS direction, retried once on P^-1 f with the pairs
    cleared. Returns (accepted, energy and max force at the trial point, i_p, j_p, pos_ref,
    force evaluations, the first direction's slope f . d)."""
    pos, e, fm, i_p, j_p, pos_ref = at.pos, at.e, at.fm, at.i_p, at.j_p, at.pos_ref
    g = at.f.ravel()
    n_eval = 0
    first_slope = None
    e_t = fm_t = None
    for _attempt in range(2):
        d = pairs.direction(g, precond_solve)
        dd = d.reshape(-1, 2)
        md = float(np.sqrt(np.max(dd[:, 0] ** 2 + dd[:, 1] ** 2))) if dd.size else 0.0
        slope = float(g @ d)
        if first_slope is None:
            first_slope = slope
        if not (slope > 0.0 and math.isfinite(md)):
            pairs.clear()
            continue
        t = 1.0 if md <= max_step else max_step / md
        for _ in range(30):
            e_t, fm_t, rebuilt, i_p, j_p = trial_point(pos, d, t, i_p, j_p, pos_ref,
                                                       at.trial, at.f_t)
            if rebuilt:
                pos_ref = at.trial.copy()
            n_eval += 1
            if e_t <= e - 1e-4 * t * slope or (fm_t < fm and e_t <= e + 1e-12 * abs(e)):
                return True, e_t, fm_t, i_p, j_p, pos_ref, n_eval, first_slope
            t *= 0.5
        pairs.clear()  # retry on P^-1 f alone
    return False, e_t, fm_t, i_p, j_p, pos_ref, n_eval, first_slope


def lbfgs_phase(start: Iterate, precond_solve, trial_point, tol, max_step,
                limits: PhaseLimits = PhaseLimits()):
    """Preconditioned L-BFGS from the :class:`Iterate` ``start`` (positions ``pos`` (N, 2) with
    forces ``f``, energy ``e``, max force ``fm`` and pair list (i_p, j_p) built at ``pos_ref``),
    until the max force is at most ``tol``.

    ``precond_solve(b)``: P^-1 b, P symmetric positive definite. ``trial_point(pos, d, t, i_p,
    j_p, pos_ref, trial, f_t)`` evaluates pos + t d into ``trial`` (energy, forces into ``f_t``,
    the pair list rebuilt when needed) and returns (energy, max force, rebuilt, i_p, j_p).
    ``max_step``: the largest particle move of one step (a length). The iterate's ``trial``,
    ``f_t``: work arrays (swapped with pos, f on acceptance). ``limits``: :class:`PhaseLimits`.

    Steps (:func:`_step`): t = 1 on the L-BFGS direction (capped to ``max_step``), halved until
    the energy falls (Armijo, c = 1e-4) or, once energy differences are below round-off, until
    the max force falls; a failed search is retried once on P^-1 f with the memory cleared.
    Pairs with s . y <= 1e-12 |s| |y| are not stored (the update would not stay positive
    definite). The phase stops with CONVERGED (max force <= tol), SLOW (in ``window`` iterations
    the max force has not fallen below ``gain`` times its value at the window's start, nor the
    energy by more than twice what the quadratic model f . H_k f / 2 promised there, a slide
    through a rearrangement; or ``max_iter`` iterations: a new factor would serve better),
    LINE_SEARCH (no descent step even on P^-1 f) or NON_FINITE.

    Returns (the last :class:`Iterate`, n_iter, n_eval, code, residuals).
    """
    at = start
    window, gain, max_iter = limits.window, limits.gain, limits.max_iter
    pairs = _Pairs(limits.memory)
    n_iter = n_eval = 0
    residuals = []
    code = SLOW
    window_start = at.fm
    e_window, pred_window = at.e, None  # the window's start energy and the model's decrease there
    since = 0
    while True:
        if not (math.isfinite(at.e) and math.isfinite(at.fm)):
            code = NON_FINITE
            break
        if at.fm <= tol:
            code = CONVERGED
            break
        if n_iter >= max_iter:
            code = SLOW
            break
        accepted, e_t, fm_t, i_p, j_p, pos_ref, n_ev, slope = _step(at, pairs, precond_solve,
                                                                    trial_point, max_step)
        n_eval += n_ev
        if pred_window is None:
            pred_window = 0.5 * slope
        if not accepted:
            at = Iterate(at.pos, at.f, at.e, at.fm, i_p, j_p, pos_ref, at.trial, at.f_t)
            code = LINE_SEARCH
            break
        pairs.add((at.trial - at.pos).ravel(), (at.f - at.f_t).ravel())  # y: g = -f
        at = Iterate(at.trial, at.f_t, e_t, fm_t, i_p, j_p, pos_ref, at.pos, at.f)
        n_iter += 1
        residuals.append(at.fm)
        since += 1
        if at.fm < gain * window_start:
            window_start, e_window, pred_window, since = at.fm, at.e, None, 0
        elif since >= window:
            if e_window - at.e > 2.0 * pred_window:  # far from the quadratic regime: a slide goes on
                window_start, e_window, pred_window, since = at.fm, at.e, None, 0
            else:
                code = SLOW
                break
    return at, n_iter, n_eval, code, residuals
