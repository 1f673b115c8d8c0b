"""Layers and local square order: the layering transition (19 -> 18 rows) and the square belt.

The paper (Fig. 2c-e) sees the number of layers drop from 19 to 18 once the fissioned dislocations
vanish at the walls, and a belt of square lattice (red arrow, Fig. 2d) that later heals.

Shapes: ``pos_n2`` centres (N, 2) in units of R; per-particle arrays end in ``_n``; strip arrays
in ``_s``.

Rows (gap rule)
---------------
The box is cut into vertical strips at least ``strip_width`` wide (default 4 R, so that every row
puts at least two particles in every strip).  In each strip the y coordinates are sorted and a new
row starts wherever two consecutive ones differ by more than ``gap`` (default sqrt(3)/2 R, half the
stress-free row spacing sqrt(3) R): single-linkage clustering in y.  The affinely compressed lattice
keeps its row spacing sqrt(3) R (1 - eps) above that gap up to eps = 50 %.  ``count_rows`` is the
most common strip count (ties: the larger count), so mid-transition, when a gliding dislocation
leaves n rows on one side and n - 1 on the other, it reports the majority and
``rows_per_strip`` shows the split.

Square order
------------
Bond-orientational order over the neighbours closer than ``r_cut`` (default 1.3 x 2R: the four
nearest of a square lattice at 2R are in, its diagonals at 2.83 R out; the triangular lattice keeps
its six nearest, compressed or not): psi_k(n) = |mean_j exp(i k theta_nj)| for k = 4 and 6.  A
perfect triangular lattice has psi6 = 1, psi4 = 0 (inside); a square one psi4 = 1, psi6 = 0.
Delaunay neighbours are not used: a square lattice is Delaunay-degenerate.

psi4 > psi6 misses the belt the relaxed m = 20, n = 19 vacancy actually forms after the layering
transition: one row of square cells between two triangular blocks, whose particles have two
square and three triangular bonds (psi4 = 0.40, psi6 = 0.60).  The belt is therefore found by
counting square cells: a particle i is a corner of a square cell when two of its bonds (i, j),
(i, k) make a right angle (within ``angle_tol``, 15 degrees; a triangular lattice has only 60, 120
and 180) and a particle sits at the fourth corner r_j + r_k - r_i (within ``close_tol``, 0.25 of
the mean bond).  Square lattice inside: 4 cells per particle, its edge 2, corner 1; a one-cell
belt row: 2; triangular lattice: 0.  ``square_belt`` returns the particles with at least one cell.
An affinely compressed triangular lattice gets apex angles 2 atan(1 / (sqrt(3) (1 - eps))), which
reach 75 degrees (read as square) only beyond eps = 25 %.  A dislocation core has a near-square
5-7 cell (three or four particles are found there).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from .defects import _check_positions as _check_defect_positions

ROW_GAP = math.sqrt(3.0) / 2.0  # new row where sorted y jumps by more than this (units of R)
STRIP_WIDTH = 4.0  # minimum strip width for the row count (units of R)
CUTOFF = 1.3 * 2.0  # neighbour cutoff of the bond-orientational order (units of R)
ANGLE_TOL = math.radians(15.0)  # a bond pair within this of 90 degrees is a right angle
CLOSE_TOL = 0.25  # fourth corner of a square cell found within this fraction of a bond


def _check_positions(pos_n2) -> np.ndarray:
    return _check_defect_positions(pos_n2, min_n=1)


def _check_length(name: str, v: float) -> float:
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a finite length > 0, got {v}")
    return float(v)


def count_layers_1d(y_n, gap: float) -> int:
    """Rows among the heights ``y_n`` (N,): 1 + number of sorted gaps larger than ``gap``.

    >>> count_layers_1d([0.0, 0.1, 1.7, 1.8, 3.5], gap=0.866)
    3
    """
    y = np.sort(np.asarray(y_n, dtype=np.float64))
    if y.size == 0:
        return 0
    return 1 + int(np.count_nonzero(np.diff(y) > _check_length("gap", gap)))


def rows_per_strip(pos_n2, R: float = 1.0, strip_width: float | None = None,
                   gap: float | None = None) -> np.ndarray:
    """Row count (int, (S,)) in each vertical strip of the packing ``pos_n2`` (N, 2), left to
    right (module docstring, gap rule; ``strip_width`` and ``gap`` default to 4 R and
    sqrt(3)/2 R)."""
    pos = _check_positions(pos_n2)
    R = _check_length("R", R)
    width = _check_length("strip_width", STRIP_WIDTH * R if strip_width is None else strip_width)
    gap = _check_length("gap", ROW_GAP * R if gap is None else gap)
    x0, x1 = pos[:, 0].min(), pos[:, 0].max()
    n_strip = max(1, int((x1 - x0) // width))
    strip_n = np.minimum(((pos[:, 0] - x0) / (x1 - x0 + 1e-300) * n_strip).astype(np.int64),
                         n_strip - 1)
    return np.array([count_layers_1d(pos[strip_n == s, 1], gap) for s in range(n_strip)])


def count_rows(pos_n2, R: float = 1.0, strip_width: float | None = None,
               gap: float | None = None) -> int:
    """Number of layers of the packing ``pos_n2`` (N, 2): the most common count of
    :func:`rows_per_strip` (ties go to the larger count).

    >>> from sim.lattice import lattice_positions
    >>> count_rows(lattice_positions(20, 19)[0])
    19
    """
    counts = rows_per_strip(pos_n2, R, strip_width, gap)
    values, freq = np.unique(counts, return_counts=True)
    return int(values[freq == freq.max()].max())


def bond_order(pos_n2, R: float = 1.0, r_cut: float | None = None):
    """Bond-orientational order of every particle over its neighbours closer than ``r_cut``
    (default 1.3 x 2R): returns ``(psi4_n, psi6_n, nnb_n)``, |mean exp(4 i theta)|,
    |mean exp(6 i theta)| (0 for a particle without neighbours) and the neighbour count.

    >>> import numpy as np
    >>> psi4, psi6, nnb = bond_order(np.array([[0.0, 0], [2, 0], [-2, 0], [0, 2], [0, -2]]))
    >>> round(float(psi4[0]), 12), round(float(psi6[0]), 12), int(nnb[0])
    (1.0, 0.0, 4)
    """
    pos = _check_positions(pos_n2)
    R = _check_length("R", R)
    r_cut = _check_length("r_cut", CUTOFF * R if r_cut is None else r_cut)
    n = len(pos)
    pair = cKDTree(pos).query_pairs(r_cut, output_type="ndarray")
    i, j = np.concatenate([pair[:, 0], pair[:, 1]]), np.concatenate([pair[:, 1], pair[:, 0]])
    d = pos[j] - pos[i]
    theta = np.arctan2(d[:, 1], d[:, 0])
    nnb = np.bincount(i, minlength=n)
    out = []
    for k in (4, 6):
        re = np.bincount(i, weights=np.cos(k * theta), minlength=n)
        im = np.bincount(i, weights=np.sin(k * theta), minlength=n)
        out.append(np.hypot(re, im) / np.maximum(nnb, 1))
    return out[0], out[1], nnb


def square_cells_n(pos_n2, R: float = 1.0, r_cut: float | None = None,
                   angle_tol: float = ANGLE_TOL, close_tol: float = CLOSE_TOL) -> np.ndarray:
    """Number of square cells (int, (N,)) each particle of ``pos_n2`` (N, 2) is a corner of
    (module docstring): right-angled bond pairs (i, j), (i, k) within ``angle_tol`` (rad) whose
    fourth corner r_j + r_k - r_i holds a particle within ``close_tol`` x the mean of the two bonds.

    >>> import numpy as np
    >>> square_cells_n(np.array([[0.0, 0], [2, 0], [0, 2], [2, 2], [4, 0]])).tolist()
    [1, 1, 1, 1, 0]
    """
    pos = _check_positions(pos_n2)
    R = _check_length("R", R)
    r_cut = _check_length("r_cut", CUTOFF * R if r_cut is None else r_cut)
    if not 0.0 < angle_tol < math.pi / 6.0:
        raise ValueError(f"angle_tol must be in (0, pi/6) rad, got {angle_tol}")
    if not 0.0 < close_tol < 0.5:
        raise ValueError(f"close_tol must be in (0, 0.5) bonds, got {close_tol}")
    n = len(pos)
    tree = cKDTree(pos)
    pair = tree.query_pairs(r_cut, output_type="ndarray")
    i = np.concatenate([pair[:, 0], pair[:, 1]])
    j = np.concatenate([pair[:, 1], pair[:, 0]])
    order = np.argsort(i, kind="stable")
    i, j = i[order], j[order]
    nnb = np.bincount(i, minlength=n)
    if i.size == 0:
        return np.zeros(n, dtype=np.int64)
    slot = np.arange(i.size) - np.repeat(np.cumsum(nnb) - nnb, nnb)
    nbr = np.full((n, nnb.max()), -1)
    nbr[i, slot] = j
    a, b = np.triu_indices(nbr.shape[1], k=1)
    ii = np.repeat(np.arange(n), a.size)
    jj, kk = nbr[:, a].ravel(), nbr[:, b].ravel()
    ok = (jj >= 0) & (kk >= 0)
    ii, jj, kk = ii[ok], jj[ok], kk[ok]
    v1, v2 = pos[jj] - pos[ii], pos[kk] - pos[ii]
    l1, l2 = np.linalg.norm(v1, axis=1), np.linalg.norm(v2, axis=1)
    cos = np.einsum("pd,pd->p", v1, v2) / (l1 * l2)
    right = np.abs(cos) < math.sin(angle_tol)
    dist, ll = tree.query(pos[jj[right]] + v2[right])
    closed = dist < close_tol * 0.5 * (l1[right] + l2[right])
    closed &= (ll != ii[right]) & (ll != jj[right]) & (ll != kk[right])
    return np.bincount(ii[right][closed], minlength=n)


def square_belt(pos_n2, R: float = 1.0, r_cut: float | None = None,
                angle_tol: float = ANGLE_TOL, close_tol: float = CLOSE_TOL) -> np.ndarray:
    """Indices (int, (B,)) of the particles that are a corner of at least one square cell
    (:func:`square_cells_n`): the paper's square-lattice belt (Fig. 2d) when it is present, empty
    for a triangular lattice, compressed or not."""
    return np.flatnonzero(square_cells_n(pos_n2, R, r_cut, angle_tol, close_tol) > 0)
