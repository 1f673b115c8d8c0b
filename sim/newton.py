"""Newton's method on the exact sparse Hessian, and what the Hessian certifies.

The Hessian comes from :func:`sim.forcefield.hessian_triplets` (the one force-field sum). It is
factorized symmetrically:

* banded Cholesky (:func:`band_cholesky`, jitted here: for these small bands it beats LAPACK's
  dpbtrf, which pays a BLAS call per small block) when the degrees of freedom have a narrow band,
  as the row-by-row particle order gives for these packings (half bandwidth about 2 m + 1 dofs
  for an m-wide box), up to BANDED_MAX_KD;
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
import scipy.sparse
from numba import njit

from .descent import _fmax
from .forcefield import energy_forces, hessian_triplets
from .neighbours import cell_list_pairs, needs_rebuild

#: use the banded Cholesky when the half bandwidth is at most this many degrees of freedom (m <= 37).
#: Measured (one factorization + one solve, 2 % strain): kd = 49: 0.34 + 0.04 ms against CHOLMOD's
#: 0.53 + 0.05; kd = 69: 1.06 + 0.10 against 1.27 + 0.10; kd = 77: 1.58 + 0.15 against
#: 1.67 + 0.13; kd = 89: 2.58 + 0.25 against 2.54 + 0.20 (a factorization is followed by a few
#: solves, so the two are even near kd = 77)
BANDED_MAX_KD = 76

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
def _band_factor(rows, cols, vals, dof_map, max_kd, shift):
    """The banded path of :class:`Factor` in one call: half bandwidth kd; if kd <= ``max_kd``,
    band storage (plus ``shift`` I) and Cholesky. Returns (L in band storage, kd, n_zero_dofs,
    info, diag_max): info as :func:`band_cholesky` (-1: kd > max_kd, nothing done), diag_max the
    largest |entry|."""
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

    ``kind``: "banded" (:func:`band_cholesky`, half bandwidth ``kd`` <= BANDED_MAX_KD), "cholmod"
    (supernodal sparse Cholesky) or, with ``inertia=True``, "ldl" (QDLDL's LDL^T, whose pivots
    count the negative eigenvalues).
    ``positive_definite``: the certificate (all pivots > 0). ``n_negative``: number of negative
    eigenvalues when known ("ldl"; 0 for any positive-definite factor), else -1 (a Cholesky that
    failed says only that there is at least one).
    ``solve(b)`` solves (H + shift I) x = b (only when positive definite, or on the "ldl" path).
    ``n_zero_modes``: dofs without any stiffness (rattlers), regularized out.
    ``matvec(v)``: (H + shift I) v, without assembling the matrix on the banded path.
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
        self._csr = None  # matrix(), cached by matvec on the sparse paths
        if dof_map is None:
            dof_map = np.arange(n_dof, dtype=np.int64)
        max_kd = -1 if inertia else BANDED_MAX_KD
        c, self.kd, n_zero, info, self.diag_max = _band_factor(rows, cols, vals, dof_map, max_kd,
                                                               self.shift)
        if info >= 0:
            self.kind = "banded"
            self._map, self._c, self.n_zero_modes = dof_map, c, n_zero
            self.positive_definite = info == 0
            self.n_negative = 0 if info == 0 else -1
            return
        self.kind = "ldl" if inertia else "cholmod"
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
            return band_solve(self._c, self._map, np.ascontiguousarray(b, dtype=np.float64))
        if self.kind == "cholmod":
            if not self.positive_definite:
                raise RuntimeError("solve: the Hessian is not positive definite")
            x = cvxopt.matrix(np.array(b, dtype=np.float64))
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
            return _triplet_matvec(rows, cols, vals, self.shift, np.ascontiguousarray(v, float))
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
def _triplet_matvec(rows, cols, vals, shift, v):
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


@njit(cache=True)
def anderson_step(x_hist, g_hist, n_hist, pos_n2, g):
    """Anderson acceleration of the chord iteration x <- x + g(x), g = C^-1 f(x) with a fixed
    factor C (type II, depth m = x_hist.shape[0] - 1, 1 or 2).

    ``x_hist``, ``g_hist`` (m + 1, 2N): the last iterates and their g, oldest first, ``n_hist``
    of them valid; the current (pos_n2, g) is appended (the oldest dropped when full). With k >= 1
    earlier ones, the step is d = g - (dX + dG) gamma, gamma minimizing |g - dG gamma| over the
    k <= m last differences (normal equations, solved directly for k <= 2); for the linearized
    problem that is GMRES on C^-1 H, so the iterates converge faster than the chord's linear rate.
    Falls back to d = g when the differences are (near) dependent. Returns (d, n_hist)."""
    m1, n = x_hist.shape
    if not 2 <= m1 <= 3:
        raise ValueError("anderson_step: depth (x_hist.shape[0] - 1) must be 1 or 2")
    if n_hist == m1:
        for q in range(m1 - 1):
            x_hist[q, :] = x_hist[q + 1, :]
            g_hist[q, :] = g_hist[q + 1, :]
        n_hist -= 1
    xr = pos_n2.ravel()
    for i in range(n):
        x_hist[n_hist, i] = xr[i]
        g_hist[n_hist, i] = g[i]
    n_hist += 1
    k = n_hist - 1  # differences available, at most the depth
    d = g.copy()
    if k == 0:
        return d, n_hist
    a = np.zeros((2, 2))
    b = np.zeros(2)
    last = n_hist - 1
    for p in range(k):
        for q in range(p, k):
            s = 0.0
            for i in range(n):
                s += ((g_hist[last - p, i] - g_hist[last - p - 1, i])
                      * (g_hist[last - q, i] - g_hist[last - q - 1, i]))
            a[p, q] = s
            a[q, p] = s
        s = 0.0
        for i in range(n):
            s += (g_hist[last - p, i] - g_hist[last - p - 1, i]) * g[i]
        b[p] = s
    if k == 1:
        if not a[0, 0] > 0.0:
            return d, n_hist
        gam0, gam1 = b[0] / a[0, 0], 0.0
    else:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1]
        if not det > 1e-12 * a[0, 0] * a[1, 1]:  # (near) dependent differences: depth 1
            if not a[0, 0] > 0.0:
                return d, n_hist
            gam0, gam1 = b[0] / a[0, 0], 0.0
        else:
            gam0 = (a[1, 1] * b[0] - a[0, 1] * b[1]) / det
            gam1 = (a[0, 0] * b[1] - a[0, 1] * b[0]) / det
    for i in range(n):
        c = gam0 * ((x_hist[last, i] - x_hist[last - 1, i])
                    + (g_hist[last, i] - g_hist[last - 1, i]))
        if k == 2:
            c += gam1 * ((x_hist[last - 1, i] - x_hist[last - 2, i])
                         + (g_hist[last - 1, i] - g_hist[last - 2, i]))
        d[i] -= c
    return d, n_hist


@njit(cache=True)
def step_stats(d, f_n2):
    """(largest particle displacement of the step ``d`` (2N,), slope f . d): what the line
    search needs."""
    slope = 0.0
    for a in range(f_n2.shape[0]):
        slope += f_n2[a, 0] * d[2 * a]
        slope += f_n2[a, 1] * d[2 * a + 1]
    return _max_disp(d), slope


@njit(cache=True)
def trial_point(pos_n2, d, t, i_p, j_p, pos_ref, skin, W, H, R, alpha, c_pp, c_pw, trial, f_t):
    """The line search's trial point pos + t d (written into ``trial``), its pair list (rebuilt
    when a particle moved more than skin / 2 from ``pos_ref``), energy and forces (into
    ``f_t``). Returns (energy, max force, rebuilt, i_p, j_p)."""
    n = pos_n2.shape[0]
    for a in range(n):
        trial[a, 0] = pos_n2[a, 0] + t * d[2 * a]
        trial[a, 1] = pos_n2[a, 1] + t * d[2 * a + 1]
    rebuilt = needs_rebuild(trial, pos_ref, skin)
    if rebuilt:
        i_p, j_p = cell_list_pairs(trial, W, H, 2.0 * R + skin)
    e = energy_forces(trial, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f_t)
    return e, _fmax(f_t), rebuilt, i_p, j_p


@njit(cache=True)
def _max_disp(d):
    m = 0.0
    for i in range(d.shape[0] // 2):
        a = d[2 * i] * d[2 * i] + d[2 * i + 1] * d[2 * i + 1]
        if a > m:
            m = a
    return math.sqrt(m)
