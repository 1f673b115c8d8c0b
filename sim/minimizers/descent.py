"""First-order minimizers in numba: the paper's steepest descent and FIRE 2.0.

Both work on positions ``pos_n2`` (N, 2) in a box (W, H) with the contact law (R, alpha, c_pp,
c_pw) and keep their own Verlet list (cutoff 2R + skin, rebuilt when a particle has moved more
than skin/2). Both stop when the max force magnitude on a particle reaches ``tol`` (the caller
turns its absolute and relative tolerances into that one number, see :mod:`sim.minimizers.minimize`).

Return codes (``code`` below): 0 converged, 1 max_iter reached, 2 stalled (no accepted move can
lower the force further: the tolerance is below what the method can reach, e.g. round-off),
3 non-finite force or energy.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..forcefield import energy_forces, fmax
from ..neighbours import cell_list_pairs, needs_rebuild
from .kept_pairs import evaluate_kept, new_list, shuffle, sum_kept, sweep

CONVERGED, MAX_ITER, STALLED, NON_FINITE = 0, 1, 2, 3


@njit(cache=True)
def _evaluate(pos_n2, i_p, j_p, pos_ref, W, H, R, alpha, c_pp, c_pw, skin, f_n2):
    """Energy and forces (into ``f_n2``) at ``pos_n2`` on the Verlet list (i_p, j_p), rebuilt
    first (and ``pos_ref`` moved to ``pos_n2``) when a particle has moved more than skin / 2 since
    ``pos_ref``. Returns (energy, max force, i_p, j_p)."""
    if needs_rebuild(pos_n2, pos_ref, skin):
        i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * R + skin)
        pos_ref[:, :] = pos_n2
    e = energy_forces(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f_n2)
    return e, fmax(f_n2), i_p, j_p


@njit(cache=True)
def _status(e, fm, tol):
    """NON_FINITE (energy or max force not finite), CONVERGED (max force ``fm`` <= ``tol``), or
    -1: go on."""
    if not (math.isfinite(e) and math.isfinite(fm)):
        return NON_FINITE
    if fm <= tol:
        return CONVERGED
    return -1


@njit(cache=True)
def fire2(pos_n2, W, H, R, alpha, c_pp, c_pw, skin, tol, max_iter,
          dt0, dtmax_factor, dtmin_factor, n_delay, f_inc, f_dec, alpha0, f_alpha, n_negative_max,
          dmax, initial_delay):
    """FIRE 2.0 with the semi-implicit Euler integrator and the half step back (Guenole et al.,
    Comput. Mater. Sci. 175, 109584 (2020), Algorithm 2 / Table 1; unit masses).

    ``pos_n2`` is updated in place. Returns ``(energy, fmax, n_iter, n_force_evals, code)``.
    Parameters (the published defaults are set in :mod:`sim.minimizers.minimize`): initial time step dt0,
    dt_max = dtmax_factor dt0, dt_min = dtmin_factor dt0, N_delay, f_inc, f_dec, alpha_start,
    f_alpha, N_(P<0)max (stop after that many consecutive uphill steps: code STALLED), and dmax,
    the largest displacement of one coordinate in one step (in R).
    """
    n = pos_n2.shape[0]
    i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * R + skin)
    pos_ref = pos_n2.copy()
    f = np.zeros((n, 2))
    v = np.zeros((n, 2))
    e = energy_forces(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f)
    n_eval = 1
    fm = fmax(f)
    code = _status(e, fm, tol)
    if code >= 0:
        return e, fm, 0, n_eval, code
    dt = dt0
    dt_max = dtmax_factor * dt0
    dt_min = dtmin_factor * dt0
    a = alpha0
    last_negative = 0
    n_negative = 0
    dtv = dt
    for it in range(1, max_iter + 1):
        p = 0.0
        for i in range(n):
            p += v[i, 0] * f[i, 0] + v[i, 1] * f[i, 1]
        s1 = 1.0
        s2 = 0.0
        if p > 0.0:
            n_negative = 0
            vv = 0.0
            ff = 0.0
            for i in range(n):
                vv += v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
                ff += f[i, 0] * f[i, 0] + f[i, 1] * f[i, 1]
            s1 = 1.0 - a
            s2 = a * math.sqrt(vv / ff) if ff > 1e-300 else 0.0
            if it - last_negative > n_delay:
                dt = min(dt * f_inc, dt_max)
                a *= f_alpha
        else:
            last_negative = it
            if not (initial_delay and it < n_delay):
                a = alpha0
                if dt * f_dec >= dt_min:
                    dt *= f_dec
            n_negative += 1
            if n_negative > n_negative_max:
                return e, fm, it, n_eval, STALLED
            for i in range(n):
                pos_n2[i, 0] -= 0.5 * dtv * v[i, 0]
                pos_n2[i, 1] -= 0.5 * dtv * v[i, 1]
                v[i, 0] = 0.0
                v[i, 1] = 0.0
        vmax = 0.0
        for i in range(n):
            vmax = max(vmax, abs(v[i, 0]), abs(v[i, 1]))
        dtv = dt
        if dtv * vmax > dmax:
            dtv = dmax / vmax
        for i in range(n):
            for c in range(2):
                v[i, c] += dtv * f[i, c]
                if p > 0.0:
                    v[i, c] = s1 * v[i, c] + s2 * f[i, c]
                pos_n2[i, c] += dtv * v[i, c]
        e, fm, i_p, j_p = _evaluate(pos_n2, i_p, j_p, pos_ref, W, H, R, alpha, c_pp, c_pw, skin, f)
        n_eval += 1
        code = _status(e, fm, tol)
        if code >= 0:
            return e, fm, it, n_eval, code
    return e, fm, max_iter, n_eval, MAX_ITER


#: the individual sweep's orders (Scene.sd_order): codes passed to :func:`steepest_descent`
ORDER_INDEX, ORDER_REVERSED, ORDER_RANDOM, ORDER_COLLECTIVE = 0, 1, 2, 3
ORDER_CODES = {"index": ORDER_INDEX, "reversed": ORDER_REVERSED, "random": ORDER_RANDOM,
               "collective": ORDER_COLLECTIVE}


@njit(cache=True)
def steepest_descent(pos_n2, W, H, R, alpha, c_pp, c_pw, skin, tol, max_iter, step,
                     order=ORDER_INDEX, seed=0):
    """The paper's steepest descent, as this suite reads its text (Model and Method):

    "the particle positions are updated collectively and individually in sequence to reduce the
    energy of the system. The typical step size is s = 1e-3 R" and "the evolution ... is terminated
    when f_max reduces to about 0.1 % of its original value".

    Reading (documented choice): a displacement proportional to the force, x += mu F, with the
    mobility mu = s / f_max0 fixed for the whole relaxation, so that the first move of the most
    strongly pushed particle has length s. One iteration is
      1. a collective move of all particles, x += mu F(x), accepted only if the energy falls
         (otherwise mu is halved and the move is not made), then
      2. an individual sweep: particles one after the other, each moved by mu F_i computed from
         the current positions of its neighbours (Gauss-Seidel), a move accepted only if that
         particle's energy (its pairs and walls) falls. ``order`` (ORDER_CODES) is the sweep's
         order: particle index (ORDER_INDEX: rows from the floor up, left to right, which is
         itself mirror-asymmetric), its reverse, a permutation drawn anew for every sweep from
         ``seed`` (ORDER_RANDOM: the same seed gives the same permutations, bit for bit), or no
         individual sweep at all (ORDER_COLLECTIVE).
    "Falls" is decided by the energy while energy differences exceed round-off (1e-14 relative),
    and by the force magnitude below that, so tight absolute tolerances remain reachable.
    The alternative reading, fixed-length moves of s along each force, cannot reach the paper's
    tau = 1e-3: a move of length s changes a contact force by about k s (k the contact stiffness),
    far more than tau f_max0, so every move near the end is rejected and f_max stalls.

    Cost: every contact's energy and force are kept, per pair (:mod:`sim.kept_pairs`), and
    recomputed only when one of its two particles moves: an iteration evaluates each pair once
    for the collective move and twice in the sweep (once from each end), and sums the kept terms
    for the forces after it. ``n_force_evals`` counts those three evaluations' worth of pair
    arithmetic per iteration (one with ORDER_COLLECTIVE). Forces and energies agree with
    :func:`sim.forcefield.energy_forces` to rounding (the sums run in another order).

    ``pos_n2`` is updated in place. Returns ``(energy, fmax, n_iter, n_force_evals, code)``;
    code STALLED when mu has been halved below 1e-12 of its start (nothing can be accepted).
    """
    n = pos_n2.shape[0]
    pos_ref = pos_n2.copy()
    adj, cur, new, room = new_list(pos_n2, pos_ref, W, H, R, skin)
    f = np.zeros((n, 2))
    f_trial = np.zeros((n, 2))
    trial = pos_n2.copy()
    e = evaluate_kept(pos_n2, adj, W, H, R, alpha, c_pp, c_pw, f, cur)
    n_eval = 1
    fm = fmax(f)
    code = _status(e, fm, tol)
    if code >= 0:
        return e, fm, 0, n_eval, code
    perm = np.arange(n)
    if order == ORDER_REVERSED:
        perm = perm[::-1].copy()
    rng = np.uint64(seed) ^ np.uint64(0x9E3779B97F4A7C15)
    mu0 = step / fm
    mu = mu0
    for it in range(1, max_iter + 1):
        # 1. collective move
        for i in range(n):
            trial[i, 0] = pos_n2[i, 0] + mu * f[i, 0]
            trial[i, 1] = pos_n2[i, 1] + mu * f[i, 1]
        rebuilt = needs_rebuild(trial, pos_ref, skin)
        if rebuilt:  # new pair list: the kept terms of both states take its length
            adj, new, cur, room = new_list(trial, pos_ref, W, H, R, skin)
        e_trial = evaluate_kept(trial, adj, W, H, R, alpha, c_pp, c_pw, f_trial, new)
        fm_trial = fmax(f_trial)
        n_eval += 1
        if e_trial < e or (e_trial <= e + 1e-14 * abs(e) and fm_trial < fm):
            pos_n2[:, :] = trial
            e, fm = e_trial, fm_trial
            f, f_trial = f_trial, f
            cur, new = new, cur
        else:
            mu *= 0.5
            if mu < 1e-12 * mu0:
                return e, fm, it, n_eval, STALLED
            if rebuilt:  # the current state's terms on the new list
                evaluate_kept(pos_n2, adj, W, H, R, alpha, c_pp, c_pw, f_trial, cur)
                n_eval += 1
        if order == ORDER_COLLECTIVE:
            code = _status(e, fm, tol)
            if code >= 0:
                return e, fm, it, n_eval, code
            continue
        # 2. individual sweep (Gauss-Seidel) on the kept terms
        if order == ORDER_RANDOM:
            rng = shuffle(perm, rng)
        sweep(perm, pos_n2, adj, cur, room, mu, W, H, R, alpha, c_pp, c_pw)
        n_eval += 2
        if needs_rebuild(pos_n2, pos_ref, skin):
            adj, cur, new, room = new_list(pos_n2, pos_ref, W, H, R, skin)
            e = evaluate_kept(pos_n2, adj, W, H, R, alpha, c_pp, c_pw, f, cur)
            n_eval += 1
        else:
            e = sum_kept(pos_n2, adj, W, H, R, alpha, c_pw, f, cur)
        fm = fmax(f)
        code = _status(e, fm, tol)
        if code >= 0:
            return e, fm, it, n_eval, code
    return e, fm, max_iter, n_eval, MAX_ITER
