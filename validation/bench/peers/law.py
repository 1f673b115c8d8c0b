"""The scene's contact law as the peers see it: plain numpy (or jax.numpy) energies and forces,
JAX-MD's soft-sphere parameters, and LAMMPS's pair and wall tables.

Imports only numpy and the standard library (so the tests can check these functions without any
peer installed) and never ``sim``: the worker runs in the peers' interpreter (see
:mod:`validation.bench.peers.worker`).
"""
from __future__ import annotations

import statistics

import numpy as np


# -- the law, in plain numpy (xp = numpy or jax.numpy) -------------------------------------------
def pair_energy(r, c_pp, R, alpha, xp=np):
    """V_pp(r) = c_pp (2R - r)^alpha for r < 2R, else 0 (elementwise)."""
    d = xp.maximum(2.0 * R - r, 0.0)
    return c_pp * d ** alpha


def pair_force(r, c_pp, R, alpha, xp=np):
    """-dV_pp/dr = alpha c_pp (2R - r)^(alpha - 1) for r < 2R, else 0 (repulsive, >= 0)."""
    d = xp.maximum(2.0 * R - r, 0.0)
    return alpha * c_pp * d ** (alpha - 1.0)


def pair_force_slope(r, c_pp, R, alpha):
    """d/dr of :func:`pair_force`: -alpha (alpha - 1) c_pp (2R - r)^(alpha - 2)."""
    d = max(2.0 * R - r, 0.0)
    return -alpha * (alpha - 1.0) * c_pp * d ** (alpha - 2.0)


def wall_energy(h, c_pw, R, alpha, xp=np):
    """V_pw(h) = c_pw (R - h)^alpha for h < R, else 0 (elementwise)."""
    d = xp.maximum(R - h, 0.0)
    return c_pw * d ** alpha


def wall_force(h, c_pw, R, alpha, xp=np):
    """-dV_pw/dh = alpha c_pw (R - h)^(alpha - 1) for h < R, else 0."""
    d = xp.maximum(R - h, 0.0)
    return alpha * c_pw * d ** (alpha - 1.0)


def wall_force_slope(h, c_pw, R, alpha):
    d = max(R - h, 0.0)
    return -alpha * (alpha - 1.0) * c_pw * d ** (alpha - 2.0)


def walls_energy(pos_n2, W, H, c_pw, R, alpha, xp=np):
    """Energy of all particles with the four walls x = 0, x = W, y = 0, y = H (the piston)."""
    x = pos_n2[:, 0]
    y = pos_n2[:, 1]
    return (xp.sum(wall_energy(x, c_pw, R, alpha, xp)) + xp.sum(wall_energy(W - x, c_pw, R, alpha, xp))
            + xp.sum(wall_energy(y, c_pw, R, alpha, xp)) + xp.sum(wall_energy(H - y, c_pw, R, alpha, xp)))


def soft_sphere_params(c_pp, R, alpha):
    """(sigma, epsilon) of JAX-MD's soft sphere epsilon/alpha (1 - r/sigma)^alpha equal to V_pp:
    sigma = 2R, epsilon = alpha c_pp (2R)^alpha."""
    sigma = 2.0 * R
    return sigma, alpha * c_pp * sigma ** alpha


def soft_sphere(dr, sigma, epsilon, alpha, xp=np):
    """JAX-MD's ``energy.soft_sphere`` law (jax_md 0.2.29 source): epsilon/alpha (1 - dr/sigma)^alpha
    for dr < sigma, else 0; here for numpy to test the mapping (a slow test compares it with
    JAX-MD's own function)."""
    u = dr / sigma
    return xp.where(u < 1.0, epsilon / alpha * xp.maximum(1.0 - u, 0.0) ** alpha, 0.0)


def all_pairs(n):
    """Index arrays (i, j), i < j, of every pair of n particles."""
    i, j = np.triu_indices(n, k=1)
    return i, j


def total_energy(pos_n2, W, H, c_pp, c_pw, R, alpha, pair="table"):
    """Total energy in numpy over all pairs: the pair term from the function that fills the
    LAMMPS table (``pair="table"``: :func:`pair_energy`) or from JAX-MD's law with
    :func:`soft_sphere_params` (``pair="soft_sphere"``), plus :func:`walls_energy`."""
    pos = np.asarray(pos_n2, dtype=np.float64)
    i, j = all_pairs(len(pos))
    r = np.hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
    if pair == "table":
        e_pp = np.sum(pair_energy(r, c_pp, R, alpha))
    elif pair == "soft_sphere":
        sigma, eps = soft_sphere_params(c_pp, R, alpha)
        e_pp = np.sum(soft_sphere(r, sigma, eps, alpha))
    else:
        raise ValueError(f"pair must be 'table' or 'soft_sphere', got {pair!r}")
    return float(e_pp + walls_energy(pos, W, H, c_pw, R, alpha))


# -- LAMMPS tables -------------------------------------------------------------------------------
def pair_table_nodes(n, rlo, R):
    """The r of the n nodes LAMMPS computes for ``N n RSQ rlo 2R``: sqrt(rlo^2 + (rhi^2 - rlo^2) i/(n-1))
    (pair_table.cpp, read_table), so the file's values sit exactly on them."""
    rhi = 2.0 * R
    i = np.arange(n, dtype=np.float64)
    return np.sqrt(rlo * rlo + (rhi * rhi - rlo * rlo) * i / (n - 1))


def pair_table_text(n, rlo, c_pp, R, alpha, keyword="HERTZ") -> str:
    """A ``pair_style table`` file: n rows r, V_pp(r), -V_pp'(r) at :func:`pair_table_nodes`,
    RSQ spacing from rlo to 2R, exact end slopes of the force (FPRIME)."""
    r = pair_table_nodes(n, rlo, R)
    e = pair_energy(r, c_pp, R, alpha)
    f = pair_force(r, c_pp, R, alpha)
    head = (f"# V_pp = c_pp (2R - r)^alpha, c_pp = {c_pp:.17g}, R = {R:.17g}, alpha = {alpha:.17g}\n"
            f"{keyword}\nN {n} RSQ {rlo:.17g} {2.0 * R:.17g} FPRIME "
            f"{pair_force_slope(rlo, c_pp, R, alpha):.17g} {pair_force_slope(2.0 * R, c_pp, R, alpha):.17g}\n\n")
    return head + _table_rows(r, e, f)


def _table_rows(x, e, f) -> str:
    """The numbered rows ``k x V -V'`` of a LAMMPS table file, full double precision."""
    return "".join(f"{k + 1} {x[k]:.17g} {e[k]:.17g} {f[k]:.17g}\n" for k in range(len(x)))


def wall_table_nodes(n, hlo, R):
    """The n nodes of a ``fix wall/table`` file from hlo to R, lo + i (hi - lo)/(n - 1): the same
    expression LAMMPS uses for its internal table (fix_wall_table.cpp, compute_table)."""
    delta = (R - hlo) / (n - 1)
    return hlo + np.arange(n, dtype=np.float64) * delta


def wall_table_text(n, hlo, c_pw, R, alpha, keyword="HERTZW") -> str:
    """A ``fix wall/table`` file: n rows h, V_pw(h), -V_pw'(h) from hlo to R (exact end slopes)."""
    h = wall_table_nodes(n, hlo, R)
    e = wall_energy(h, c_pw, R, alpha)
    f = wall_force(h, c_pw, R, alpha)
    head = (f"# V_pw = c_pw (R - h)^alpha, c_pw = {c_pw:.17g}, R = {R:.17g}, alpha = {alpha:.17g}\n"
            f"{keyword}\nN {n} FP {wall_force_slope(hlo, c_pw, R, alpha):.17g} "
            f"{wall_force_slope(R, c_pw, R, alpha):.17g}\n\n")
    return head + _table_rows(h, e, f)


# -- helpers ---------------------------------------------------------------------------------------
def fmax(f_n2):
    f = np.asarray(f_n2)
    return float(np.max(np.hypot(f[:, 0], f[:, 1]))) if len(f) else 0.0


def run_summary(steps, walls, per_push=None) -> dict:
    """The totals of one peer sweep: force evaluations, iterations and stop reasons over its
    ``steps`` (dicts with n_force_evals, n_iter, reason), the steps themselves, and the median,
    least and every wall time of its repeats ``walls``; with ``per_push`` (one list of per-push
    wall times per timed run), ``per_push_s``: each push's median over the runs."""
    out = dict(force_evaluations=int(sum(s["n_force_evals"] for s in steps)),
               iterations=int(sum(s["n_iter"] for s in steps)),
               stop_reasons=sorted({s["reason"] for s in steps}), steps=steps,
               wall_s_median=float(statistics.median(walls)), wall_s_min=float(min(walls)),
               wall_s_all=[float(w) for w in walls], repeats=len(walls))
    if per_push:
        out["per_push_s"] = [float(statistics.median(ts)) for ts in zip(*per_push)]
    return out
