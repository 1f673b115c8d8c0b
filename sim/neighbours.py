"""Neighbour lists: every pair of particles closer than a cut-off, found in O(N) with a cell list.

Functional design (no list object): a caller keeps ``(i_p, j_p)`` and the positions ``pos_ref_n2``
at which they were built, and rebuilds when :func:`needs_rebuild` says so. Build with
``rcut = 2R + skin``; a pair that is not listed cannot come into contact (r < 2R) until some
particle has moved more than skin/2 since the build (Verlet's criterion).

Shapes: ``pos_n2`` (N, 2) float64 centres in units of R; ``i_p, j_p`` (P,) int64 with i < j,
sorted lexicographically (by i, then j), so a list does not depend on how it was found.
All three functions are ``@njit`` and can be called from other jitted code; invalid arguments
raise ValueError naming the parameter.
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _check_positions(pos_n2):
    if pos_n2.ndim != 2 or pos_n2.shape[1] != 2:
        raise ValueError("pos_n2 must have shape (N, 2)")
    for a in range(pos_n2.shape[0]):
        if not (np.isfinite(pos_n2[a, 0]) and np.isfinite(pos_n2[a, 1])):
            raise ValueError("pos_n2 must be finite (no NaN or inf)")


@njit(cache=True)
def _check_rcut(rcut):
    if not (np.isfinite(rcut) and rcut > 0.0):
        raise ValueError("rcut must be finite and > 0")


@njit(cache=True)
def all_pairs(pos_n2, rcut):
    """Every pair (i < j) with distance < rcut by the O(N^2) double loop; the reference twin.

    Returns ``(i_p, j_p)`` int64 arrays, sorted by i then j.

    >>> import numpy as np
    >>> i_p, j_p = all_pairs(np.array([[0.0, 0.0], [1.5, 0.0], [5.0, 0.0]]), 2.0)
    >>> i_p.tolist(), j_p.tolist()
    ([0], [1])
    """
    _check_positions(pos_n2)
    _check_rcut(rcut)
    n = pos_n2.shape[0]
    rc2 = rcut * rcut
    count = 0
    for i in range(n):
        for j in range(i + 1, n):
            dx = pos_n2[j, 0] - pos_n2[i, 0]
            dy = pos_n2[j, 1] - pos_n2[i, 1]
            if dx * dx + dy * dy < rc2:
                count += 1
    i_p = np.empty(count, dtype=np.int64)
    j_p = np.empty(count, dtype=np.int64)
    p = 0
    for i in range(n):
        for j in range(i + 1, n):
            dx = pos_n2[j, 0] - pos_n2[i, 0]
            dy = pos_n2[j, 1] - pos_n2[i, 1]
            if dx * dx + dy * dy < rc2:
                i_p[p] = i
                j_p[p] = j
                p += 1
    return i_p, j_p


@njit(cache=True)
def _cell_index(u, size, n_cells):
    """Cell of coordinate u on a grid of ``n_cells`` cells of width ``size`` from 0, clamped."""
    cf = np.floor(u / size)  # compare as floats first: a far-away centre must not overflow int
    if not cf > 0.0:
        return 0
    if cf >= n_cells - 1:
        return n_cells - 1
    return int(cf)


@njit(cache=True)
def cell_list_pairs(pos_n2, W, H, rcut):
    """Every pair (i < j) with distance < rcut, by a cell list over the box [0, W] x [0, H]; O(N).

    The box is cut into nx x ny cells wider than rcut (nx ~ floor(W / rcut), at most 4N + 64 cells
    in all). A centre outside the box is put in the nearest edge cell; that keeps the search exact,
    because two particles whose cells are two or more apart are still more than one cell width
    apart. So the result equals :func:`all_pairs` for any finite positions; it is merely slower if
    many particles are far outside. Returns ``(i_p, j_p)`` int64 arrays sorted by i then j.

    >>> import numpy as np
    >>> pos = np.array([[1.0, 1.0], [2.9, 1.0], [7.0, 7.0], [-0.2, 1.1]])
    >>> i_p, j_p = cell_list_pairs(pos, 8.0, 8.0, 2.0)
    >>> i_p.tolist(), j_p.tolist()
    ([0, 0], [1, 3])
    """
    _check_positions(pos_n2)
    _check_rcut(rcut)
    if not (np.isfinite(W) and W > 0.0):
        raise ValueError("W must be finite and > 0")
    if not (np.isfinite(H) and H > 0.0):
        raise ValueError("H must be finite and > 0")
    n = pos_n2.shape[0]
    # cells wider than rcut by a margin (so the rounding of u / size cannot matter); at most
    # 4N + 64 of them (a huge box or a tiny rcut must not exhaust memory: wider cells stay exact)
    width = rcut * (1.0 + 1e-9)
    max_cells = 4.0 * n + 64.0
    fx = min(max(1.0, np.floor(W / width)), max_cells)
    fy = min(max(1.0, np.floor(H / width)), max(1.0, np.floor(max_cells / fx)))
    nx = int(fx)
    ny = int(fy)
    sx = W / nx
    sy = H / ny
    # counting sort of the particles by cell (stable: ascending index inside each cell)
    cell_n = np.empty(n, dtype=np.int64)
    cx_n = np.empty(n, dtype=np.int64)
    cy_n = np.empty(n, dtype=np.int64)
    start_c = np.zeros(nx * ny + 1, dtype=np.int64)
    for a in range(n):
        cx = _cell_index(pos_n2[a, 0], sx, nx)
        cy = _cell_index(pos_n2[a, 1], sy, ny)
        cx_n[a] = cx
        cy_n[a] = cy
        cell_n[a] = cy * nx + cx
        start_c[cell_n[a] + 1] += 1
    for c in range(nx * ny):
        start_c[c + 1] += start_c[c]
    fill_c = start_c[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for a in range(n):
        order[fill_c[cell_n[a]]] = a
        fill_c[cell_n[a]] += 1

    rc2 = rcut * rcut
    cap = 8 * n + 16
    i_p = np.empty(cap, dtype=np.int64)
    j_p = np.empty(cap, dtype=np.int64)
    found = np.empty(max(n, 1), dtype=np.int64)
    p = 0
    for i in range(n):
        k = 0
        for cy in range(max(cy_n[i] - 1, 0), min(cy_n[i] + 2, ny)):
            for cx in range(max(cx_n[i] - 1, 0), min(cx_n[i] + 2, nx)):
                c = cy * nx + cx
                for s in range(start_c[c], start_c[c + 1]):
                    j = order[s]
                    if j <= i:
                        continue
                    dx = pos_n2[j, 0] - pos_n2[i, 0]
                    dy = pos_n2[j, 1] - pos_n2[i, 1]
                    if dx * dx + dy * dy < rc2:
                        found[k] = j
                        k += 1
        if p + k > cap:
            cap = max(2 * cap, p + k)
            i_new = np.empty(cap, dtype=np.int64)
            j_new = np.empty(cap, dtype=np.int64)
            i_new[:p] = i_p[:p]
            j_new[:p] = j_p[:p]
            i_p = i_new
            j_p = j_new
        for t in range(1, k):  # insertion sort of the few neighbours of i (no allocation)
            v = found[t]
            u = t - 1
            while u >= 0 and found[u] > v:
                found[u + 1] = found[u]
                u -= 1
            found[u + 1] = v
        for t in range(k):
            i_p[p] = i
            j_p[p] = found[t]
            p += 1
    return i_p[:p].copy(), j_p[:p].copy()


@njit(cache=True)
def needs_rebuild(pos_n2, pos_ref_n2, skin):
    """True when some particle has moved more than skin/2 since the list was built at ``pos_ref_n2``.

    Then two particles may have closed a gap of ``skin`` and a list built with rcut = 2R + skin may
    miss a contact. Both arrays (N, 2); skin >= 0 (skin = 0 always asks for a rebuild after any move).

    >>> import numpy as np
    >>> ref = np.zeros((2, 2))
    >>> needs_rebuild(ref + 0.2, ref, 0.5), needs_rebuild(ref + 0.2, ref, 0.6)
    (True, False)
    """
    if pos_n2.shape[0] != pos_ref_n2.shape[0] or pos_n2.shape[1] != pos_ref_n2.shape[1]:
        raise ValueError("pos_n2 and pos_ref_n2 must have the same shape (N, 2)")
    if not (np.isfinite(skin) and skin >= 0.0):
        raise ValueError("skin must be finite and >= 0")
    lim2 = 0.25 * skin * skin
    for a in range(pos_n2.shape[0]):
        dx = pos_n2[a, 0] - pos_ref_n2[a, 0]
        dy = pos_n2[a, 1] - pos_ref_n2[a, 1]
        d2 = dx * dx + dy * dy
        if not d2 <= lim2:  # also True for NaN: a broken state must rebuild (and then raise)
            return True
    return False
