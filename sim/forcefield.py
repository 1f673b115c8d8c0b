"""The force field: the one function that sums Hertzian pairs and walls, and the jitted kernels
built on it (:mod:`sim.evaluation` is its validated Python entry, with the observables).

:func:`accumulate` is the only place where pair and wall contributions are added up; every other
function here (and every minimizer and observable of ``sim``) calls it, with flags choosing what
is computed, so hot loops get energy and forces only.

Physics (paper, Model and Method; laws in :mod:`sim.contact`)

    U = sum_{listed pairs} V_pp(r_ij) + sum_particles sum_{4 walls} V_pw(h_iw)

with walls x = 0, x = W, y = 0 (floor) and y = H (piston) and h_iw the signed distance from centre
i to wall w (positive inside). Only listed pairs count: the list ``(i_p, j_p)`` must contain every
pair with r < 2R (build it with :func:`sim.neighbours.cell_list_pairs`, rcut >= 2R); walls are
checked for every particle. Definitions of the outputs (shapes from ``sim/__init__.py``):

energy
    U, in E R^2.
f_n2
    f = -grad U, (N, 2). The force on i due to j is f_ij = -V_pp'(r) (x_i - x_j)/r.
piston_force
    the force the particles exert on the piston y = H, positive when pushing it up (>= 0):
    sum_i -V_pw'(H - y_i).
e_n
    per-particle energy (N,): half of each pair's energy to each of its two particles and each
    wall energy to its particle, so sum(e_n) == U.
virial_n22
    per-particle virial (N, 2, 2), tension-positive, units of energy (stress x area):
    virial_i = sum_j (1/2) r_ij (x) f_ij + sum_walls r_iw (x) f_iw, with r_ij = x_j - x_i,
    r_iw = (contact point on the wall) - x_i and f_iw the wall's force on i. A wall adds
    h V_pw'(h) to the normal-normal component only. Compression gives negative values, and
    sum_i virial_i,yy = dU/d eps for the strain y -> (1 + eps) y, H -> (1 + eps) H (same for x, W).
    The mean stress of the packing is sum_i virial_i / (W H). By the third law, at any
    configuration sum_i virial_i,yy = -H piston_force - sum_i y_i f_i,y (and xx with W and the
    force on the wall x = W), so at an equilibrium sum_i virial_i,yy = -H piston_force.
hessian
    d^2 U / dq_a dq_b with q = (x0, y0, x1, y1, ...), (2N, 2N). A pair adds the block
    K = phi'' n n^T + (phi'/r)(I - n n^T) (n = r_ij / r, phi = V_pp) as +K on (i,i), (j,j) and -K on
    (i,j), (j,i); a wall adds V_pw'' on the diagonal entry of its normal coordinate. As triplets
    (rows, cols, vals) with duplicates to be summed.
"""
from __future__ import annotations

import math
import numpy as np
from numba import njit

from sim.contact import pair_potential, wall_potential

#: Hessian triplets per listed pair (four 2 x 2 blocks) and per particle (one per wall, at most 4).
HESS_PER_PAIR = 16
HESS_PER_PARTICLE = 4


@njit(cache=True)
def hessian_capacity(n_particles, n_pairs):
    """Length the triplet arrays hr/hc/hv must have for :func:`accumulate`: 16 P + 4 N."""
    return HESS_PER_PAIR * n_pairs + HESS_PER_PARTICLE * n_particles


@njit(cache=True)
def _add_wall(a, d, h, R, alpha, c_pw, sign, want_e_n, want_virial, want_hess,
              f_n2, e_n, virial_n22, hr, hc, hv, k):
    """One wall on particle a: normal coordinate d (0 = x, 1 = y), signed distance h, and
    sign = dh/dq_d (+1 for the walls at 0, -1 for those at W and H). Returns (energy, -phi'(h), k)."""
    phi, dphi, d2phi = wall_potential(h, R, alpha, c_pw)
    f_n2[a, d] -= sign * dphi
    if want_e_n:
        e_n[a] += phi
    if want_virial:
        virial_n22[a, d, d] += h * dphi
    if want_hess:
        hr[k] = 2 * a + d
        hc[k] = 2 * a + d
        hv[k] = d2phi
        k += 1
    return phi, -dphi, k


@njit(cache=True)
def accumulate(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, want_e_n, want_virial, want_hess,
               f_n2, e_n, virial_n22, hr, hc, hv):
    """Sum the listed pairs and the four walls; THE force-field loop (see the module docstring).

    Inputs: pos_n2 (N, 2) float64; i_p, j_p (P,) int64 with 0 <= i < j < N; box W, H; radius R;
    exponent alpha > 2; prefactors c_pp, c_pw (:func:`sim.contact.contact_prefactors`).
    Outputs, overwritten in place: f_n2 (N, 2) always; e_n (N,) if ``want_e_n``; virial_n22
    (N, 2, 2) if ``want_virial``; triplets hr, hc (int64) and hv (float64), each of length
    >= :func:`hessian_capacity` (16 P + 4 N), if ``want_hess``. An output whose flag is False is not
    touched and may be a dummy of any length.
    Returns ``(energy, piston_force, n_hess_entries)``; the first n_hess_entries triplets are
    filled (pairs out of contact and walls out of contact add none).
    """
    n = pos_n2.shape[0]
    n_pairs = i_p.shape[0]
    if pos_n2.ndim != 2 or pos_n2.shape[1] != 2:
        raise ValueError("pos_n2 must have shape (N, 2)")
    if f_n2.shape[0] != n or f_n2.shape[1] != 2:
        raise ValueError("f_n2 must have the shape (N, 2) of pos_n2")
    if j_p.shape[0] != n_pairs:
        raise ValueError("i_p and j_p must have the same length P")
    if not alpha > 2.0:
        raise ValueError("alpha must be > 2")
    if not R > 0.0:
        raise ValueError("R must be > 0")
    if want_e_n and e_n.shape[0] != n:
        raise ValueError("e_n must have length N")
    if want_virial and (virial_n22.shape[0] != n or virial_n22.shape[1] != 2
                        or virial_n22.shape[2] != 2):
        raise ValueError("virial_n22 must have shape (N, 2, 2)")
    if want_hess and (hr.shape[0] < hessian_capacity(n, n_pairs)
                      or hc.shape[0] < hessian_capacity(n, n_pairs)
                      or hv.shape[0] < hessian_capacity(n, n_pairs)):
        raise ValueError("hr, hc, hv must have length >= hessian_capacity(N, P) = 16 P + 4 N")

    f_n2[:, :] = 0.0
    if want_e_n:
        e_n[:] = 0.0
    if want_virial:
        virial_n22[:, :, :] = 0.0
    energy = 0.0
    piston = 0.0
    k = 0
    contact2 = 4.0 * R * R

    for p in range(n_pairs):
        i = i_p[p]
        j = j_p[p]
        if i < 0 or i >= j or j >= n:
            raise ValueError("pairs must satisfy 0 <= i_p < j_p < N")
        dx = pos_n2[j, 0] - pos_n2[i, 0]
        dy = pos_n2[j, 1] - pos_n2[i, 1]
        r2 = dx * dx + dy * dy
        if not r2 < contact2:
            continue
        if r2 == 0.0:
            raise ValueError("two particles coincide (r = 0): the pair force direction is undefined")
        r = math.sqrt(r2)
        phi, dphi, d2phi = pair_potential(r, R, alpha, c_pp)
        energy += phi
        g = dphi / r  # f_ij = g r_ij (force on i due to j); g < 0 pushes i away from j
        fx = g * dx
        fy = g * dy
        f_n2[i, 0] += fx
        f_n2[i, 1] += fy
        f_n2[j, 0] -= fx
        f_n2[j, 1] -= fy
        if want_e_n:
            e_n[i] += 0.5 * phi
            e_n[j] += 0.5 * phi
        if want_virial:
            wxx = 0.5 * dx * fx
            wxy = 0.5 * dx * fy
            wyy = 0.5 * dy * fy
            for a in (i, j):  # r_ji (x) f_ji = r_ij (x) f_ij: both get the same half
                virial_n22[a, 0, 0] += wxx
                virial_n22[a, 0, 1] += wxy
                virial_n22[a, 1, 0] += wxy
                virial_n22[a, 1, 1] += wyy
        if want_hess:
            ux = dx / r
            uy = dy / r
            kxx = d2phi * ux * ux + g * (1.0 - ux * ux)
            kyy = d2phi * uy * uy + g * (1.0 - uy * uy)
            kxy = (d2phi - g) * ux * uy
            for bi in range(2):
                for bj in range(2):
                    a_i = 2 * (i if bi == 0 else j)
                    a_j = 2 * (i if bj == 0 else j)
                    s = 1.0 if bi == bj else -1.0
                    hr[k] = a_i
                    hc[k] = a_j
                    hv[k] = s * kxx
                    hr[k + 1] = a_i
                    hc[k + 1] = a_j + 1
                    hv[k + 1] = s * kxy
                    hr[k + 2] = a_i + 1
                    hc[k + 2] = a_j
                    hv[k + 2] = s * kxy
                    hr[k + 3] = a_i + 1
                    hc[k + 3] = a_j + 1
                    hv[k + 3] = s * kyy
                    k += 4

    wall_reach = R  # V_pw vanishes for h >= R
    for a in range(n):
        x = pos_n2[a, 0]
        y = pos_n2[a, 1]
        if x < wall_reach:  # wall x = 0, h = x
            e, _, k = _add_wall(a, 0, x, R, alpha, c_pw, 1.0, want_e_n, want_virial, want_hess,
                                f_n2, e_n, virial_n22, hr, hc, hv, k)
            energy += e
        if W - x < wall_reach:  # wall x = W, h = W - x
            e, _, k = _add_wall(a, 0, W - x, R, alpha, c_pw, -1.0, want_e_n, want_virial,
                                want_hess, f_n2, e_n, virial_n22, hr, hc, hv, k)
            energy += e
        if y < wall_reach:  # floor y = 0, h = y
            e, _, k = _add_wall(a, 1, y, R, alpha, c_pw, 1.0, want_e_n, want_virial, want_hess,
                                f_n2, e_n, virial_n22, hr, hc, hv, k)
            energy += e
        if H - y < wall_reach:  # piston y = H, h = H - y; the particle pushes it with -phi'(h)
            e, push, k = _add_wall(a, 1, H - y, R, alpha, c_pw, -1.0, want_e_n, want_virial,
                                   want_hess, f_n2, e_n, virial_n22, hr, hc, hv, k)
            energy += e
            piston += push
    return energy, piston, k


@njit(cache=True)
def energy_forces(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f_n2):
    """Total energy U (returned) and forces f = -grad U (written into f_n2, (N, 2)); the hot path.

    Same inputs as :func:`accumulate`; only energy and forces are computed.
    """
    e_dummy = np.empty(0, dtype=np.float64)
    v_dummy = np.empty((0, 2, 2), dtype=np.float64)
    i_dummy = np.empty(0, dtype=np.int64)
    energy, _, _ = accumulate(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, False, False, False,
                              f_n2, e_dummy, v_dummy, i_dummy, i_dummy, e_dummy)
    return energy


@njit(cache=True)
def energy_forces_piston(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f_n2):
    """As :func:`energy_forces`, returning ``(energy, piston_force)``."""
    e_dummy = np.empty(0, dtype=np.float64)
    v_dummy = np.empty((0, 2, 2), dtype=np.float64)
    i_dummy = np.empty(0, dtype=np.int64)
    energy, piston, _ = accumulate(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, False, False,
                                   False, f_n2, e_dummy, v_dummy, i_dummy, i_dummy, e_dummy)
    return energy, piston


@njit(cache=True)
def fmax(f_n2):
    """The largest force magnitude on a particle, max_i |f_i| (E R), of forces ``f_n2`` (N, 2):
    what every minimizer's stopping rule compares with its tolerance."""
    m = 0.0
    for i in range(f_n2.shape[0]):
        a = f_n2[i, 0] * f_n2[i, 0] + f_n2[i, 1] * f_n2[i, 1]
        if a > m:
            m = a
    return math.sqrt(m)


@njit(cache=True)
def hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw):
    """Hessian of U as COO triplets ``(rows, cols, vals)`` (duplicates to be summed), 2N x 2N.

    Callable from jitted code; see :func:`hessian_csr` for the assembled matrix.
    """
    n = pos_n2.shape[0]
    cap = hessian_capacity(n, i_p.shape[0])
    hr = np.empty(cap, dtype=np.int64)
    hc = np.empty(cap, dtype=np.int64)
    hv = np.empty(cap, dtype=np.float64)
    f_scratch = np.empty((n, 2), dtype=np.float64)
    e_dummy = np.empty(0, dtype=np.float64)
    v_dummy = np.empty((0, 2, 2), dtype=np.float64)
    _, _, k = accumulate(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, False, False, True,
                         f_scratch, e_dummy, v_dummy, hr, hc, hv)
    return hr[:k], hc[:k], hv[:k]


@njit(cache=True)
def csr_from_triplets(rows, cols, vals, n_rows):
    """CSR arrays ``(indptr, indices, data)`` of the n_rows x n_rows matrix sum of the triplets.

    Duplicates are summed in the order they appear and column indices come out sorted (two
    stable counting sorts, O(M + n_rows)), so the result is deterministic and a symmetric set of
    triplets gives an exactly symmetric matrix. Rows and columns must lie in [0, n_rows).
    """
    m = rows.shape[0]
    if cols.shape[0] != m or vals.shape[0] != m:
        raise ValueError("rows, cols and vals must have the same length")
    for t in range(m):
        if rows[t] < 0 or rows[t] >= n_rows or cols[t] < 0 or cols[t] >= n_rows:
            raise ValueError("triplet indices must lie in [0, n_rows)")
    # stable counting sort by column, then by row: lexicographic (row, col) order
    by_col = np.empty(m, dtype=np.int64)
    start = np.zeros(n_rows + 1, dtype=np.int64)
    for t in range(m):
        start[cols[t] + 1] += 1
    for c in range(n_rows):
        start[c + 1] += start[c]
    for t in range(m):
        by_col[start[cols[t]]] = t
        start[cols[t]] += 1
    order = np.empty(m, dtype=np.int64)
    start[:] = 0
    for t in range(m):
        start[rows[t] + 1] += 1
    for r in range(n_rows):
        start[r + 1] += start[r]
    for s in range(m):
        t = by_col[s]
        order[start[rows[t]]] = t
        start[rows[t]] += 1
    # merge duplicates
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    indices = np.empty(m, dtype=np.int64)
    data = np.empty(m, dtype=np.float64)
    nnz = 0
    for s in range(m):
        t = order[s]
        if nnz > 0 and s > 0 and rows[order[s - 1]] == rows[t] and indices[nnz - 1] == cols[t]:
            data[nnz - 1] += vals[t]
        else:
            indices[nnz] = cols[t]
            data[nnz] = vals[t]
            indptr[rows[t] + 1] += 1
            nnz += 1
    for r in range(n_rows):
        indptr[r + 1] += indptr[r]
    return indptr, indices[:nnz].copy(), data[:nnz].copy()
