"""The kept pair terms of the paper's steepest descent (:func:`sim.minimizers.descent.steepest_descent`), in
numba: every contact's energy and force stored per pair and recomputed only when one of its two
particles moves. The pair list as CSR adjacency (:func:`adjacency`), the whole-system evaluation
on kept terms (:func:`evaluate_kept`, :func:`sum_kept`), the individual Gauss-Seidel sweep
(:func:`sweep`) and its seeded permutations (:func:`shuffle`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..contact import pair_potential, power_law
from ..neighbours import cell_list_pairs


@njit(cache=True)
def new_list(pos_n2, pos_ref, W, H, R, skin):
    """A Verlet list built at ``pos_n2`` (``pos_ref`` moved there): its adjacency
    (:func:`adjacency`), room for the kept terms of two states on it and for one particle's
    trial terms. Returns (adj, kept, kept, room)."""
    i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * R + skin)
    pos_ref[:, :] = pos_n2
    adj = adjacency(i_p, j_p, pos_n2.shape[0])
    return adj, contacts(i_p.shape[0]), contacts(i_p.shape[0]), contacts(max_degree(adj[0]))


@njit(cache=True)
def contacts(n):
    """Room for the kept terms of ``n`` pairs (or slots): row p = (the pair's energy, its force on
    the pair's first particle, x and y); zeros out of contact."""
    return np.zeros((n, 3))


@njit(cache=True, error_model="numpy")
def pair_terms(xi, yi, xj, yj, R, alpha, c_pp):
    """One pair at (xi, yi), (xj, yj): (energy, force on i x, y); zeros out of contact.

    The one place besides :func:`sim.forcefield.accumulate` that evaluates a pair: the sequential
    sweep needs one particle at a time (a whole-system evaluation per particle would make it
    O(N^2)). It uses the same kernel (:func:`sim.contact.pair_potential`), so the law has one
    source, and a test checks the sums against the force field's."""
    dx = xj - xi
    dy = yj - yi
    r2 = dx * dx + dy * dy
    if not r2 < 4.0 * R * R:
        return 0.0, 0.0, 0.0
    r = math.sqrt(r2)
    phi, dphi, _ = pair_potential(r, R, alpha, c_pp)
    g = dphi / r
    return phi, g * dx, g * dy


@njit(cache=True, error_model="numpy")
def evaluate_kept(pos_n2, adj, W, H, R, alpha, c_pp, c_pw, f_n2, kept):
    """Energy (returned) and forces (into f_n2) at ``pos_n2``: each listed pair evaluated once
    and its terms kept, then summed (:func:`sum_kept`)."""
    i_p, j_p = adj[3], adj[4]
    for p in range(i_p.shape[0]):
        i = i_p[p]
        j = j_p[p]
        kept[p, 0], kept[p, 1], kept[p, 2] = pair_terms(pos_n2[i, 0], pos_n2[i, 1], pos_n2[j, 0],
                                                   pos_n2[j, 1], R, alpha, c_pp)
    return sum_kept(pos_n2, adj, W, H, R, alpha, c_pw, f_n2, kept)


@njit(cache=True, error_model="numpy")
def _add_all_walls(pos_n2, W, H, R, alpha, c_pw, f_n2, energy):
    for a in range(pos_n2.shape[0]):
        fx, fy, energy = _add_walls(pos_n2[a, 0], pos_n2[a, 1], f_n2[a, 0], f_n2[a, 1], energy,
                                    W, H, R, alpha, c_pw)
        f_n2[a, 0] = fx
        f_n2[a, 1] = fy
    return energy


@njit(cache=True, error_model="numpy")
def sum_kept(pos_n2, adj, W, H, R, alpha, c_pw, f_n2, kept):
    """Energy and forces from the kept pair terms (in the pair list's order, as the force field
    sums them) and the walls."""
    i_p, j_p = adj[3], adj[4]
    f_n2[:, :] = 0.0
    energy = 0.0
    for p in range(i_p.shape[0]):
        i = i_p[p]
        j = j_p[p]
        energy += kept[p, 0]
        f_n2[i, 0] += kept[p, 1]
        f_n2[i, 1] += kept[p, 2]
        f_n2[j, 0] -= kept[p, 1]
        f_n2[j, 1] -= kept[p, 2]
    return _add_all_walls(pos_n2, W, H, R, alpha, c_pw, f_n2, energy)


@njit(cache=True, error_model="numpy")
def sweep(perm, pos_n2, adj, kept, room, mu, W, H, R, alpha, c_pp, c_pw):
    """The individual sweep: particle i = perm[0], perm[1], ... moved by x_i += mu F_i, each move
    kept only if the energy of i's own contacts (pairs whole, and walls) falls (the tie rule of
    :func:`steepest_descent`); its pairs' kept terms follow the move. ``room``: space for one
    particle's trial terms. (One function for the whole sweep: a call per particle costs as
    much as its arithmetic.)"""
    starts, nbrs, slot_pair, slot_sign = adj[0], adj[1], adj[2], adj[5]
    for a in range(perm.shape[0]):
        i = perm[a]
        q0 = starts[i]
        q1 = starts[i + 1]
        fx = 0.0
        fy = 0.0
        ei = 0.0
        for q in range(q0, q1):
            p = slot_pair[q]
            ei += kept[p, 0]
            fx += slot_sign[q] * kept[p, 1]
            fy += slot_sign[q] * kept[p, 2]
        fx, fy, ei = _add_walls(pos_n2[i, 0], pos_n2[i, 1], fx, fy, ei, W, H, R, alpha, c_pw)
        x = pos_n2[i, 0] + mu * fx
        y = pos_n2[i, 1] + mu * fy
        gx = 0.0
        gy = 0.0
        ei_new = 0.0
        for q in range(q0, q1):
            j = nbrs[q]
            e, px, py = pair_terms(x, y, pos_n2[j, 0], pos_n2[j, 1], R, alpha, c_pp)
            room[q - q0, 0] = e
            room[q - q0, 1] = px
            room[q - q0, 2] = py
            ei_new += e
            gx += px
            gy += py
        gx, gy, ei_new = _add_walls(x, y, gx, gy, ei_new, W, H, R, alpha, c_pw)
        better = ei_new < ei or (ei_new <= ei + 1e-14 * abs(ei)
                                 and gx * gx + gy * gy < fx * fx + fy * fy)
        if not better:
            continue
        pos_n2[i, 0] = x
        pos_n2[i, 1] = y
        for q in range(q0, q1):
            p = slot_pair[q]
            kept[p, 0] = room[q - q0, 0]
            kept[p, 1] = slot_sign[q] * room[q - q0, 1]
            kept[p, 2] = slot_sign[q] * room[q - q0, 2]


@njit(cache=True)
def max_degree(starts):
    d = 0
    for i in range(starts.shape[0] - 1):
        d = max(d, starts[i + 1] - starts[i])
    return d


@njit(cache=True)
def shuffle(perm, state):
    """Fisher-Yates shuffle of ``perm`` in place with the splitmix64 stream ``state``; returns the
    stream's new state (numba's own generator is process-global: this one is the caller's)."""
    for a in range(perm.shape[0] - 1, 0, -1):
        state = state + np.uint64(0x9E3779B97F4A7C15)
        z = state
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
        b = np.int64(z % np.uint64(a + 1))
        t = perm[a]
        perm[a] = perm[b]
        perm[b] = t
    return state


@njit(cache=True, error_model="numpy")
def _add_walls(x, y, fx, fy, en, W, H, R, alpha, c_pw):
    """The walls' forces and energies on a particle at (x, y) added to (fx, fy, en), one wall after
    the other (x = 0, x = W, floor, piston: the order fixes the rounding); a wall out of contact
    adds nothing (its terms are zeros)."""
    if x < R:
        en, fx = _wall_add(R - x, 1.0, en, fx, alpha, c_pw)
    if W - x < R:
        en, fx = _wall_add(R - (W - x), -1.0, en, fx, alpha, c_pw)
    if y < R:
        en, fy = _wall_add(R - y, 1.0, en, fy, alpha, c_pw)
    if H - y < R:
        en, fy = _wall_add(R - (H - y), -1.0, en, fy, alpha, c_pw)
    return fx, fy, en


@njit(cache=True, error_model="numpy")
def _wall_add(overlap, sign, en, f, alpha, c_pw):
    """One wall's energy and normal force (``sign`` = +1 pushing towards +x or +y) added."""
    v, dv, _ = power_law(overlap, c_pw, alpha)
    return en + v, f + sign * dv


@njit(cache=True)
def adjacency(i_p, j_p, n):
    """CSR adjacency of the pair list: neighbours of particle a are nbrs[starts[a]:starts[a+1]],
    slot q holds pair slot_pair[q], and slot_sign[q] is +1 in the pair's first particle's list,
    -1 in the second's. Returns (starts, nbrs, slot_pair, i_p, j_p, slot_sign)."""
    deg = np.zeros(n + 1, dtype=np.int64)
    for p in range(i_p.shape[0]):
        deg[i_p[p] + 1] += 1
        deg[j_p[p] + 1] += 1
    for a in range(n):
        deg[a + 1] += deg[a]
    fill = deg[:-1].copy()
    nbrs = np.empty(deg[n], dtype=np.int64)
    slot_pair = np.empty(deg[n], dtype=np.int64)
    slot_sign = np.empty(deg[n])
    for p in range(i_p.shape[0]):
        qi = fill[i_p[p]]
        qj = fill[j_p[p]]
        nbrs[qi] = j_p[p]
        nbrs[qj] = i_p[p]
        slot_pair[qi] = p
        slot_pair[qj] = p
        slot_sign[qi] = 1.0
        slot_sign[qj] = -1.0
        fill[i_p[p]] += 1
        fill[j_p[p]] += 1
    return deg, nbrs, slot_pair, i_p, j_p, slot_sign
