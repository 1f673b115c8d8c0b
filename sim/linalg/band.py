"""The banded path of the Hessian factorization: band storage, a blocked Cholesky and its solve.

The row-by-row particle order (:func:`band_order`) gives these packings' Hessians a narrow band
(half bandwidth about 2 m + 1 dofs for an m-wide box); :class:`sim.linalg.factor.Factor` takes this path
up to ``sim.linalg.factor.BANDED_MAX_KD``. For these small bands the jitted Cholesky here beats LAPACK's
dpbtrf, which pays a BLAS call per small block. Every sum runs in a fixed order (no fastmath): the
same numbers on every run.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _band_width(rows, cols, dof_map):
    """Half bandwidth of the matrix with entries (dof_map[rows], dof_map[cols])."""
    kd = 0
    for t in range(rows.shape[0]):
        d = abs(dof_map[rows[t]] - dof_map[cols[t]])
        if d > kd:
            kd = d
    return kd


@njit(cache=True)
def _to_lower_band(rows, cols, vals, dof_map, kd, shift):
    """Lower band storage abt[j, r] = A[j + r, j] (0 <= r <= kd; column j contiguous) of the
    matrix renumbered by ``dof_map`` (old dof -> new dof) plus ``shift`` I, duplicates summed in
    order (the shift last); zero diagonals (dofs with no stiffness) set to 1.
    Returns (abt (n_dof, kd + 1), n_zero_dofs)."""
    n_dof = dof_map.shape[0]
    abt = np.zeros((n_dof, kd + 1))
    for t in range(rows.shape[0]):
        i = dof_map[rows[t]]
        j = dof_map[cols[t]]
        if i >= j:
            abt[j, i - j] += vals[t]
    n_zero = 0
    for j in range(n_dof):
        if shift != 0.0:
            abt[j, 0] += shift
        if abt[j, 0] == 0.0:
            abt[j, 0] = 1.0
            n_zero += 1
    return abt, n_zero


#: columns per panel of the blocked band Cholesky
_NB = 8


@njit(cache=True)
def _pivot_column(abt, j, lim):
    """Column j of L: the square root of its pivot, the rest divided by it. False if the pivot
    is not positive (then left in place)."""
    d = abt[j, 0]
    if not d > 0.0:
        return False
    d = math.sqrt(d)
    abt[j, 0] = d
    inv = 1.0 / d
    col = abt[j, 1:1 + lim]
    for r in range(lim):
        col[r] *= inv
    return True


@njit(cache=True)
def band_cholesky(abt):
    """In-place Cholesky A = L L^T of a symmetric band matrix in lower band storage
    abt[j, r] = A[j + r, j] (as :func:`_to_lower_band` makes it; on return L[j + r, j]).

    Right-looking, in panels of _NB columns: each panel is factorized column by column, then the
    columns within kd below it get one rank-_NB update (eight products summed in a fixed order,
    no fastmath: the same numbers on every run). Loops run over array views, so that they
    vectorize. For half bandwidths up to about 60 it beats LAPACK's dpbtrf (at kd = 41: 0.16 ms
    against 0.20-0.23 ms), which pays a BLAS call per small block; at kd = 89 it takes 2.5 ms
    against dpbtrf's 2.2 ms (but the CHOLMOD path takes over there anyway).
    Returns 0, or j + 1 when the pivot of column j (left in abt[j, 0]) is not positive: the
    matrix is not positive definite."""
    n, w = abt.shape
    kd = w - 1
    nb = _NB
    pt = np.zeros((nb, nb + kd))  # pt[q, i - j0] = L[i, j0 + q]: the panel, dense
    for j0 in range(0, n, nb):
        jb = min(nb, n - j0)
        for q in range(jb):  # the panel itself, with updates only of its own later columns
            j = j0 + q
            lim = min(kd, n - 1 - j)
            if not _pivot_column(abt, j, lim):
                return j + 1
            col = abt[j, 1:1 + lim]
            for r in range(min(lim, jb - 1 - q)):
                l_r = col[r]
                tgt = abt[j + 1 + r, 0:lim - r]
                src = col[r:lim]
                for s in range(lim - r):
                    tgt[s] -= l_r * src[s]
        m = jb + kd
        for q in range(jb):
            j = j0 + q
            row = pt[q]
            for i in range(m):
                row[i] = 0.0
            lim = min(kd, n - 1 - j)
            src = abt[j, 0:lim + 1]
            dst = pt[q, q:q + lim + 1]
            for r in range(lim + 1):
                dst[r] = src[r]
        kend = min(j0 + jb + kd, n)
        if jb == nb:
            for k in range(j0 + jb, kend):
                c = k - j0
                a0 = pt[0, c]
                a1 = pt[1, c]
                a2 = pt[2, c]
                a3 = pt[3, c]
                a4 = pt[4, c]
                a5 = pt[5, c]
                a6 = pt[6, c]
                a7 = pt[7, c]
                smax = min(m - 1 - c, n - 1 - k)
                tgt = abt[k, 0:smax + 1]
                p0 = pt[0, c:c + smax + 1]
                p1 = pt[1, c:c + smax + 1]
                p2 = pt[2, c:c + smax + 1]
                p3 = pt[3, c:c + smax + 1]
                p4 = pt[4, c:c + smax + 1]
                p5 = pt[5, c:c + smax + 1]
                p6 = pt[6, c:c + smax + 1]
                p7 = pt[7, c:c + smax + 1]
                for s in range(smax + 1):
                    tgt[s] -= (((a0 * p0[s] + a1 * p1[s]) + (a2 * p2[s] + a3 * p3[s]))
                               + ((a4 * p4[s] + a5 * p5[s]) + (a6 * p6[s] + a7 * p7[s])))
        else:  # the last, short panel
            for k in range(j0 + jb, kend):
                c = k - j0
                smax = min(m - 1 - c, n - 1 - k)
                tgt = abt[k, 0:smax + 1]
                for q in range(jb):
                    a = pt[q, c]
                    p = pt[q, c:c + smax + 1]
                    for s in range(smax + 1):
                        tgt[s] -= a * p[s]
    return 0


@njit(cache=True)
def band_factor(rows, cols, vals, dof_map, max_kd, shift):
    """The banded path of :class:`sim.linalg.factor.Factor` in one call: half bandwidth kd; if
    kd <= ``max_kd``, band storage (plus ``shift`` I) and Cholesky. Returns (L in band storage,
    kd, n_zero_dofs, info, diag_max): info as :func:`band_cholesky` (-1: kd > max_kd, nothing
    done), diag_max the largest |entry|."""
    kd = _band_width(rows, cols, dof_map)
    dmax = 0.0
    for t in range(vals.shape[0]):
        a = abs(vals[t])
        if a > dmax:
            dmax = a
    if vals.shape[0] == 0:
        dmax = 1.0
    if kd > max_kd:
        return np.zeros((0, 1)), kd, 0, -1, dmax
    abt, n_zero = _to_lower_band(rows, cols, vals, dof_map, kd, shift)
    return abt, kd, n_zero, band_cholesky(abt), dmax


@njit(cache=True)
def band_solve(abt, dof_map, b):
    """Solve L L^T x = b with L from :func:`band_cholesky`, b and x in the original dof order
    (``dof_map``: old dof -> new). Forward substitution by columns (vectorized), back
    substitution by rows, each dot product in four partial sums added in a fixed order."""
    n, w = abt.shape
    kd = w - 1
    x = np.empty(n)
    for i in range(n):
        x[dof_map[i]] = b[i]
    for j in range(n):
        xj = x[j] / abt[j, 0]
        x[j] = xj
        lim = min(kd, n - 1 - j)
        xs = x[j + 1:j + 1 + lim]
        col = abt[j, 1:1 + lim]
        for r in range(lim):
            xs[r] -= col[r] * xj
    for j in range(n - 1, -1, -1):
        lim = min(kd, n - 1 - j)
        col = abt[j, 1:1 + lim]
        xs = x[j + 1:j + 1 + lim]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        q = lim - lim % 4
        for r in range(0, q, 4):
            s0 += col[r] * xs[r]
            s1 += col[r + 1] * xs[r + 1]
            s2 += col[r + 2] * xs[r + 2]
            s3 += col[r + 3] * xs[r + 3]
        for r in range(q, lim):
            s0 += col[r] * xs[r]
        x[j] = (x[j] - ((s0 + s1) + (s2 + s3))) / abt[j, 0]
    out = np.empty(n)
    for i in range(n):
        out[i] = x[dof_map[i]]
    return out


@njit(cache=True)
def band_order(pos_n2, R=1.0):
    """A particle order with a narrow Hessian band: rows bottom to top, each left to right.

    Rows are found from the data: sorted by y, a new row starts where consecutive y differ by more
    than R / 2 (rows of a triangular packing are sqrt(3) R apart, of a square one 2 R). For the
    lattice as built (sim.lattice) this is the identity; after a rearrangement (fewer rows) it
    keeps the half bandwidth near 2 x (particles per row) dofs instead of doubling it. Only the
    speed of the factorization depends on it, never the result beyond round-off.
    Returns dof_map (2N,) int64: old dof -> new dof."""
    n = pos_n2.shape[0]
    by_y = np.argsort(pos_n2[:, 1], kind="mergesort")
    row = np.zeros(n, dtype=np.int64)
    r = 0
    for q in range(1, n):
        if pos_n2[by_y[q], 1] - pos_n2[by_y[q - 1], 1] > 0.5 * R:
            r += 1
        row[by_y[q]] = r
    # within a row by x: sort on (row, x) with row as the major key
    span = 1.0
    for a in range(n):
        span = max(span, abs(pos_n2[a, 0]))
    key = np.empty(n)
    for a in range(n):
        key[a] = row[a] * (4.0 * span) + pos_n2[a, 0]
    order = np.argsort(key, kind="mergesort")
    dof_map = np.empty(2 * n, dtype=np.int64)
    for q in range(n):
        dof_map[2 * order[q]] = 2 * q
        dof_map[2 * order[q] + 1] = 2 * q + 1
    return dof_map
