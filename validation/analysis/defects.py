"""Topological defects of a packing: Delaunay coordination, 5/7 disclinations, dislocations.

The paper (Sec. "Fractionalization of vacancies", Fig. 2) reads a packing through the Delaunay
triangulation of the particle centres: an n-fold vertex carries the topological charge
q = (6 - n) pi / 3 (here ``q`` is stored in units of pi/3, an integer: +1 for a five-fold, -1 for a
seven-fold vertex), a dislocation is a bound 5-7 pair whose Burgers vector is perpendicular to the
5-7 bond, and the green dots of the figures are four-fold vertices on the walls.

Shapes (names carry them, as in ``sim``): ``pos_n2`` centres (N, 2) in units of R; ``simplex_t3``
triangles (T, 3) of vertex indices, counter-clockwise; ``edge_e2`` undirected edges (E, 2), i < j;
``*_i`` arrays are particle indices.

Rules (documented choices)
--------------------------
Cleaning.  The raw Delaunay triangulation covers the convex hull, so next to a wall whose rows
alternate long/short it holds flat "sliver" triangles (long row, short row, long row: edges
2R, 2R, 2 sqrt(3) R, a 120 degree apex) that are not bonds of the packing.  A hull triangle (one
with a side on the current outer boundary) is removed when that outer side is longer than
``max_edge_ratio`` (1.5) times the median Delaunay edge length, or when the angle facing it exceeds
``max_angle`` (150 degrees, flat).  Removal is repeated until nothing changes (removing one sliver
exposes the next).  Only the outer side of a hull triangle is judged, so the cleaning never eats
into a vacancy hole through a long interior edge.  For an affinely compressed lattice the side-wall
slivers are removed up to about 34 % strain (2 sqrt(3)(1 - eps) > 1.5 sqrt(1 + 3 (1 - eps)^2)).

Charge of a vertex (one formula for every vertex).  With ``n_t`` the number of triangles incident
to a vertex and ``phi`` the sum of their corner angles there (the angle the triangulation covers at
the vertex), the ideal number of triangles is round(phi / 60 deg) and
``q = round(phi / 60 deg) - n_t``.  Inside, phi = 360 deg and z = n_t, so q = 6 - z (the paper's
charge).  On the boundary phi is the interior angle of the boundary polygon: a straight wall row
(phi = 180) expects 3 triangles, a convex corner of the zig-zag side wall (120) 2, its re-entrant
short-row vertex (240) 4, a box corner (60 or 120) 1 or 2.  The perfect lattice in its box, also
affinely strained by small amounts, thus carries no charge anywhere.  Without rounding the charges
sum to zero exactly (sum phi = 180 deg T and sum n_t = 3 T), a discrete Gauss-Bonnet identity.

Four-fold boundary vertices (the paper's green dots) are reported separately, as the boundary
vertices with z = 4, and are not defects: in the perfect lattice they are every non-corner particle
of the floor and the piston rows (side-wall particles have z = 3 on a long row, z = 5 on a short
row, in the cleaned triangulation).

Burgers vector (FS/RH convention).  The circuit is the counter-clockwise boundary of the union of
the triangles incident to the 5-7 pair (``ring`` = 0) or to the vertices within ``ring`` Delaunay
steps of it.  The local triangular lattice is read from the circuit's bond-like edges (bond = their
mean length, orientation theta6 = arg(sum exp(6 i phi_e)) / 6); every circuit edge is mapped to the
nearest ideal lattice vector (``mapping="lattice"``, default) or to the nearest of the six bonds
(``mapping="bond"``: every Delaunay edge counts as one bond), and b = -(sum of the ideal vectors),
i.e. the vector from the finish to the start of the mapped circuit in the perfect crystal, for a
circuit right handed about the line direction +z (out of the page).  Equivalently b = the
counter-clockwise loop integral of du: the isotropic edge-dislocation field
u_x = b/(2 pi) [atan2(y, x) + ...] (Hirth & Lothe eq. 3-45) is found with Burgers vector +b.  The
5-fold vertex then sits on the compressed side (the end of the extra half-plane): b is the 7 -> 5
bond turned clockwise by about 90 degrees (the bond is a lattice direction, so within 30 degrees;
the paper says "perpendicular").  The two mappings agree on edges shorter than ~1.5 bonds; they
differ across an open hole, where a Delaunay edge spans two bonds: "lattice" counts it as two (an
unrelaxed vacancy's 5-7 pairs then carry b = 0, they are triangulation artefacts), "bond" as one
(each pair gets a +-60 degree bond and their sum is one horizontal bond, not 0).  A 5-7 pair with
b = 0 is still listed, with ``b_magnitude`` 0 and ``angle`` NaN.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import Delaunay, QhullError

MAX_EDGE_RATIO = 1.5  # hull side longer than this times the median edge: a sliver
MAX_ANGLE = math.radians(150.0)  # hull triangle whose angle facing the hull side exceeds this: flat
_NO_MATCH = 1.0e6  # cost of a forbidden assignment (far above any real edge length or jump)


@dataclass(frozen=True, eq=False)
class Triangulation:
    """Cleaned Delaunay triangulation: ``simplex_t3`` (T, 3) counter-clockwise, ``edge_e2`` (E, 2)
    with i < j, and per vertex ``z_n`` (neighbours), ``ntri_n`` (incident triangles), ``angle_n``
    (covered angle, rad), ``boundary_n`` (on the outer boundary or isolated)."""

    simplex_t3: np.ndarray
    edge_e2: np.ndarray
    z_n: np.ndarray
    ntri_n: np.ndarray
    angle_n: np.ndarray
    boundary_n: np.ndarray

    @property
    def excess_n(self) -> np.ndarray:
        """Unrounded charge (N,) float: covered angle / 60 deg - incident triangles.  Sums to 0;
        +-0.5 flags a boundary vertex shared by a triangle and a square cell (the square belt
        meeting a side wall), where the rounded ``q_n`` is +-1 by a hair."""
        return self.angle_n / (math.pi / 3.0) - self.ntri_n

    @property
    def q_n(self) -> np.ndarray:
        """Charge of every vertex in units of pi/3: round(angle / 60 deg) - incident triangles."""
        return np.rint(self.angle_n / (math.pi / 3.0)).astype(np.int64) - self.ntri_n


@dataclass(frozen=True, eq=False)
class Dislocation:
    """A bound 5-7 pair: indices ``i5`` (z = 5), ``i7`` (z = 7), ``position_2`` (midpoint, units of
    R), ``burgers_2`` (FS/RH, units of R), ``b_magnitude``, ``angle`` (of b from +x, rad, in
    (-pi, pi]) and ``glide_2`` (unit vector along b: the glide direction).  A pair whose circuit
    closes has b = 0, ``angle`` and ``glide_2`` NaN: not a dislocation (see
    ``Defects.with_burgers``)."""

    i5: int
    i7: int
    position_2: np.ndarray
    burgers_2: np.ndarray
    b_magnitude: float
    angle: float
    glide_2: np.ndarray


@dataclass(frozen=True, eq=False)
class Defects:
    """Everything :func:`find_defects` reads off one packing.

    Per particle: ``z_n`` coordination, ``q_n`` charge (units of pi/3), ``boundary_n`` (bool).
    Index arrays: ``fourfold_boundary_i`` (boundary vertices with z = 4, the paper's green dots, not
    defects), ``disclination_i`` / ``disclination_q`` (interior vertices with q != 0),
    ``boundary_defect_i`` / ``boundary_defect_q`` (boundary vertices with q != 0), ``unpaired_i``
    (interior disclinations in no dislocation).  ``dislocations`` the matched 5-7 pairs, and
    ``triangulation`` the cleaned triangulation they were read from.
    """

    z_n: np.ndarray
    q_n: np.ndarray
    boundary_n: np.ndarray
    fourfold_boundary_i: np.ndarray
    disclination_i: np.ndarray
    disclination_q: np.ndarray
    boundary_defect_i: np.ndarray
    boundary_defect_q: np.ndarray
    dislocations: tuple[Dislocation, ...]
    unpaired_i: np.ndarray
    triangulation: Triangulation

    @property
    def interior_charge(self) -> int:
        """Total charge of the interior vertices (units of pi/3)."""
        return int(self.disclination_q.sum())

    @property
    def with_burgers(self) -> tuple[Dislocation, ...]:
        """The 5-7 pairs with a non-zero Burgers vector: the dislocations proper.  Pairs with
        b = 0 are Delaunay artefacts: the split of an open vacancy hole, or of the cocircular
        square cells of a square belt."""
        return tuple(d for d in self.dislocations if d.b_magnitude > 0)

    @property
    def defect_free(self) -> bool:
        """No interior disclination and no boundary defect."""
        return self.disclination_i.size == 0 and self.boundary_defect_i.size == 0


def _check_positions(pos_n2, min_n: int = 3) -> np.ndarray:
    """pos_n2 as float64 (N, 2), N >= min_n, finite; else ValueError naming pos_n2."""
    pos = np.asarray(pos_n2, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] < min_n:
        raise ValueError(f"pos_n2 must have shape (N, 2) with N >= {min_n}, got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("pos_n2 must be finite")
    return pos


def _corner_geometry(p_t32: np.ndarray):
    """Side opposite each corner (length, (T, 3)) and the corner angle (rad, (T, 3))."""
    a = p_t32[:, [1, 2, 0]] - p_t32
    c = p_t32[:, [2, 0, 1]] - p_t32
    cross = np.abs(a[..., 0] * c[..., 1] - a[..., 1] * c[..., 0])
    angle = np.arctan2(cross, np.einsum("tkd,tkd->tk", a, c))
    side = np.linalg.norm(p_t32[:, [2, 0, 1]] - p_t32[:, [1, 2, 0]], axis=-1)
    return side, angle


def triangulate(pos_n2, max_edge_ratio: float = MAX_EDGE_RATIO,
                max_angle: float = MAX_ANGLE) -> Triangulation:
    """Delaunay triangulation of the centres ``pos_n2`` (N, 2) with hull slivers removed (module
    docstring, "Cleaning"), oriented counter-clockwise, with coordination and covered angles.

    >>> import numpy as np
    >>> t = triangulate(np.array([[0, 0], [2, 0], [1, 3 ** 0.5], [3, 3 ** 0.5]]))
    >>> t.z_n.tolist(), t.q_n.tolist()
    ([2, 3, 3, 2], [0, 0, 0, 0])
    """
    pos = _check_positions(pos_n2)
    if not max_edge_ratio > 1.0:
        raise ValueError(f"max_edge_ratio must be > 1, got {max_edge_ratio}")
    if not 0.0 < max_angle < math.pi:
        raise ValueError(f"max_angle must be in (0, pi) rad, got {max_angle}")
    try:
        tri = Delaunay(pos)
    except QhullError as err:
        raise ValueError(f"pos_n2 is degenerate for a Delaunay triangulation: {err}") from err
    simplex, nb = tri.simplices, tri.neighbors
    side, angle = _corner_geometry(pos[simplex])
    bad_side = (side > max_edge_ratio * np.median(side)) | (angle > max_angle)
    alive = np.ones(len(simplex), dtype=bool)
    while True:
        open_ = (nb < 0) | ~alive[nb]
        cut = alive & np.any(open_ & bad_side, axis=1)
        if not cut.any():
            break
        alive &= ~cut
    simplex, angle = simplex[alive], angle[alive]
    p = pos[simplex]
    area2 = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
             - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
    cw = area2 < 0
    simplex[cw] = simplex[cw][:, [0, 2, 1]]
    angle[cw] = angle[cw][:, [0, 2, 1]]
    n = len(pos)
    # int64: qhull's indices are int32, and i * n + j overflows it from n = 46 341 particles on
    und = np.sort(simplex[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1).astype(np.int64)
    key, count = np.unique(und[:, 0] * n + und[:, 1], return_counts=True)
    edge = np.stack([key // n, key % n], axis=1)
    z = np.bincount(edge.ravel(), minlength=n)
    ntri = np.bincount(simplex.ravel(), minlength=n)
    boundary = np.zeros(n, dtype=bool)
    boundary[edge[count == 1].ravel()] = True
    boundary |= ntri == 0
    covered = np.bincount(simplex.ravel(), weights=angle.ravel(), minlength=n)
    return Triangulation(simplex, edge, z, ntri, covered, boundary)


def _star(simplex_t3: np.ndarray, verts: np.ndarray, n: int) -> np.ndarray:
    """Indices of the triangles with a corner in ``verts``."""
    mark = np.zeros(n, dtype=bool)
    mark[verts] = True
    return np.flatnonzero(mark[simplex_t3].any(axis=1))


def _nearest_lattice_vector(vec_e2: np.ndarray, bond: float, theta: float) -> np.ndarray:
    """Nearest vector n1 a1 + n2 a2 of the triangular lattice a1 = bond e(theta), a2 = bond
    e(theta + 60 deg) to each row of ``vec_e2`` (E, 2): one of the four corners of the rhombic cell
    holding it (each equilateral half of the cell is covered by its corners' Voronoi cells)."""
    a1 = bond * np.array([math.cos(theta), math.sin(theta)])
    a2 = bond * np.array([math.cos(theta + math.pi / 3.0), math.sin(theta + math.pi / 3.0)])
    frac = vec_e2 @ np.linalg.inv(np.stack([a1, a2]))
    base = np.floor(frac)
    best = np.empty_like(vec_e2)
    dist = np.full(len(vec_e2), np.inf)
    for d1, d2 in ((0, 0), (1, 0), (0, 1), (1, 1)):
        cand = (base[:, :1] + d1) * a1 + (base[:, 1:] + d2) * a2
        dc = np.linalg.norm(vec_e2 - cand, axis=1)
        better = dc < dist
        best[better], dist[better] = cand[better], dc[better]
    return best


def burgers_vector(pos_n2, tri: Triangulation, verts, ring: int = 0,
                   mapping: str = "lattice") -> np.ndarray:
    """Burgers vector (2,), units of R, of the circuit around the vertices ``verts`` (module
    docstring, FS/RH): the counter-clockwise boundary of the triangles incident to ``verts``, grown
    by ``ring`` Delaunay steps.  The local lattice: ``bond`` = mean length of the bond-like circuit
    edges (shorter than 1.5 x their median) and orientation theta6 = arg(sum exp(6 i phi)) / 6 over
    them.  Each circuit edge is mapped to the nearest ideal vector, b = -(sum of the ideal
    vectors).  ``mapping="bond"``: the nearest of the six bonds (every Delaunay edge counts as one
    bond); ``mapping="lattice"`` (default): the nearest lattice vector n1 a1 + n2 a2, so an edge
    spanning a hole (two bonds long, or a second neighbour) is not miscounted as one bond; the two
    agree on every edge shorter than about 1.5 bonds.  A perfect lattice gives b = 0."""
    pos = _check_positions(pos_n2)
    if ring < 0:
        raise ValueError(f"ring must be >= 0, got {ring}")
    if mapping not in ("lattice", "bond"):
        raise ValueError(f"mapping must be 'lattice' or 'bond', got {mapping!r}")
    n = len(pos)
    verts = np.unique(np.asarray(verts, dtype=np.int64))
    s = tri.simplex_t3
    for _ in range(ring):
        verts = np.unique(s[_star(s, verts, n)])
    region = s[_star(s, verts, n)]
    a_d = region.ravel()
    b_d = region[:, [1, 2, 0]].ravel()
    outer = ~np.isin(a_d * n + b_d, b_d * n + a_d)
    vec = pos[b_d[outer]] - pos[a_d[outer]]
    length = np.linalg.norm(vec, axis=1)
    phi = np.arctan2(vec[:, 1], vec[:, 0])
    bondlike = length < 1.5 * np.median(length)
    theta6 = np.angle(np.exp(6j * phi[bondlike]).sum()) / 6.0
    bond = length[bondlike].mean()
    if mapping == "bond":
        k = np.rint((phi - theta6) / (math.pi / 3.0))
        ideal = bond * np.stack([np.cos(theta6 + k * math.pi / 3.0),
                                 np.sin(theta6 + k * math.pi / 3.0)], axis=1)
    else:
        ideal = _nearest_lattice_vector(vec, bond, theta6)
    return -ideal.sum(axis=0)


def pair_disclinations(pos_n2, tri: Triangulation, interior_q) -> list[tuple[int, int]]:
    """One-to-one matching of +1 (5-fold) to -1 (7-fold) vertices joined by an edge of ``tri``:
    the largest number of pairs, and among those the shortest total edge length (Hungarian on a
    cost = edge length, 1e6 for non-neighbours).  ``interior_q`` (N,) int charges, 0 where a vertex
    is to be ignored (the boundary).  Returns ``[(i5, i7), ...]``."""
    pos = _check_positions(pos_n2)
    interior_q = np.asarray(interior_q)
    if interior_q.shape != (len(pos),):
        raise ValueError(f"interior_q must have shape ({len(pos)},), got {interior_q.shape}")
    i5 = np.flatnonzero(interior_q == 1)
    i7 = np.flatnonzero(interior_q == -1)
    if i5.size == 0 or i7.size == 0:
        return []
    n = len(pos)
    col5 = np.full(n, -1)
    col5[i5] = np.arange(i5.size)
    col7 = np.full(n, -1)
    col7[i7] = np.arange(i7.size)
    cost = np.full((i5.size, i7.size), _NO_MATCH)
    e0, e1 = tri.edge_e2[:, 0], tri.edge_e2[:, 1]
    for a, b in ((e0, e1), (e1, e0)):
        ok = (col5[a] >= 0) & (col7[b] >= 0)
        cost[col5[a[ok]], col7[b[ok]]] = np.linalg.norm(pos[a[ok]] - pos[b[ok]], axis=1)
    row, col = linear_sum_assignment(cost)
    keep = cost[row, col] < _NO_MATCH
    return [(int(i5[r]), int(i7[c])) for r, c in zip(row[keep], col[keep])]


def find_defects(pos_n2, W: float, H: float, R: float = 1.0, ring: int = 0,
                 mapping: str = "lattice") -> Defects:
    """Disclinations, boundary defects, four-fold wall vertices and dislocations of a packing.

    ``pos_n2`` (N, 2) centres inside the box [0, W] x [0, H] (units of R).  Charges follow the
    paper's q = (6 - z) pi / 3 inside (stored in units of pi/3) and the covered-angle rule on the
    boundary (module docstring).  Interior 5- and 7-fold vertices joined by a Delaunay edge are
    paired one-to-one (maximum matching, then shortest total edge length); each pair is a
    :class:`Dislocation` with its FS/RH Burgers vector from a circuit ``ring`` steps wide.  Vertices
    with |q| >= 2 are never paired.  ``R`` is only the length unit of the box check (centres may
    not leave the box by more than 1e-9 R).  Walls far away make it work on a free patch.
    """
    pos = _check_positions(pos_n2)
    for name, v in (("W", W), ("H", H), ("R", R)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite length > 0, got {v}")
    tol = 1e-9 * R
    if (pos.min(axis=0) < -tol).any() or pos[:, 0].max() > W + tol or pos[:, 1].max() > H + tol:
        raise ValueError(f"pos_n2 must lie inside the box [0, W={W}] x [0, H={H}]")
    tri = triangulate(pos)
    q = tri.q_n
    interior_q = np.where(tri.boundary_n, 0, q)
    disc = np.flatnonzero(interior_q)
    bdef = np.flatnonzero(tri.boundary_n & (q != 0))
    dislocations = []
    paired = np.zeros(len(pos), dtype=bool)
    for a5, a7 in pair_disclinations(pos, tri, interior_q):
        b = burgers_vector(pos, tri, [a5, a7], ring=ring, mapping=mapping)
        mag = float(np.hypot(*b))
        if mag < 1e-9 * R:  # b is a sum of lattice vectors: either 0 or at least one bond
            b, mag = np.zeros(2), 0.0
        dislocations.append(Dislocation(
            i5=a5, i7=a7, position_2=0.5 * (pos[a5] + pos[a7]), burgers_2=b, b_magnitude=mag,
            angle=float(math.atan2(b[1], b[0])) if mag > 0 else math.nan,
            glide_2=b / mag if mag > 0 else np.full(2, np.nan)))
        paired[[a5, a7]] = True
    return Defects(
        z_n=tri.z_n, q_n=q, boundary_n=tri.boundary_n,
        fourfold_boundary_i=np.flatnonzero(tri.boundary_n & (tri.z_n == 4)),
        disclination_i=disc, disclination_q=q[disc],
        boundary_defect_i=bdef, boundary_defect_q=q[bdef],
        dislocations=tuple(dislocations), unpaired_i=disc[~paired[disc]], triangulation=tri)


def track_dislocations(previous: Sequence[Dislocation], current: Sequence[Dislocation],
                       max_jump: float, same_burgers: bool = False) -> list[tuple[int, int]]:
    """Follow dislocations from one step to the next: pairs ``(i_prev, i_curr)`` of indices into
    ``previous`` and ``current`` minimising the summed jump of ``position_2`` (Hungarian), each
    jump at most ``max_jump`` (units of R).  With ``same_burgers`` a match also needs
    b_prev . b_curr > 0 (glide conserves b).  Sorted by ``i_prev``; unmatched ones are left out.

    >>> import numpy as np
    >>> d = lambda x: Dislocation(0, 1, np.array([x, 0.0]), np.array([2.0, 0]), 2.0, 0.0,
    ...                           np.array([1.0, 0]))
    >>> track_dislocations([d(0.0), d(10.0)], [d(10.5), d(0.4), d(30.0)], max_jump=1.0)
    [(0, 1), (1, 0)]
    """
    if not (math.isfinite(max_jump) and max_jump > 0):
        raise ValueError(f"max_jump must be a finite length > 0, got {max_jump}")
    if len(previous) == 0 or len(current) == 0:
        return []
    p = np.array([d.position_2 for d in previous], dtype=np.float64)
    c = np.array([d.position_2 for d in current], dtype=np.float64)
    cost = np.linalg.norm(p[:, None, :] - c[None, :, :], axis=-1)
    forbid = cost > max_jump
    if same_burgers:
        bp = np.array([d.burgers_2 for d in previous])
        bc = np.array([d.burgers_2 for d in current])
        forbid |= bp @ bc.T <= 0
    cost = np.where(forbid, _NO_MATCH, cost)
    row, col = linear_sum_assignment(cost)
    return sorted((int(r), int(k)) for r, k in zip(row, col) if not forbid[r, k])
