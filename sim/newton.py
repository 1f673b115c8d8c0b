"""Newton's method on the exact sparse Hessian, and what the Hessian certifies.

The Hessian comes from :func:`sim.forcefield.hessian_triplets` (the one force-field sum). It is
factorized symmetrically:

* banded Cholesky (LAPACK dpbtrf) when the degrees of freedom have a narrow band, as the
  row-by-row particle order gives for these packings (bandwidth about 4 m + 3 for an m-wide box);
* otherwise a sparse LDL^T without pivoting under an approximate-minimum-degree ordering (QDLDL,
  the `qdldl` package of OSQP: 2.4 s against SuperLU's 8.6 s for 2e5 dofs), whose pivots give the
  inertia by Sylvester's law.

Either way the factorization tells whether the Hessian is positive definite: that is the
certificate that a zero-force state is a minimum and not a saddle. Degrees of freedom with no
stiffness at all (a particle without any contact: a rattler, which feels no force) are taken out by
putting 1 on their diagonal; they are counted and reported as zero modes.
"""
from __future__ import annotations

import math

import numpy as np
import qdldl
import scipy.linalg.lapack as lapack
import scipy.sparse
from numba import njit

from .descent import _fmax  # noqa: F401  (re-exported for sim.minimize)
from .forcefield import hessian_triplets

#: use the banded Cholesky when the half bandwidth is at most this many degrees of freedom
BANDED_MAX_KD = 400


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
def _to_lower_band(rows, cols, vals, dof_map, kd):
    """Lower band storage ab[i - j, j] = A[i, j] (j <= i <= j + kd) of the matrix renumbered by
    ``dof_map`` (old dof -> new dof), duplicates summed; zero diagonals (dofs with no stiffness)
    set to 1. Returns (ab, n_zero_dofs)."""
    n_dof = dof_map.shape[0]
    abt = np.zeros((n_dof, kd + 1))  # returned transposed: Fortran order, as LAPACK wants it
    for t in range(rows.shape[0]):
        i = dof_map[rows[t]]
        j = dof_map[cols[t]]
        if i >= j:
            abt[j, i - j] += vals[t]
    n_zero = 0
    for j in range(n_dof):
        if abt[j, 0] == 0.0:
            abt[j, 0] = 1.0
            n_zero += 1
    return abt.T, n_zero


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


class Factor:
    """A symmetric factorization of the Hessian at one configuration.

    ``positive_definite``: the certificate (all pivots > 0). ``n_negative``: number of negative
    eigenvalues when known (sparse path), else 0 / unknown (-1) for a failed Cholesky.
    ``solve(b)`` solves H x = b (only when positive definite, or on the sparse path).
    ``n_zero_modes``: dofs without any stiffness (rattlers), regularized out.
    ``dof_map`` (2N,): the renumbering of the degrees of freedom used by the banded path (e.g.
    :func:`band_order`; None: as given). Inputs and outputs are always in the original order.
    """

    def __init__(self, rows, cols, vals, n_dof, dof_map=None):
        self.n_dof = n_dof
        self._triplets = (rows, cols, vals)
        self.diag_max = float(np.max(np.abs(vals))) if vals.size else 1.0
        if dof_map is None:
            dof_map = np.arange(n_dof, dtype=np.int64)
        kd = int(_band_width(rows, cols, dof_map)) if rows.shape[0] else 0
        self.kind = "banded" if kd <= BANDED_MAX_KD else "sparse"
        self.kd = kd
        if self.kind == "banded":
            self._map = dof_map
            ab, self.n_zero_modes = _to_lower_band(rows, cols, vals, dof_map, kd)
            c, info = lapack.dpbtrf(ab, lower=1, overwrite_ab=1)
            self._c = c
            self.positive_definite = info == 0
            self.n_negative = 0 if info == 0 else -1
        else:
            a = scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(n_dof, n_dof)).tocsc()
            d = a.diagonal()
            zero = d == 0.0
            self.n_zero_modes = int(zero.sum())
            if self.n_zero_modes:
                a = a + scipy.sparse.diags(zero.astype(float), format="csc")
            self._a = a
            try:
                # LDL^T with an AMD ordering (QDLDL): ~4x faster than SuperLU here at 2e5 dofs
                lu = qdldl.Solver(scipy.sparse.triu(a, format="csc"))
                piv = lu.factors()[1]
                self.n_negative = int(np.sum(piv < 0.0))
                self.positive_definite = bool(self.n_negative == 0 and np.all(piv > 0.0))
                self._lu = lu
            except (RuntimeError, ValueError):  # a zero pivot: exactly singular
                self._lu = None
                self.positive_definite = False
                self.n_negative = -1

    def solve(self, b):
        if self.kind == "banded":
            if not self.positive_definite:
                raise RuntimeError("solve: the Hessian is not positive definite")
            bp = np.empty(self.n_dof)
            bp[self._map] = b
            x, info = lapack.dpbtrs(self._c, bp, lower=1, overwrite_b=1)
            return x[self._map]
        if self._lu is None:
            raise RuntimeError("solve: the Hessian is singular")
        return self._lu.solve(b)

    def matrix(self):
        """The (regularized) Hessian as a scipy sparse CSR matrix, in the original dof order."""
        if self.kind == "sparse":
            return self._a.tocsr()
        rows, cols, vals = self._triplets
        a = scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(self.n_dof, self.n_dof)).tocsr()
        d = a.diagonal()
        if np.any(d == 0.0):
            a = a + scipy.sparse.diags((d == 0.0).astype(float), format="csr")
        return a


def factorize(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw) -> Factor:
    """Assemble the Hessian at ``pos_n2`` and factorize it (see :class:`Factor`)."""
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    return Factor(rows, cols, vals, 2 * pos_n2.shape[0], band_order(pos_n2, R))


def factorize_shifted(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, max_tries=12,
                      sigma_start=None, skip_unshifted=False, triplets=None):
    """Factorize H + sigma I with a small sigma >= 0 that makes it positive definite (the
    Levenberg shift of a trust-region Newton step). Returns (Factor, sigma); Factor None when even
    the largest shift failed; sigma = 0 means H itself is positive definite.

    Shifts tried: 0 (unless ``skip_unshifted``, e.g. a factorization at these positions just
    failed), then ``sigma_start`` (e.g. a quarter of the shift that worked at the previous Newton
    iteration: Levenberg-Marquardt memory, so a run of indefinite iterates costs about one
    factorization each) or, without one, s0 = 1e-6 of the largest Hessian entry, growing fourfold.
    A ``sigma_start`` below s0 / 4 counts as none: the unshifted H is tried first.
    ``triplets``: the Hessian (rows, cols, vals) when the caller already has it."""
    rows, cols, vals = (hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
                        if triplets is None else triplets)
    n_dof = 2 * pos_n2.shape[0]
    dmax = float(np.max(np.abs(vals))) if vals.size else 1.0
    dof_map = band_order(pos_n2, R)
    s0 = 1e-6 * dmax
    remembered = sigma_start is not None and sigma_start >= 0.25 * s0
    if not (skip_unshifted or remembered):
        fac = Factor(rows, cols, vals, n_dof, dof_map)
        if fac.positive_definite:
            return fac, 0.0
    sigma = sigma_start if remembered else s0
    diag = np.arange(n_dof, dtype=np.int64)
    rows_s, cols_s = np.concatenate([rows, diag]), np.concatenate([cols, diag])
    for _ in range(max_tries):
        fac = Factor(rows_s, cols_s, np.concatenate([vals, np.full(n_dof, sigma)]), n_dof, dof_map)
        if fac.positive_definite:
            return fac, sigma
        sigma *= 4.0
    return None, sigma


def lowest_mode(factor: Factor, v0=None, shift=0.0, n_iter=200, rtol=1e-10):
    """Lowest eigenpair ``(lam, v)`` of the Hessian H, v of shape (2N,), unit norm.

    ``factor`` is a positive-definite factorization of H + shift I (shift = 0 at a minimum; at a
    saddle, the shift from :func:`factorize_shifted`). Inverse iteration with it converges to the
    eigenvalue of H nearest -shift, which is the lowest one since H + shift I is positive
    definite; warm-started from ``v0`` (the previous step's mode) it takes a few solves.
    Returns lam = Rayleigh quotient of H.
    """
    if not factor.positive_definite:
        raise ValueError("lowest_mode: factor must be positive definite (use factorize_shifted)")
    n = factor.n_dof
    rng = np.random.default_rng(12345)
    v = rng.standard_normal(n) if v0 is None or np.shape(v0) != (n,) else np.array(v0, float)
    v /= np.linalg.norm(v)
    a = factor.matrix()
    lam_old = math.inf
    lam = lam_old
    for _ in range(n_iter):
        w = factor.solve(v)
        v = w / np.linalg.norm(w)
        lam = float(v @ (a @ v)) - shift
        if abs(lam - lam_old) <= rtol * max(abs(lam), 1e-300):
            break
        lam_old = lam
    return lam, v


@njit(cache=True)
def _max_disp(d):
    m = 0.0
    for i in range(d.shape[0] // 2):
        a = d[2 * i] * d[2 * i] + d[2 * i + 1] * d[2 * i + 1]
        if a > m:
            m = a
    return math.sqrt(m)
