"""The triangular lattice in its box: sites, positions and the stress-free height.

Geometry (the paper's box; sim/__init__.py): n rows, row k at y_k = R + k sqrt(3) R; long rows
hold m particles at x = R + 2 R j (j = 0..m-1) and touch both side walls, short rows hold m - 1
particles at x = 2 R + 2 R j (j = 0..m-2). Rows alternate long/short; ``first_row_long`` says which comes first.
"""
from __future__ import annotations

import math

import numpy as np

SQRT3 = math.sqrt(3.0)


def row_is_long(k: int, first_row_long: bool = True) -> bool:
    """True when row ``k`` holds m particles (rows alternate, row 0 long if ``first_row_long``)."""
    return (k % 2 == 0) == bool(first_row_long)


def row_length(k: int, m: int, first_row_long: bool = True) -> int:
    """Number of sites in row ``k``: m for a long row, m - 1 for a short one."""
    return m if row_is_long(k, first_row_long) else m - 1


def box_width(m: int, R: float = 1.0) -> float:
    """W = 2 R m: a long row of m particles touches both side walls."""
    return 2.0 * R * m


def stress_free_height(n: int, R: float = 1.0) -> float:
    """H0 = 2 R + (n - 1) sqrt(3) R: every contact tangential, the packing stress free.

    >>> round(stress_free_height(19), 12)
    33.17691453624
    """
    return 2.0 * R + (n - 1) * SQRT3 * R


def site_position(k: int, j: int, m: int, R: float = 1.0, first_row_long: bool = True):
    """Centre (x, y) of site (row k, index j) of the perfect lattice."""
    x = R + 2.0 * R * j if row_is_long(k, first_row_long) else 2.0 * R + 2.0 * R * j
    return x, R + k * SQRT3 * R


def all_sites(m: int, n: int, first_row_long: bool = True) -> np.ndarray:
    """Every site (k, j), row by row, shape (N_sites, 2) int.

    >>> len(all_sites(20, 19))
    371
    """
    lengths = np.array([row_length(k, m, first_row_long) for k in range(n)], dtype=np.int64)
    k = np.repeat(np.arange(n, dtype=np.int64), lengths)
    j = np.arange(k.size, dtype=np.int64) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    return np.stack([k, j], axis=1)


def has_site(k: int, j: int, m: int, n: int, first_row_long: bool = True) -> bool:
    """True when (k, j) is a site of the m x n lattice."""
    return 0 <= k < n and 0 <= j < row_length(k, m, first_row_long)


def mirror_site(k: int, j: int, m: int, first_row_long: bool = True) -> tuple[int, int]:
    """The site (k, j') at the mirror image x -> W - x of site (k, j): same row, j' counted from
    the other wall.

    >>> mirror_site(13, 14, 30), mirror_site(14, 14, 30)
    ((13, 14), (14, 15))
    """
    return k, row_length(k, m, first_row_long) - 1 - j


def is_mirror_symmetric(vacancies, m: int, first_row_long: bool = True) -> bool:
    """Whether the set of vacancy sites maps onto itself under x -> W - x (then the scene, its
    jitter aside, has the box's mirror symmetry). The perfect lattice has it."""
    sites = {tuple(v) for v in vacancies}
    return {mirror_site(k, j, m, first_row_long) for k, j in sites} == sites


def sites_summary(m: int, n: int, vacancies=(), R: float = 1.0,
                  first_row_long: bool = True) -> dict:
    """The scene's sites in the suite's convention, JSON-ready: ``convention`` in words, the
    ``centre`` site (:func:`centre_site`) and every vacancy, each ``{"site": [k, j],
    "position": [x, y]}`` (the perfect lattice's site centre, units of R), and
    ``mirror_symmetric`` (:func:`is_mirror_symmetric`).

    >>> d = sites_summary(30, 29, [(14, 14)])
    >>> d["centre"], d["vacancies"][0]["position"], d["mirror_symmetric"]
    ({'site': [13, 14], 'position': [30.0, 23.516660498395403]}, [29.0, 25.24871130596428], False)
    """
    def site(k, j):
        x, y = site_position(k, j, m, R, first_row_long)
        return {"site": [int(k), int(j)], "position": [float(x), float(y)]}
    return {"convention": SITE_CONVENTION, "centre": site(*centre_site(m, n, first_row_long, R)),
            "vacancies": [site(k, j) for k, j in vacancies],
            "mirror_symmetric": is_mirror_symmetric(vacancies, m, first_row_long)}


#: the site convention, in words (the README and sim.scene.Scene say the same)
SITE_CONVENTION = ("site (k, j): row k from the floor (k = 0 at y = R), index j from the left "
                   "wall; long rows (row 0 when first_row_long) hold m sites at x = R + 2 R j, "
                   "short rows m - 1 at x = 2 R + 2 R j; row k at y = R + k sqrt(3) R")


def site_at_x(k: int, x: float, m: int, R: float = 1.0, first_row_long: bool = True):
    """Index j of the site of row k centred at x (to 1e-9 R), or None."""
    x0 = R if row_is_long(k, first_row_long) else 2.0 * R
    jf = (x - x0) / (2.0 * R)
    j = int(round(jf))
    if abs(jf - j) > 1e-9 or not 0 <= j < row_length(k, m, first_row_long):
        return None
    return j


def centre_site(m: int, n: int, first_row_long: bool = True, R: float = 1.0) -> tuple[int, int]:
    """The centre site at x = W/2: in the middle row k = (n-1)/2 if it has a site at W/2,
    else in the row just below (so the scene keeps its mirror symmetry). For even n the lower of the
    two middle rows plays the middle row (*convention*).

    >>> centre_site(20, 19)
    (9, 9)
    """
    kmid = (n - 1) // 2
    xc = box_width(m, R) / 2.0
    for k in (kmid, kmid - 1, kmid + 1):
        if 0 <= k < n:
            j = site_at_x(k, xc, m, R, first_row_long)
            if j is not None:
                return (k, j)
    raise ValueError(f"no lattice site at x = W/2 near the middle row for m={m}, n={n}")


def site_above_between(k: int, j1: int, j2: int, m: int, n: int, first_row_long: bool = True,
                       R: float = 1.0) -> tuple[int, int]:
    """The site in row k + 1 that touches both (k, j1) and (k, j2) = (k, j1 + 1)."""
    x1, _ = site_position(k, j1, m, R, first_row_long)
    x2, _ = site_position(k, j2, m, R, first_row_long)
    j = site_at_x(k + 1, 0.5 * (x1 + x2), m, R, first_row_long)
    if j is None or k + 1 >= n:
        raise ValueError(f"no site in row {k + 1} touching both ({k}, {j1}) and ({k}, {j2})")
    return (k + 1, j)


def lattice_positions(m: int, n: int, vacancies=(), R: float = 1.0, first_row_long: bool = True):
    """Perfect-lattice centres with the vacancy sites removed.

    Returns ``(pos_n2, site_n2)``: positions (N, 2) float64 in units of R and the (k, j) address
    of each particle, N = sites - len(vacancies), in row-by-row order.
    """
    sites = all_sites(m, n, first_row_long)
    if len(vacancies):
        vac = np.array([(int(k), int(j)) for k, j in vacancies], dtype=np.int64).reshape(-1, 2)
        keep = ~(sites[:, None, :] == vac[None, :, :]).all(axis=2).any(axis=1)
        sites = sites[keep]
    k, j = sites[:, 0], sites[:, 1]
    long_row = (k % 2 == 0) == bool(first_row_long)
    pos = np.empty((len(sites), 2))
    # site_position's arithmetic, the same operations in the same order, for all sites at once
    pos[:, 0] = np.where(long_row, R + 2.0 * R * j, 2.0 * R + 2.0 * R * j)
    pos[:, 1] = R + k * SQRT3 * R
    return pos, sites
