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

from ..contact import power_law
from ..forcefield import energy_forces, fmax
from ..neighbours import cell_list_pairs, needs_rebuild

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


@njit(cache=True)
def steepest_descent(pos_n2, W, H, R, alpha, c_pp, c_pw, skin, tol, max_iter, step):
    """The paper's steepest descent, as this suite reads its text (Model and Method):

    "the particle positions are updated collectively and individually in sequence to reduce the
    energy of the system. The typical step size is s = 1e-3 R" and "the evolution ... is terminated
    when f_max reduces to about 0.1 % of its original value".

    Reading (documented choice): a displacement proportional to the force, x += mu F, with the
    mobility mu = s / f_max0 fixed for the whole relaxation, so that the first move of the most
    strongly pushed particle has length s. One iteration is
      1. a collective move of all particles, x += mu F(x), accepted only if the energy falls
         (otherwise mu is halved and the move is not made), then
      2. an individual sweep: particles in index order, each moved by mu F_i computed from the
         current positions of its neighbours (Gauss-Seidel), a move accepted only if that
         particle's energy (its pairs and walls) falls.
    "Falls" is decided by the energy while energy differences exceed round-off (1e-14 relative),
    and by the force magnitude below that, so tight absolute tolerances remain reachable.
    The alternative reading, fixed-length moves of s along each force, cannot reach the paper's
    tau = 1e-3: a move of length s changes a contact force by about k s (k the contact stiffness),
    far more than tau f_max0, so every move near the end is rejected and f_max stalls.

    ``pos_n2`` is updated in place. Returns ``(energy, fmax, n_iter, n_force_evals, code)``;
    code STALLED when mu has been halved below 1e-12 of its start (nothing can be accepted).
    """
    n = pos_n2.shape[0]
    i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * R + skin)
    pos_ref = pos_n2.copy()
    f = np.zeros((n, 2))
    f_trial = np.zeros((n, 2))
    trial = pos_n2.copy()
    e = energy_forces(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f)
    n_eval = 1
    fm = fmax(f)
    code = _status(e, fm, tol)
    if code >= 0:
        return e, fm, 0, n_eval, code
    mu0 = step / fm
    mu = mu0
    # per-particle adjacency (CSR) for the individual sweep, rebuilt with the Verlet list
    for it in range(1, max_iter + 1):
        # 1. collective move
        for i in range(n):
            trial[i, 0] = pos_n2[i, 0] + mu * f[i, 0]
            trial[i, 1] = pos_n2[i, 1] + mu * f[i, 1]
        e_trial, fm_trial, i_p, j_p = _evaluate(trial, i_p, j_p, pos_ref, W, H, R, alpha, c_pp,
                                                c_pw, skin, f_trial)
        n_eval += 1
        if e_trial < e or (e_trial <= e + 1e-14 * abs(e) and fm_trial < fmax(f)):
            pos_n2[:, :] = trial
            e = e_trial
            f[:, :] = f_trial
        else:
            mu *= 0.5
            if mu < 1e-12 * mu0:
                return e, fmax(f), it, n_eval, STALLED
        # 2. individual sweep (Gauss-Seidel), local energies from the pair list
        starts, nbrs = _adjacency(i_p, j_p, n)
        for i in range(n):
            fx, fy, ei = _particle_force(i, pos_n2, starts, nbrs, W, H, R, alpha, c_pp, c_pw)
            ox = pos_n2[i, 0]
            oy = pos_n2[i, 1]
            pos_n2[i, 0] = ox + mu * fx
            pos_n2[i, 1] = oy + mu * fy
            gx, gy, ei_new = _particle_force(i, pos_n2, starts, nbrs, W, H, R, alpha, c_pp, c_pw)
            better = ei_new < ei or (ei_new <= ei + 1e-14 * abs(ei)
                                     and gx * gx + gy * gy < fx * fx + fy * fy)
            if not better:
                pos_n2[i, 0] = ox
                pos_n2[i, 1] = oy
        n_eval += 1
        e, fm, i_p, j_p = _evaluate(pos_n2, i_p, j_p, pos_ref, W, H, R, alpha, c_pp, c_pw, skin, f)
        n_eval += 1
        code = _status(e, fm, tol)
        if code >= 0:
            return e, fm, it, n_eval, code
    return e, fm, max_iter, n_eval, MAX_ITER


@njit(cache=True)
def _adjacency(i_p, j_p, n):
    """CSR adjacency of the pair list: neighbours of particle a are nbrs[starts[a]:starts[a+1]]."""
    deg = np.zeros(n + 1, dtype=np.int64)
    for p in range(i_p.shape[0]):
        deg[i_p[p] + 1] += 1
        deg[j_p[p] + 1] += 1
    for a in range(n):
        deg[a + 1] += deg[a]
    fill = deg[:-1].copy()
    nbrs = np.empty(deg[n], dtype=np.int64)
    for p in range(i_p.shape[0]):
        nbrs[fill[i_p[p]]] = j_p[p]
        fill[i_p[p]] += 1
        nbrs[fill[j_p[p]]] = i_p[p]
        fill[j_p[p]] += 1
    return deg, nbrs


@njit(cache=True)
def _particle_force(i, pos_n2, starts, nbrs, W, H, R, alpha, c_pp, c_pw):
    """Force on particle i and the energy of its own contacts (its pairs, whole, and its walls).

    The one place besides :func:`sim.forcefield.accumulate` that evaluates contacts: the paper's
    sequential sweep needs one particle at a time, and a whole-system evaluation per particle would
    make it O(N^2). It uses the same kernel (:func:`sim.contact.power_law`) so the law has one source,
    and a test checks it against the force field.
    """
    x = pos_n2[i, 0]
    y = pos_n2[i, 1]
    fx = 0.0
    fy = 0.0
    en = 0.0
    d = 2.0 * R
    for q in range(starts[i], starts[i + 1]):
        j = nbrs[q]
        dx = x - pos_n2[j, 0]
        dy = y - pos_n2[j, 1]
        r = math.sqrt(dx * dx + dy * dy)
        if r < d and r > 0.0:
            v, dv, _ = power_law(d - r, c_pp, alpha)
            en += v
            fx += dv * dx / r
            fy += dv * dy / r
    for h, sx, sy in ((x, 1.0, 0.0), (W - x, -1.0, 0.0), (y, 0.0, 1.0), (H - y, 0.0, -1.0)):
        v, dv, _ = power_law(R - h, c_pw, alpha)
        en += v
        fx += dv * sx
        fy += dv * sy
    return fx, fy, en
