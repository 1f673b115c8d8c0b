"""The symmetric factorizations of the exact sparse Hessian, and what they certify.

The Hessian comes from :func:`sim.forcefield.hessian_triplets` (the one force-field sum), assembled
once per configuration (:func:`hessian`) and factorized, with any shift, as a :class:`Factor`:

* banded Cholesky (:mod:`sim.linalg.band`) when the degrees of freedom have a narrow band, as the
  row-by-row particle order gives for these packings (half bandwidth about 2 m + 1 dofs for an
  m-wide box), up to BANDED_MAX_KD;
* otherwise a supernodal sparse Cholesky (CHOLMOD, as bundled by the `cvxopt` wheels) under an
  approximate-minimum-degree ordering of the pattern of the pair list (contacts and near
  contacts, within 2R + skin). The ordering and the symbolic analysis are kept, in a
  :class:`PatternCache` the caller holds, while every contact lies in the pattern, which is many
  Newton iterations and pair-list rebuilds: 0.28-0.50 s per factorization at 2e5 dofs (a new
  pattern adds its ordering and analysis, as much again), against 2.2 s for QDLDL's LDL^T and
  8.6 s for SuperLU. The ordering follows the pattern, so the same Hessian on another pattern
  agrees to round-off, not bit for bit: whoever rebuilds a factor (a resumed sweep) uses the
  pattern it was made with (``Factor.pattern_pairs``);
* on request (``inertia=True``) a sparse LDL^T without pivoting under an AMD ordering (QDLDL, the
  `qdldl` package of OSQP), whose pivots give the inertia (the number of negative eigenvalues) by
  Sylvester's law.

Either way the factorization tells whether the Hessian is positive definite: that is the
certificate that a zero-force state is a minimum and not a saddle. Degrees of freedom with no
stiffness at all (a particle without any contact: a rattler, which feels no force) are taken out by
putting 1 on their diagonal; they are counted and reported as zero modes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cvxopt
import cvxopt.amd
import cvxopt.cholmod
import numpy as np
import qdldl
import scipy.sparse
from numba import njit

from .band import band_factor, band_order, band_solve
from ..forcefield import hessian_triplets
from .sparsity import PatternCache, _cholmod_options, _scatter

#: use the banded Cholesky when the half bandwidth is at most this many degrees of freedom (m <= 37).
#: Measured (one factorization + one solve, 2 % strain): kd = 49: 0.34 + 0.04 ms against CHOLMOD's
#: 0.53 + 0.05; kd = 69: 1.06 + 0.10 against 1.27 + 0.10; kd = 77: 1.58 + 0.15 against
#: 1.67 + 0.13; kd = 89: 2.58 + 0.25 against 2.54 + 0.20 (a factorization is followed by a few
#: solves, so the two are even near kd = 77)
BANDED_MAX_KD = 76


class Factor:
    """A symmetric factorization of the Hessian (plus ``shift`` I) at one configuration.

    ``kind``: "banded" (:func:`sim.linalg.band.band_cholesky`, half bandwidth ``kd`` <= BANDED_MAX_KD),
    "cholmod" (supernodal sparse Cholesky) or, with ``inertia=True``, "ldl" (QDLDL's LDL^T, whose pivots
    count the negative eigenvalues).
    ``positive_definite``: the certificate (all pivots > 0). ``n_negative``: number of negative
    eigenvalues when known ("ldl"; 0 for any positive-definite factor), else -1 (a Cholesky that
    failed says only that there is at least one).
    ``solve(b)`` solves (H + shift I) x = b (only when positive definite, or on the "ldl" path).
    ``n_zero_modes``: dofs without any stiffness (rattlers), regularized out.
    ``matvec(v)``: (H + shift I) v, without assembling the matrix on the banded path.
    ``dof_map`` (2N,): the renumbering of the degrees of freedom used by the banded path (e.g.
    :func:`sim.linalg.band.band_order`; None: as given). Inputs and outputs are always in the original
    order.
    ``pairs``: the pair list (i_p, j_p) the triplets come from; the sparse paths factorize on the
    pattern ``patterns`` (a :class:`PatternCache`; None: a fresh one) holds when every contact lies
    in it, else on the pattern of ``pairs`` (explicit zeros for listed pairs out of contact), so
    that consecutive factorizations share one ordering and symbolic analysis. Without ``pairs``,
    the triplets' own pattern is used. ``pattern_pairs``: the pair list of the pattern used (None
    on the banded path): with it a :class:`PatternCache` seeded, the same factor is rebuilt bit for
    bit.
    """

    def __init__(self, rows, cols, vals, n_dof, dof_map=None, shift=0.0, inertia=False,
                 pairs=None, patterns: PatternCache | None = None):
        self.n_dof = n_dof
        self.shift = float(shift)
        self._triplets = (rows, cols, vals)
        self._csr = None  # matrix(), cached by matvec on the sparse paths
        if dof_map is None:
            dof_map = np.arange(n_dof, dtype=np.int64)
        max_kd = -1 if inertia else BANDED_MAX_KD
        c, self.kd, n_zero, info, self.diag_max = band_factor(rows, cols, vals, dof_map, max_kd,
                                                              self.shift)
        self.pattern_pairs = None
        if info >= 0:
            self.kind = "banded"
            self._map, self._c, self.n_zero_modes = dof_map, c, n_zero
            self.positive_definite = info == 0
            self.n_negative = 0 if info == 0 else -1
            return
        self.kind = "ldl" if inertia else "cholmod"
        if pairs is None:  # the pattern of the triplets themselves: each entry its own pair
            pairs = (rows // 2, cols // 2)
        if patterns is None:
            patterns = PatternCache()
        pat, slots = patterns.pattern_for(pairs, rows, cols, n_dof // 2)
        self.pattern_pairs = (pat.i_p, pat.j_p)
        data, self.n_zero_modes = _scatter(slots, vals, pat.indptr, self.shift)
        self._lower = (data, pat.indices, pat.indptr)
        if self.kind == "cholmod":
            a = pat.spmatrix(data)
            with _cholmod_options():
                self._F = pat.symbolic_for(a, self)
                try:
                    cvxopt.cholmod.numeric(a, self._F)
                    self.positive_definite = True
                    self.n_negative = 0
                except ArithmeticError:  # a non-positive pivot: not positive definite
                    self.positive_definite = False
                    self.n_negative = -1
            return
        upper = scipy.sparse.csc_matrix((data, pat.indices, pat.indptr),
                                        shape=(n_dof, n_dof)).T.tocsc()
        try:
            lu = qdldl.Solver(upper)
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
            return band_solve(self._c, self._map, np.ascontiguousarray(b, dtype=np.float64))
        if self.kind == "cholmod":
            if not self.positive_definite:
                raise RuntimeError("solve: the Hessian is not positive definite")
            x = cvxopt.matrix(np.array(b, dtype=np.float64))
            with _cholmod_options():
                cvxopt.cholmod.solve(self._F, x)
            return np.array(x).ravel()
        if self._lu is None:
            raise RuntimeError("solve: the Hessian is singular")
        return self._lu.solve(b)

    def matvec(self, v):
        """(H + shift I) v, regularized as :meth:`matrix` (1 on zero diagonals); banded: straight
        from the triplets (no matrix assembled), else with the cached :meth:`matrix`."""
        if self.kind == "banded":
            rows, cols, vals = self._triplets
            return triplet_matvec(rows, cols, vals, self.shift, np.ascontiguousarray(v, float))
        if self._csr is None:
            self._csr = self.matrix()
        return self._csr @ v

    def matrix(self):
        """H + shift I (regularized: 1 on zero diagonals) as a scipy sparse CSR matrix, in the
        original dof order."""
        if self.kind != "banded":
            data, indices, indptr = self._lower
            low = scipy.sparse.csc_matrix((data, indices, indptr), shape=(self.n_dof, self.n_dof))
            return (low + scipy.sparse.triu(low.T, k=1)).tocsr()
        rows, cols, vals = self._triplets
        a = scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(self.n_dof, self.n_dof)).tocsr()
        if self.shift != 0.0:
            a = a + self.shift * scipy.sparse.identity(self.n_dof, format="csr")
        d = a.diagonal()
        if np.any(d == 0.0):
            a = a + scipy.sparse.diags((d == 0.0).astype(float), format="csr")
        return a


@dataclass(frozen=True, eq=False)
class Hessian:
    """The Hessian at one configuration as triplets (rows, cols, vals: duplicates summed), with
    what its factorizations need: n_dof = 2N, the banded path's dof order (:func:`band_order`) and
    the pair list (i_p, j_p) whose pattern the sparse paths use. Assembled once, factorized with
    as many shifts as a check needs."""

    rows: np.ndarray
    cols: np.ndarray
    vals: np.ndarray
    n_dof: int
    dof_map: np.ndarray
    pairs: tuple

    def factor(self, shift=0.0, inertia=False, patterns: PatternCache | None = None) -> Factor:
        """H + ``shift`` I factorized (see :class:`Factor`; ``inertia``: count its negative
        eigenvalues, by the slower LDL^T)."""
        return Factor(self.rows, self.cols, self.vals, self.n_dof, self.dof_map, inertia=inertia,
                      pairs=self.pairs, shift=shift, patterns=patterns)

    def factor_shifted(self, max_tries=12, sigma_start=None, skip_unshifted=False,
                       patterns: PatternCache | None = None):
        """H + sigma I factorized with a small sigma >= 0 that makes it positive definite (the
        Levenberg shift of a trust-region Newton step). Returns (Factor, sigma); Factor None when
        even the largest shift failed; sigma = 0 means H itself is positive definite.

        Shifts tried: 0 (unless ``skip_unshifted``, e.g. a factorization of this H just failed),
        then ``sigma_start`` (e.g. a quarter of the shift that worked at the previous Newton
        iteration: Levenberg-Marquardt memory, so a run of indefinite iterates costs about one
        factorization each) or, without one, s0 = 1e-6 of the largest Hessian entry, growing
        fourfold. A ``sigma_start`` below s0 / 4 counts as none: the unshifted H is tried first."""
        dmax = float(np.max(np.abs(self.vals))) if self.vals.size else 1.0
        s0 = 1e-6 * dmax
        remembered = sigma_start is not None and sigma_start >= 0.25 * s0
        if not (skip_unshifted or remembered):
            fac = self.factor(patterns=patterns)
            if fac.positive_definite:
                return fac, 0.0
        sigma = sigma_start if remembered else s0
        for _ in range(max_tries):
            fac = self.factor(shift=sigma, patterns=patterns)
            if fac.positive_definite:
                return fac, sigma
            sigma *= 4.0
        return None, sigma


def hessian(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw) -> Hessian:
    """The Hessian at ``pos_n2`` (N, 2) on the pair list (i_p, j_p), assembled once."""
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    return Hessian(rows, cols, vals, 2 * pos_n2.shape[0], band_order(pos_n2, R), (i_p, j_p))


def factorize(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, inertia=False, shift=0.0,
              patterns: PatternCache | None = None) -> Factor:
    """Assemble the Hessian at ``pos_n2`` and factorize it, plus ``shift`` I
    (:meth:`Hessian.factor`)."""
    return hessian(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw).factor(shift, inertia, patterns)


def factorize_shifted(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, max_tries=12,
                      sigma_start=None, skip_unshifted=False,
                      patterns: PatternCache | None = None):
    """Assemble the Hessian at ``pos_n2`` and factorize it with the smallest Levenberg shift
    that makes it positive definite (:meth:`Hessian.factor_shifted`): (Factor or None, sigma)."""
    return hessian(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw).factor_shifted(
        max_tries, sigma_start, skip_unshifted, patterns)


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
    lam_old = math.inf
    lam = lam_old
    for _ in range(n_iter):
        w = factor.solve(v)
        v = w / np.linalg.norm(w)
        lam = float(v @ factor.matvec(v)) - shift
        if abs(lam - lam_old) <= rtol * max(abs(lam), 1e-300):
            break
        lam_old = lam
    return lam, v


@njit(cache=True)
def triplet_matvec(rows, cols, vals, shift, v):
    """(A + shift I) v for A the sum of the triplets, with 1 on any zero diagonal of A + shift I
    (as :meth:`Factor.matrix`)."""
    n = v.shape[0]
    y = np.zeros(n)
    diag = np.zeros(n)
    for t in range(rows.shape[0]):
        y[rows[t]] += vals[t] * v[cols[t]]
        if rows[t] == cols[t]:
            diag[rows[t]] += vals[t]
    for i in range(n):
        y[i] += shift * v[i]
        if diag[i] + shift == 0.0:
            y[i] += v[i]
    return y


#: An eigenvalue above -ZERO_MODE_RTOL x (largest Hessian diagonal entry) is a zero mode (a floppy,
#: unjammed region: round-off gives it either sign), not an unstable direction.
ZERO_MODE_RTOL = 1e-10


def zero_mode_floor(diag_max, force_tol, R):
    """The most negative eigenvalue still counted as a zero mode: -max(ZERO_MODE_RTOL diag_max,
    force_tol / R). The second term is the resolution of a state relaxed to a max force
    force_tol: each contact force f adds a transverse stiffness -f / r (r ~ 2R) to the Hessian, and
    in a floppy (unjammed) region the forces left are of the order of the tolerance, so curvatures
    above -force_tol / R cannot be told from zero there (an unjammed packing at E ~ 0 shows
    eigenvalues of -1e-10 at tolerance 1e-9). The saddles this packing really meets have
    eigenvalues of -1e-5 and below."""
    return -max(ZERO_MODE_RTOL * diag_max, force_tol / R)
