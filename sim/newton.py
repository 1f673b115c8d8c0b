"""Newton's method on the exact sparse Hessian, and what the Hessian certifies.

The Hessian comes from :func:`sim.forcefield.hessian_triplets` (the one force-field sum). It is
factorized symmetrically:

* banded Cholesky (LAPACK dpbtrf) when the degrees of freedom have a narrow band, as the
  row-by-row particle order gives for these packings (bandwidth about 4 m + 3 for an m-wide box);
* otherwise a sparse LDL^T-like LU without row pivoting (SuperLU, symmetric mode), whose pivots give
  the inertia by Sylvester's law.

Either way the factorization tells whether the Hessian is positive definite: that is the
certificate that a zero-force state is a minimum and not a saddle. Degrees of freedom with no
stiffness at all (a particle without any contact: a rattler, which feels no force) are taken out by
putting 1 on their diagonal; they are counted and reported as zero modes.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg.lapack as lapack
import scipy.sparse
import scipy.sparse.linalg
from numba import njit

from .descent import _fmax  # noqa: F401  (re-exported for sim.minimize)
from .forcefield import energy_forces, hessian_triplets

#: use the banded Cholesky when the half bandwidth is at most this many degrees of freedom
BANDED_MAX_KD = 400


@njit(cache=True)
def _band_width(rows, cols):
    kd = 0
    for t in range(rows.shape[0]):
        d = rows[t] - cols[t]
        if d > kd:
            kd = d
    return kd


@njit(cache=True)
def _to_lower_band(rows, cols, vals, n_dof, kd):
    """Lower band storage ab[i - j, j] = A[i, j] (j <= i <= j + kd), duplicates summed;
    zero diagonals (dofs with no stiffness) set to 1. Returns (ab, n_zero_dofs)."""
    ab = np.zeros((kd + 1, n_dof))
    for t in range(rows.shape[0]):
        i = rows[t]
        j = cols[t]
        if i >= j:
            ab[i - j, j] += vals[t]
    n_zero = 0
    for j in range(n_dof):
        if ab[0, j] == 0.0:
            ab[0, j] = 1.0
            n_zero += 1
    return ab, n_zero


class Factor:
    """A symmetric factorization of the Hessian at one configuration.

    ``positive_definite``: the certificate (all pivots > 0). ``n_negative``: number of negative
    eigenvalues when known (sparse path), else 0 / unknown (-1) for a failed Cholesky.
    ``solve(b)`` solves H x = b (only when positive definite, or on the sparse path).
    ``n_zero_modes``: dofs without any stiffness (rattlers), regularized out.
    """

    def __init__(self, rows, cols, vals, n_dof):
        self.n_dof = n_dof
        self.diag_max = float(np.max(np.abs(vals))) if vals.size else 1.0
        kd = int(_band_width(rows, cols)) if rows.shape[0] else 0
        self.kind = "banded" if kd <= BANDED_MAX_KD else "sparse"
        if self.kind == "banded":
            ab, self.n_zero_modes = _to_lower_band(rows, cols, vals, n_dof, kd)
            self._ab = ab
            c, info = lapack.dpbtrf(ab, lower=1)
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
                lu = scipy.sparse.linalg.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                              options=dict(SymmetricMode=True))
                piv = lu.U.diagonal()
                self.n_negative = int(np.sum(piv < 0.0))
                self.positive_definite = bool(self.n_negative == 0 and np.all(piv > 0.0))
                self._lu = lu
            except RuntimeError:  # exactly singular
                self._lu = None
                self.positive_definite = False
                self.n_negative = -1

    def solve(self, b):
        if self.kind == "banded":
            if not self.positive_definite:
                raise RuntimeError("solve: the Hessian is not positive definite")
            x, info = lapack.dpbtrs(self._c, b.reshape(-1, 1), lower=1)
            return x.ravel()
        if self._lu is None:
            raise RuntimeError("solve: the Hessian is singular")
        return self._lu.solve(b)

    def matrix(self):
        """The (regularized) Hessian as a scipy sparse matrix."""
        if self.kind == "banded":
            kd = self._ab.shape[0] - 1
            n = self.n_dof
            diags = [self._ab[d, : n - d] for d in range(kd + 1)]
            low = scipy.sparse.diags(diags, [-d for d in range(kd + 1)], shape=(n, n), format="csr")
            return (low + scipy.sparse.triu(low.T, k=1)).tocsr()
        return self._a.tocsr()


def factorize(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw) -> Factor:
    """Assemble the Hessian at ``pos_n2`` and factorize it (see :class:`Factor`)."""
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    return Factor(rows, cols, vals, 2 * pos_n2.shape[0])


def factorize_shifted(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, max_tries=12,
                      sigma_start=None):
    """Factorize H + sigma I with the smallest sigma in {0, s0, 4 s0, 16 s0, ...} that is
    positive definite (s0 = 1e-6 of the largest entry, or ``sigma_start``, e.g. a quarter of the
    shift that worked at the previous iteration). Returns (Factor, sigma); the
    Factor is None when even the largest shift failed. sigma = 0 means H itself is positive
    definite (the Levenberg shift of a trust-region Newton step)."""
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    n_dof = 2 * pos_n2.shape[0]
    fac = Factor(rows, cols, vals, n_dof)
    if fac.positive_definite:
        return fac, 0.0
    dmax = float(np.max(np.abs(vals))) if vals.size else 1.0
    sigma = 1e-6 * dmax if not sigma_start else max(sigma_start, 1e-12 * dmax)
    diag = np.arange(n_dof, dtype=np.int64)
    for _ in range(max_tries):
        fac = Factor(np.concatenate([rows, diag]), np.concatenate([cols, diag]),
                     np.concatenate([vals, np.full(n_dof, sigma)]), n_dof)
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
