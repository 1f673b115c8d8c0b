"""Newton's method on the exact sparse Hessian, and what the Hessian certifies.

The Hessian comes from :func:`sim.forcefield.hessian_triplets` (the one force-field sum). It is
factorized symmetrically:

* banded Cholesky (LAPACK dpbtrf) when the degrees of freedom have a narrow band, as the
  row-by-row particle order gives for these packings (half bandwidth about 2 m + 1 dofs for an
  m-wide box), up to BANDED_MAX_KD;
* otherwise a supernodal sparse Cholesky (CHOLMOD, as bundled by the `cvxopt` wheels) under an
  approximate-minimum-degree ordering of the pattern of the pair list (contacts and near
  contacts, within 2R + skin). The ordering and the symbolic analysis are kept while the pair list
  stays the same, which is many Newton iterations: 0.28-0.40 s per factorization at 2e5 dofs,
  against 2.2 s for QDLDL's LDL^T and 8.6 s for SuperLU. The ordering follows the pair list, so
  the same Hessian on another pair list agrees to round-off, not bit for bit: whoever rebuilds a
  factor (a resumed sweep) uses the pair list it was made with;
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
import weakref

import cvxopt
import cvxopt.amd
import cvxopt.cholmod
import numpy as np
import qdldl
import scipy.linalg.lapack as lapack
import scipy.sparse
from numba import njit

from .descent import _fmax  # noqa: F401  (re-exported for sim.minimize)
from .forcefield import hessian_triplets

#: use the banded Cholesky when the half bandwidth is at most this many degrees of freedom (m <= 44;
#: measured: at kd = 91 both cost 2.7-2.9 ms, at kd = 201 banded 44 ms against CHOLMOD 20 ms)
BANDED_MAX_KD = 90

cvxopt.cholmod.options["supernodal"] = 2  # always supernodal: BLAS-3 blocks
cvxopt.cholmod.options["postorder"] = True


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
    """Lower band storage ab[i - j, j] = A[i, j] (j <= i <= j + kd) of the matrix renumbered by
    ``dof_map`` (old dof -> new dof) plus ``shift`` I, duplicates summed in order (the shift last);
    zero diagonals (dofs with no stiffness) set to 1. Returns (ab, n_zero_dofs)."""
    n_dof = dof_map.shape[0]
    abt = np.zeros((n_dof, kd + 1))  # returned transposed: Fortran order, as LAPACK wants it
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


@njit(cache=True)
def _lower_pattern(i_p, j_p, n_particles):
    """The lower triangle of the Hessian's pattern for the pair list (i_p, j_p): a 2 x 2 block per
    particle and per listed pair, in compressed-column form with sorted row indices. The pair list
    (contacts and near contacts, within 2R + skin) changes far less often than the contacts, so
    the pattern, and the ordering and symbolic analysis of it, outlive many Newton iterations.
    Returns (indptr (2N + 1,), indices (nnz,))."""
    n_dof = 2 * n_particles
    nb = np.zeros(n_particles + 1, dtype=np.int64)  # neighbours of larger index, per particle
    for p in range(i_p.shape[0]):
        if i_p[p] != j_p[p]:
            nb[min(i_p[p], j_p[p]) + 1] += 1
    for a in range(n_particles):
        nb[a + 1] += nb[a]
    lst = np.empty(nb[n_particles], dtype=np.int64)
    fill = nb[:-1].copy()
    for p in range(i_p.shape[0]):
        lo, hi = min(i_p[p], j_p[p]), max(i_p[p], j_p[p])
        if lo == hi:
            continue
        lst[fill[lo]] = hi
        fill[lo] += 1
    indptr = np.zeros(n_dof + 1, dtype=np.int64)
    indices = np.empty(4 * nb[n_particles] + 3 * n_particles, dtype=np.int64)
    nnz = 0
    for a in range(n_particles):
        others = np.unique(lst[nb[a]:nb[a + 1]])  # sorted, a pair listed twice counted once
        for comp in range(2):  # column 2a + comp
            if comp == 0:
                indices[nnz] = 2 * a
                nnz += 1
            indices[nnz] = 2 * a + 1
            nnz += 1
            for q in range(others.shape[0]):
                indices[nnz] = 2 * others[q]
                indices[nnz + 1] = 2 * others[q] + 1
                nnz += 2
            indptr[2 * a + comp + 1] = nnz
    return indptr, indices[:nnz].copy()


@njit(cache=True)
def _slots(indptr, indices, rows, cols):
    """Where each triplet (rows[t], cols[t]) sits in the lower pattern (binary search in its
    column), -1 for the upper triangle. Every lower triplet must be in the pattern."""
    slot = np.full(rows.shape[0], -1, dtype=np.int64)
    for t in range(rows.shape[0]):
        i, j = rows[t], cols[t]
        if i < j:
            continue
        lo, hi = indptr[j], indptr[j + 1] - 1
        while lo < hi:
            mid = (lo + hi) // 2
            if indices[mid] < i:
                lo = mid + 1
            else:
                hi = mid
        if indices[lo] != i:
            raise ValueError("a Hessian entry outside the pattern of the pair list")
        slot[t] = lo
    return slot


@njit(cache=True)
def _scatter(slot, vals, indptr, shift):
    """Values of the lower pattern: triplets summed in order, then ``shift`` on the diagonal (the
    first entry of each column); a zero diagonal (a dof with no stiffness) set to 1.
    Returns (data, n_zero_dofs)."""
    data = np.zeros(indptr[-1])
    for t in range(slot.shape[0]):
        if slot[t] >= 0:
            data[slot[t]] += vals[t]
    n_zero = 0
    for j in range(indptr.shape[0] - 1):
        d = indptr[j]
        if shift != 0.0:
            data[d] += shift
        if data[d] == 0.0:
            data[d] = 1.0
            n_zero += 1
    return data, n_zero


class _Pattern:
    """The lower sparsity pattern of one pair list, its AMD ordering and a small pool of CHOLMOD
    symbolic analyses of it (supernodes for that ordering), reused while the pair list stays the
    same. CHOLMOD writes the numeric factor into its symbolic object, so each live
    Factor owns one; a pool slot is free again once its Factor is gone (weak references)."""

    POOL = 5

    def __init__(self, i_p, j_p, n_particles):
        self.i_p, self.j_p, self.n_dof = i_p, j_p, 2 * n_particles
        self.indptr, self.indices = _lower_pattern(i_p, j_p, n_particles)
        n_dof = self.n_dof
        col = np.repeat(np.arange(n_dof, dtype=np.int64), np.diff(self.indptr))
        self.I = cvxopt.matrix(self.indices)
        self.J = cvxopt.matrix(col)
        self.perm = None
        self._A = None
        self.pool = []  # [symbolic, weakref to its owner or None]

    def matches(self, i_p, j_p, n_particles):
        return (2 * n_particles == self.n_dof and i_p.shape == self.i_p.shape
                and np.array_equal(i_p, self.i_p) and np.array_equal(j_p, self.j_p))

    def spmatrix(self, data):
        """The cvxopt matrix with values ``data`` (in this pattern's order): one per pattern,
        its values replaced (CHOLMOD reads them only while it factorizes)."""
        if self._A is None:
            self._A = cvxopt.spmatrix(cvxopt.matrix(data), self.I, self.J,
                                      (self.n_dof, self.n_dof))
        else:
            self._A.V = cvxopt.matrix(data)
        return self._A

    def symbolic_for(self, a, owner):
        """A symbolic analysis of ``a`` (this pattern) that no live Factor uses, now owned by
        ``owner``."""
        if self.perm is None:
            self.perm = cvxopt.amd.order(a)
        for entry in self.pool:
            if entry[1] is None or entry[1]() is None:
                entry[1] = weakref.ref(owner)
                return entry[0]
        sym = cvxopt.cholmod.symbolic(a, p=self.perm, uplo="L")
        if len(self.pool) < self.POOL:
            self.pool.append([sym, weakref.ref(owner)])
        return sym


#: the last sparsity pattern seen: what consecutive Newton iterations share
_LAST_PATTERN: list = []


def _pattern(i_p, j_p, n_particles) -> _Pattern:
    if _LAST_PATTERN and _LAST_PATTERN[0].matches(i_p, j_p, n_particles):
        return _LAST_PATTERN[0]
    pat = _Pattern(i_p.copy(), j_p.copy(), n_particles)
    _LAST_PATTERN[:] = [pat]
    return pat


class Factor:
    """A symmetric factorization of the Hessian (plus ``shift`` I) at one configuration.

    ``kind``: "banded" (LAPACK dpbtrf, half bandwidth ``kd`` <= BANDED_MAX_KD), "cholmod"
    (supernodal sparse Cholesky) or, with ``inertia=True``, "ldl" (QDLDL's LDL^T, whose pivots
    count the negative eigenvalues).
    ``positive_definite``: the certificate (all pivots > 0). ``n_negative``: number of negative
    eigenvalues when known ("ldl"; 0 for any positive-definite factor), else -1 (a Cholesky that
    failed says only that there is at least one).
    ``solve(b)`` solves (H + shift I) x = b (only when positive definite, or on the "ldl" path).
    ``n_zero_modes``: dofs without any stiffness (rattlers), regularized out.
    ``dof_map`` (2N,): the renumbering of the degrees of freedom used by the banded path (e.g.
    :func:`band_order`; None: as given). Inputs and outputs are always in the original order.
    ``pairs``: the pair list (i_p, j_p) the triplets come from; the sparse paths then factorize on
    its pattern (explicit zeros for listed pairs out of contact), so that consecutive
    factorizations share one ordering and symbolic analysis. Without it, the triplets' own
    pattern is used.
    """

    def __init__(self, rows, cols, vals, n_dof, dof_map=None, shift=0.0, inertia=False,
                 pairs=None):
        self.n_dof = n_dof
        self.shift = float(shift)
        self._triplets = (rows, cols, vals)
        self.diag_max = float(np.max(np.abs(vals))) if vals.size else 1.0
        if dof_map is None:
            dof_map = np.arange(n_dof, dtype=np.int64)
        kd = int(_band_width(rows, cols, dof_map)) if rows.shape[0] else 0
        self.kd = kd
        self.kind = "ldl" if inertia else ("banded" if kd <= BANDED_MAX_KD else "cholmod")
        if self.kind == "banded":
            self._map = dof_map
            ab, self.n_zero_modes = _to_lower_band(rows, cols, vals, dof_map, kd, self.shift)
            c, info = lapack.dpbtrf(ab, lower=1, overwrite_ab=1)
            self._c = c
            self.positive_definite = info == 0
            self.n_negative = 0 if info == 0 else -1
            return
        if pairs is None:  # the pattern of the triplets themselves: each entry its own pair
            pairs = (rows // 2, cols // 2)
        pat = _pattern(pairs[0], pairs[1], n_dof // 2)
        data, self.n_zero_modes = _scatter(_slots(pat.indptr, pat.indices, rows, cols), vals,
                                           pat.indptr, self.shift)
        self._lower = (data, pat.indices, pat.indptr)
        if self.kind == "cholmod":
            a = pat.spmatrix(data)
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
            bp = np.empty(self.n_dof)
            bp[self._map] = b
            x, info = lapack.dpbtrs(self._c, bp, lower=1, overwrite_b=1)
            return x[self._map]
        if self.kind == "cholmod":
            if not self.positive_definite:
                raise RuntimeError("solve: the Hessian is not positive definite")
            x = cvxopt.matrix(np.array(b, dtype=np.float64))
            cvxopt.cholmod.solve(self._F, x)
            return np.array(x).ravel()
        if self._lu is None:
            raise RuntimeError("solve: the Hessian is singular")
        return self._lu.solve(b)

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


def factorize(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, inertia=False,
              shift=0.0) -> Factor:
    """Assemble the Hessian at ``pos_n2`` and factorize it, plus ``shift`` I (see
    :class:`Factor`; ``inertia``: count its negative eigenvalues, by the slower LDL^T)."""
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    return Factor(rows, cols, vals, 2 * pos_n2.shape[0], band_order(pos_n2, R), inertia=inertia,
                  pairs=(i_p, j_p), shift=shift)


def factorize_shifted(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, max_tries=12,
                      sigma_start=None, skip_unshifted=False):
    """Factorize H + sigma I with a small sigma >= 0 that makes it positive definite (the
    Levenberg shift of a trust-region Newton step). Returns (Factor, sigma); Factor None when even
    the largest shift failed; sigma = 0 means H itself is positive definite.

    Shifts tried: 0 (unless ``skip_unshifted``, e.g. a factorization at these positions just
    failed), then ``sigma_start`` (e.g. a quarter of the shift that worked at the previous Newton
    iteration: Levenberg-Marquardt memory, so a run of indefinite iterates costs about one
    factorization each) or, without one, s0 = 1e-6 of the largest Hessian entry, growing fourfold.
    A ``sigma_start`` below s0 / 4 counts as none: the unshifted H is tried first."""
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    n_dof = 2 * pos_n2.shape[0]
    dmax = float(np.max(np.abs(vals))) if vals.size else 1.0
    dof_map = band_order(pos_n2, R)
    s0 = 1e-6 * dmax
    remembered = sigma_start is not None and sigma_start >= 0.25 * s0
    if not (skip_unshifted or remembered):
        fac = Factor(rows, cols, vals, n_dof, dof_map, pairs=(i_p, j_p))
        if fac.positive_definite:
            return fac, 0.0
    sigma = sigma_start if remembered else s0
    for _ in range(max_tries):
        fac = Factor(rows, cols, vals, n_dof, dof_map, shift=sigma, pairs=(i_p, j_p))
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
