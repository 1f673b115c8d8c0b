"""The sparsity patterns of the Hessian and their reuse: the lower-triangle pattern of a pair list
(contacts and near contacts, within 2R + skin), the slots of each Hessian triplet in it, its AMD
ordering and CHOLMOD's symbolic analysis, kept in a :class:`PatternCache` while every contact lies
in the pattern (many Newton iterations and pair-list rebuilds; :mod:`sim.linalg.factor` factorizes on
them).
"""
from __future__ import annotations

import contextlib
import weakref

import cvxopt
import cvxopt.amd
import cvxopt.cholmod
import numpy as np
from numba import njit


#: CHOLMOD's analysis: always supernodal (BLAS-3 blocks), elimination tree postordered
_CHOLMOD_OPTIONS = {"supernodal": 2, "postorder": True}


@contextlib.contextmanager
def _cholmod_options():
    """CHOLMOD's options for the calls inside, restored after: cvxopt keeps them in one
    module-wide dict, which is not this suite's to change for others."""
    opts = cvxopt.cholmod.options
    saved = {k: opts[k] for k in _CHOLMOD_OPTIONS if k in opts}
    opts.update(_CHOLMOD_OPTIONS)
    try:
        yield
    finally:
        for k in _CHOLMOD_OPTIONS:
            if k in saved:
                opts[k] = saved[k]
            else:
                del opts[k]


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
    column), -1 for the upper triangle. Returns (slots, every lower triplet is in the pattern);
    a triplet outside it gets slot -2."""
    slot = np.full(rows.shape[0], -1, dtype=np.int64)
    inside = True
    for t in range(rows.shape[0]):
        i, j = rows[t], cols[t]
        if i < j:
            continue
        lo, hi = indptr[j], indptr[j + 1] - 1
        if hi < lo:
            slot[t] = -2
            inside = False
            continue
        while lo < hi:
            mid = (lo + hi) // 2
            if indices[mid] < i:
                lo = mid + 1
            else:
                hi = mid
        if indices[lo] != i:
            slot[t] = -2
            inside = False
            continue
        slot[t] = lo
    return slot, inside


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


class SparsePattern:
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


class PatternCache:
    """The sparsity pattern the last sparse factorization used, with its ordering and symbolic
    analyses: what consecutive factorizations share (the iterations of a Newton relaxation, the
    check of its minimum, the next step's chord operator). The caller holds one (a relaxation, a
    sweep).

    A pattern is made from a pair list (contacts and near contacts, within 2R + skin) and serves
    every later Hessian whose contacts all lie in it: the contacts change far less often than the
    pair list, which is rebuilt whenever a particle has moved skin / 2, so one ordering and symbolic
    analysis (a third of a numeric factorization at 2e5 dofs, the ordering as much again) outlive
    many rebuilds. The pattern, and with it the factor's round-off, so depends on which pattern
    the cache held: a factor records the pair list its pattern came from (``Factor.pattern_pairs``),
    and whoever rebuilds it bit for bit (a resumed sweep) seeds a cache with that list
    (:meth:`seed`)."""

    def __init__(self):
        self._last = None

    def pattern(self, i_p, j_p, n_particles) -> SparsePattern:
        """The pattern of the pair list (i_p, j_p) of ``n_particles``: the one kept if it is the
        same list, else a new one, kept instead."""
        if self._last is not None and self._last.matches(i_p, j_p, n_particles):
            return self._last
        self._last = SparsePattern(i_p.copy(), j_p.copy(), n_particles)
        return self._last

    def seed(self, i_p, j_p, n_particles) -> None:
        """Keep the pattern of the pair list (i_p, j_p) (as :meth:`pattern`)."""
        self.pattern(i_p, j_p, n_particles)

    def pattern_for(self, pairs, rows, cols, n_particles):
        """The kept pattern when every lower triplet (rows, cols) lies in it, else the pattern of
        the pair list ``pairs`` (kept instead). Returns (pattern, the triplets' slots in it)."""
        last = self._last
        if last is not None and last.n_dof == 2 * n_particles:
            slots, inside = _slots(last.indptr, last.indices, rows, cols)
            if inside:
                return last, slots
        pat = self.pattern(pairs[0], pairs[1], n_particles)
        slots, inside = _slots(pat.indptr, pat.indices, rows, cols)
        if not inside:
            raise ValueError("a Hessian entry outside the pattern of its own pair list")
        return pat, slots
