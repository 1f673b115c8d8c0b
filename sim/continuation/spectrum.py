"""The low end of the spectrum of a sparse symmetric matrix (a Hessian block): how many eigenvalues
lie below a floor, the lowest one, and the k-th one with its eigenvector.

Small matrices (n <= ``DENSE_MAX``) are diagonalized densely. Larger ones: the count is the inertia
of the LDL^T of B - floor I (Sylvester's law), and the k lowest eigenpairs come from ARPACK in
shift-invert mode about a shift s below the spectrum (its LDL^T of B - s I has no negative pivot),
so the eigenvalues nearest s are the lowest ones.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .base import SymmetricLDL

#: the largest matrix diagonalized densely
DENSE_MAX = 400


def _shift_below(matrix, guess):
    """A shift s with B - s I positive definite: from ``guess`` (the lowest eigenvalue expected)
    downwards by factors of 4."""
    n = matrix.shape[0]
    eye = scipy.sparse.identity(n, format="csr")
    scale = float(abs(matrix).max()) if matrix.nnz else 1.0
    s = min(float(guess), 0.0) * 2.0 - 1e-9 * scale
    for _ in range(60):
        if SymmetricLDL(matrix - s * eye).n_negative == 0:
            return s
        s = 4.0 * s
    raise np.linalg.LinAlgError("no shift below the spectrum found")


def lowest_pairs(matrix, k=1, guess=0.0):
    """The k lowest eigenvalues (ascending) and their unit eigenvectors (n, k) of the sparse
    symmetric ``matrix``; ``guess``: an estimate of the lowest (speeds up the large case)."""
    n = matrix.shape[0]
    k = min(k, n)
    if n <= DENSE_MAX:
        lam, vec = scipy.linalg.eigh(matrix.toarray(), subset_by_index=[0, k - 1])
        return lam, vec
    s = _shift_below(matrix, guess)
    lam, vec = scipy.sparse.linalg.eigsh(scipy.sparse.csc_matrix(matrix), k=k, sigma=s,
                                         which="LM")
    order = np.argsort(lam)
    return lam[order], vec[:, order]


def count_below(matrix, floor):
    """The number of eigenvalues of ``matrix`` below ``floor``."""
    n = matrix.shape[0]
    if n <= DENSE_MAX:
        return int(np.sum(scipy.linalg.eigvalsh(matrix.toarray()) < floor))
    return SymmetricLDL(matrix - floor * scipy.sparse.identity(n, format="csr")).n_negative


def _nearest_above(ldl, matrix, shift, v0):
    """The eigenpair of ``matrix`` nearest ``shift`` (the lowest when matrix - shift I is positive
    definite, ``ldl`` its factor): shift-invert Lanczos (ARPACK) with that factor, started from
    ``v0`` (the previous point's vector) when given."""
    n = matrix.shape[0]
    op = scipy.sparse.linalg.LinearOperator((n, n), matvec=ldl.solve, dtype=float)
    start = None if v0 is None or np.shape(v0) != (n,) else np.asarray(v0, float)
    lam, vec = scipy.sparse.linalg.eigsh(matrix, k=1, sigma=shift, which="LM", OPinv=op,
                                         v0=start, tol=1e-10)
    return float(lam[0]), vec[:, 0]


def block_summary(matrix, floor, guess=0.0, v0=None, with_vector=False):
    """(eigenvalues below ``floor``, lowest eigenvalue) of ``matrix`` (and its eigenvector with
    ``with_vector``). Large matrices: the count from the LDL^T of matrix - floor I; the lowest by
    shift-invert Lanczos with that factor when nothing lies below the floor, else with the factor
    of matrix - s I for a shift s below the spectrum found from ``guess``, started from ``v0``
    (the previous point's vector)."""
    n = matrix.shape[0]
    if n <= DENSE_MAX:
        lam, vec = scipy.linalg.eigh(matrix.toarray())
        out = (int(np.sum(lam < floor)), float(lam[0]))
        return out + (vec[:, 0],) if with_vector else out
    eye = scipy.sparse.identity(n, format="csr")
    ldl = SymmetricLDL(matrix - floor * eye)
    count, shift = ldl.n_negative, floor
    if count:
        shift = _shift_below(matrix, guess)
        ldl = SymmetricLDL(matrix - shift * eye)
    lam, v = _nearest_above(ldl, matrix, shift, v0)
    return (count, lam, v) if with_vector else (count, lam)
