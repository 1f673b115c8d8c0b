"""Topological defects (validation.analysis.defects) and layers / square order (validation.analysis.order).

Every test states the configuration and what its topology must be: the perfect lattice in its box
has no defect; a planted Volterra edge dislocation is exactly one 5-7 pair with its Burgers vector;
a vacancy's disclinations are neutral and sit on its first shell; rows count the layers.
"""
import math

import numpy as np
import pytest

from sim.lattice import centre_site, site_position
from tests import tolerances as tol
from tests.reference import (affine_lattice, edge_dislocation_displacement, square_patch,
                             triangular_patch)
from validation.analysis.defects import (Dislocation, burgers_vector, find_defects, pair_disclinations,
                                track_dislocations, triangulate)
from validation.analysis.order import (bond_order, count_rows, rows_per_strip, square_belt,
                              square_cells_n)

LATTICES = [(20, 19), (8, 7), (5, 4), (6, 6)]
BIG_BOX = 100.0  # a free patch is shifted into the middle of a box this large (walls far away)


def _cross(u, v):
    """z component of u x v for 2-vectors (..., 2)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _angle_deg(u, v) -> float:
    """Unsigned angle between 2-vectors, degrees."""
    return math.degrees(abs(math.atan2(_cross(u, v), u @ v)))


# ----------------------------------------------------------------------------- perfect lattice
@pytest.mark.parametrize("m, n", LATTICES)
@pytest.mark.parametrize("first_row_long", [True, False])
@pytest.mark.parametrize("eps", [0.0, 0.01, 0.05])
def test_perfect_lattice_has_no_defect(m, n, first_row_long, eps):
    """The m x n lattice in its box, affinely compressed by eps in y: every interior vertex is
    six-fold, no boundary vertex carries charge, no dislocation, n rows and no square order."""
    pos, site, W, H = affine_lattice(m, n, eps, first_row_long=first_row_long)
    d = find_defects(pos, W, H)
    assert d.defect_free
    assert d.dislocations == () and d.unpaired_i.size == 0
    assert np.all(d.q_n == 0)
    assert np.all(d.z_n[~d.boundary_n] == 6)
    assert count_rows(pos) == n
    assert square_belt(pos).size == 0


@pytest.mark.parametrize("m, n", LATTICES)
@pytest.mark.parametrize("first_row_long", [True, False])
def test_fourfold_boundary_vertices_are_the_floor_and_piston_rows(m, n, first_row_long):
    """In the perfect lattice the z = 4 boundary vertices (the paper's green dots) are exactly the
    floor and piston rows without their two end particles; the side-wall particles are 3-fold
    (long row) or 5-fold (short row), the boundary rows' ends 2- or 3-fold."""
    pos, site, W, H = affine_lattice(m, n, 0.02, first_row_long=first_row_long)
    d = find_defects(pos, W, H)
    k, j = site[:, 0], site[:, 1]
    row_len = np.array([np.count_nonzero(k == kk) for kk in k])
    expected = np.flatnonzero(((k == 0) | (k == n - 1)) & (j > 0) & (j < row_len - 1))
    np.testing.assert_array_equal(d.fourfold_boundary_i, expected)
    side = (j == 0) & (k > 0) & (k < n - 1)
    assert set(d.z_n[side & (row_len == m)].tolist()) <= {3}
    assert set(d.z_n[side & (row_len == m - 1)].tolist()) <= {5}


def test_jittered_lattice_stays_defect_free():
    """A triangular lattice is not Delaunay-degenerate: a seeded uniform jitter of 0.1 R flips no
    bond, so find_defects still sees no charge anywhere (the boundary rule included)."""
    rng = np.random.default_rng(20240601)
    for m, n in [(20, 19), (8, 7)]:
        pos, _, W, H = affine_lattice(m, n, 0.03)
        pos = np.clip(pos + rng.uniform(-1, 1, pos.shape) * tol.JITTER_DEFECT_FREE, 0, [W, H])
        assert find_defects(pos, W, H).defect_free


def test_unrounded_charges_obey_gauss_bonnet():
    """Sum over all vertices of (covered angle / 60 deg - incident triangles) is 0 exactly for any
    triangulation (sum of angles = 180 deg per triangle, 3 corners per triangle); all cleaned
    triangles are counter-clockwise."""
    rng = np.random.default_rng(7)
    pos = rng.uniform(0, 30, (300, 2))
    t = triangulate(pos)
    total = np.sum(t.excess_n)
    assert abs(total) < tol.CHARGE_SUM_ATOL
    p = pos[t.simplex_t3]
    area2 = _cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(area2 > 0)


# ----------------------------------------------------------------------- planted dislocation
def _planted(angle_deg: float, sign: int, radius: float = 20.0):
    """Triangular patch (horizontal rows) with a Volterra edge dislocation of |b| = 2R along the
    lattice direction angle_deg (times sign), the core midway between the two rows parallel to b."""
    th = math.radians(angle_deg)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    core = rot @ np.array([0.5, math.sqrt(3) / 2])
    b = sign * 2.0 * np.array([math.cos(th), math.sin(th)])
    p = triangular_patch(radius)
    return p + edge_dislocation_displacement(p - core, b) + BIG_BOX / 2, core + BIG_BOX / 2, b


@pytest.mark.parametrize("angle_deg", [0.0, 60.0, 120.0, 240.0])
@pytest.mark.parametrize("sign", [1, -1])
def test_planted_edge_dislocation_is_one_5_7_pair_with_its_burgers_vector(angle_deg, sign):
    """A Volterra edge dislocation (isotropic field, b = +-2R along a lattice direction) in a free
    patch: exactly one 5-7 pair and no other disclination; it sits at the core; FS/RH b equals
    the planted b (|b| within 10 %, direction within 10 deg, so the sign follows b); the 5-fold
    vertex is on the extra-half-plane side: b is the 7 -> 5 bond turned clockwise, within 30 deg
    of 90."""
    pos, core, b = _planted(angle_deg, sign)
    d = find_defects(pos, BIG_BOX, BIG_BOX)
    assert len(d.dislocations) == 1
    assert d.disclination_i.size == 2 and d.unpaired_i.size == 0
    assert d.boundary_defect_i.size == 0
    (dis,) = d.dislocations
    assert d.with_burgers == d.dislocations
    assert np.linalg.norm(dis.position_2 - core) < tol.DISLOCATION_CORE_RADIUS
    assert dis.b_magnitude == pytest.approx(2.0, rel=tol.BURGERS_MAGNITUDE_RTOL)
    assert _angle_deg(dis.burgers_2, b) < tol.BURGERS_ANGLE_TOL_DEG
    np.testing.assert_allclose(dis.glide_2, dis.burgers_2 / dis.b_magnitude)
    assert dis.angle == pytest.approx(math.atan2(dis.burgers_2[1], dis.burgers_2[0]))
    bond75 = pos[dis.i5] - pos[dis.i7]
    assert _cross(bond75, dis.burgers_2) < 0
    assert abs(_angle_deg(bond75, dis.burgers_2) - 90.0) < 30.0


def test_burgers_vector_is_a_circuit_invariant():
    """The closure failure does not depend on the circuit: rings 0, 1, 2 around the planted pair
    and both edge mappings ('lattice', 'bond') give one and the same b; a circuit around any
    defect-free vertex of the patch closes (b = 0)."""
    pos, core, b = _planted(60.0, 1)
    d = find_defects(pos, BIG_BOX, BIG_BOX)
    (dis,) = d.dislocations
    t = d.triangulation
    pair = [dis.i5, dis.i7]
    for ring in (0, 1, 2):
        for mapping in ("lattice", "bond"):
            bb = burgers_vector(pos, t, pair, ring=ring, mapping=mapping)
            assert _angle_deg(bb, dis.burgers_2) < tol.BURGERS_ANGLE_TOL_DEG
            assert np.hypot(*bb) == pytest.approx(2.0, rel=tol.BURGERS_MAGNITUDE_RTOL)
    far = np.flatnonzero(~t.boundary_n & (np.linalg.norm(pos - core, axis=1) > 6.0))
    for v in far[:: max(1, far.size // 20)]:
        assert np.hypot(*burgers_vector(pos, t, [v], ring=1)) < 1e-9


@pytest.mark.parametrize("rotation_deg", [17.0, 41.0])
def test_burgers_vector_rotates_with_the_crystal(rotation_deg):
    """Rotating the whole planted configuration (crystal and dislocation) by an arbitrary angle
    rotates the found b by the same angle: the local lattice orientation is read from the bonds,
    not assumed horizontal."""
    pos, core, b = _planted(0.0, 1)
    th = math.radians(rotation_deg)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    centre = np.full(2, BIG_BOX / 2)
    turned = (pos - centre) @ rot.T + centre
    (dis,) = find_defects(turned, BIG_BOX, BIG_BOX).dislocations
    assert _angle_deg(dis.burgers_2, rot @ b) < tol.BURGERS_ANGLE_TOL_DEG
    assert np.linalg.norm(dis.position_2 - (rot @ (core - centre) + centre)) < (
        tol.DISLOCATION_CORE_RADIUS)


def test_pairing_is_a_maximum_matching_over_delaunay_edges():
    """Charges planted on a patch: a chain 5-7-5-7 of neighbours whose middle bond is the
    shortest must still give two pairs (a greedy shortest-first pairing would give one), and a
    lone 5 and a lone 7 far apart stay unpaired."""
    pos = triangular_patch(12.0) + BIG_BOX / 2
    t = triangulate(pos)
    row = np.flatnonzero(np.abs(pos[:, 1] - BIG_BOX / 2) < 1e-9)
    row = row[np.argsort(pos[row, 0])]
    a, b, c, d = row[2:6]
    pos[c, 0] -= 0.1  # b-c the shortest of the three chain edges
    q = np.zeros(len(pos), dtype=np.int64)
    q[[a, c]], q[[b, d]] = 1, -1
    lone5, lone7 = np.argmin(pos[:, 1]), np.argmax(pos[:, 1])
    q[lone5], q[lone7] = 1, -1
    pairs = pair_disclinations(pos, t, q)
    assert sorted(pairs) == sorted([(int(a), int(b)), (int(c), int(d))])


# ------------------------------------------------------------------------------------ vacancy
@pytest.mark.parametrize("m, n", [(8, 7), (20, 19)])
def test_affine_vacancy_is_neutral_and_local(m, n):
    """The centre vacancy of the lattice compressed affinely by 1 % in y (the 1 % lifts the
    cocircular degeneracy of the hexagonal hole): find_defects sees two 5-7 pairs on the hole's
    first shell (the Delaunay split of the hole), total interior charge 0, no boundary defect.
    Unrelaxed, every Delaunay edge is still a lattice vector, so with the 'lattice' mapping both
    pairs carry b = 0: they are not dislocations yet.  The 'bond' mapping counts the two-bond edge
    across the hole as one bond, and its two b's add up to one horizontal bond instead of 0."""
    k, j = centre_site(m, n)
    pos, _, W, H = affine_lattice(m, n, 0.01, vacancies=[(k, j)])
    centre = np.array(site_position(k, j, m)) * [1.0, 0.99]
    d = find_defects(pos, W, H)
    assert d.interior_charge == 0
    assert d.boundary_defect_i.size == 0
    assert d.disclination_i.size > 0
    dist = np.linalg.norm(pos[d.disclination_i] - centre, axis=1)
    assert np.all(dist < tol.VACANCY_DEFECT_RADIUS)
    assert sorted(d.disclination_q.tolist()) == [-1, -1, 1, 1]
    assert len(d.dislocations) == 2
    assert all(dis.b_magnitude == 0.0 for dis in d.dislocations) and d.with_burgers == ()
    as_bonds = find_defects(pos, W, H, mapping="bond").dislocations
    total = sum(dis.burgers_2 for dis in as_bonds)
    assert np.hypot(*total) == pytest.approx(2.0, rel=tol.BURGERS_MAGNITUDE_RTOL)
    assert _angle_deg(total, np.array([1.0, 0.0])) < tol.BURGERS_ANGLE_TOL_DEG


# ------------------------------------------------------------------------------- square order
def test_square_order_in_a_square_patch_and_not_in_a_triangular_one():
    """A square lattice: psi4 = 1, psi6 = 0 inside; every particle is the corner of 4 square cells
    inside, 2 on an edge, 1 at a corner, so all are in the square belt.  A triangular patch:
    psi6 = 1, psi4 = 0 inside and no square cell anywhere."""
    sq = square_patch(12)
    psi4, psi6, nnb = bond_order(sq)
    inner = np.all((sq > 1.0) & (sq < 2.0 * 11 - 1.0), axis=1)
    np.testing.assert_allclose(psi4[inner], 1.0, atol=tol.BOND_ORDER_ATOL)
    np.testing.assert_allclose(psi6[inner], 0.0, atol=tol.BOND_ORDER_ATOL)
    assert np.all(nnb[inner] == 4)
    on_edge = np.sum((sq == 0.0) | (sq == 22.0), axis=1)
    np.testing.assert_array_equal(square_cells_n(sq), np.array([4, 2, 1])[on_edge])
    np.testing.assert_array_equal(square_belt(sq), np.arange(len(sq)))
    tr = triangular_patch(16.0)
    psi4, psi6, nnb = bond_order(tr)
    inner = np.hypot(tr[:, 0], tr[:, 1]) < 12.0
    np.testing.assert_allclose(psi6[inner], 1.0, atol=tol.BOND_ORDER_ATOL)
    np.testing.assert_allclose(psi4[inner], 0.0, atol=tol.BOND_ORDER_ATOL)
    assert np.all(square_cells_n(tr) == 0)


def test_square_belt_is_the_band_of_square_cells_in_a_triangular_lattice():
    """Rows 4..7 stacked square (no half-spacing shift, row spacing 2R) between triangular blocks
    (alternating shift, spacing sqrt(3) R), as the relaxed vacancy's belt after the layering
    transition: the belt is exactly rows 4..7, although rows 4 and 7 have only two square bonds of
    five (psi4 < psi6 there)."""
    shift_r = [r % 2 for r in range(5)] + [0, 0, 0] + [(r - 7) % 2 for r in range(8, 13)]
    rows, y = [], 0.0
    for r, shift in enumerate(shift_r):
        if r:
            y += 2.0 if shift == shift_r[r - 1] else math.sqrt(3)
        rows.append(np.stack([2.0 * np.arange(10) + shift, np.full(10, y)], axis=1))
    pos = np.concatenate(rows)
    row_n = np.repeat(np.arange(len(rows)), 10)
    np.testing.assert_array_equal(square_belt(pos), np.flatnonzero((row_n >= 4) & (row_n <= 7)))
    psi4, psi6, _ = bond_order(pos)
    inner = (row_n == 4) & (pos[:, 0] > 1) & (pos[:, 0] < 17)
    assert np.all(psi4[inner] < psi6[inner])


# ------------------------------------------------------------------------------------- rows
@pytest.mark.parametrize("m, n", LATTICES)
@pytest.mark.parametrize("first_row_long", [True, False])
@pytest.mark.parametrize("eps", [0.0, 0.06, 0.15])
def test_count_rows_exact_and_drops_by_one(m, n, first_row_long, eps):
    """n rows for the m x n lattice at strains up to 15 %; the (n - 1)-row lattice in the same box
    height has n - 1 (the layering transition 19 -> 18 is one row fewer at the same H)."""
    pos, _, W, H = affine_lattice(m, n, eps, first_row_long=first_row_long)
    assert count_rows(pos) == n
    fewer, _, _, H1 = affine_lattice(m, n - 1, 0.0, first_row_long=first_row_long)
    fewer[:, 1] *= H / H1
    assert count_rows(fewer) == n - 1


def test_rows_mid_transition_show_both_counts():
    """Left part of the box with 19 rows, right part with 18 at the same height: rows_per_strip
    reads 19 on the left and 18 on the right; count_rows gives the majority."""
    left, _, W, H = affine_lattice(20, 19, 0.05)
    right, _, _, H1 = affine_lattice(20, 18, 0.0)
    right[:, 1] *= H / H1
    pos = np.concatenate([left[left[:, 0] < 24.5], right[right[:, 0] > 25.5]])
    strips = rows_per_strip(pos)
    x_edges = np.linspace(pos[:, 0].min(), pos[:, 0].max(), strips.size + 1)
    assert np.all(strips[x_edges[1:] < 24.5] == 19)
    assert np.all(strips[x_edges[:-1] > 25.5] == 18)
    assert count_rows(pos) == 19


# ---------------------------------------------------------------------------------- tracking
def _dislocation(x, y, bx=2.0, by=0.0) -> Dislocation:
    b = np.array([bx, by])
    return Dislocation(0, 1, np.array([x, y]), b, float(np.hypot(bx, by)),
                       math.atan2(by, bx), b / np.hypot(bx, by))


def test_tracking_matches_a_shifted_set_to_itself():
    """Dislocations 5 R or more apart, shifted by 0.7 R and shuffled: each is matched to its own
    shifted copy; a max_jump below the shift matches none; same_burgers refuses a flipped b."""
    rng = np.random.default_rng(3)
    xy = np.stack(np.meshgrid(np.arange(4) * 6.0, np.arange(3) * 5.0), -1).reshape(-1, 2)
    prev = [_dislocation(x, y) for x, y in xy]
    perm = rng.permutation(len(xy))
    shift = 0.7 * np.array([math.cos(1.0), math.sin(1.0)])
    curr = [_dislocation(*(xy[p] + shift)) for p in perm]
    matches = track_dislocations(prev, curr, max_jump=1.0)
    assert matches == sorted((int(p), c) for c, p in enumerate(perm))
    assert track_dislocations(prev, curr, max_jump=0.5) == []
    flipped = [_dislocation(*(xy[p] + shift), bx=-2.0) for p in perm]
    assert track_dislocations(prev, flipped, max_jump=1.0, same_burgers=True) == []
    assert len(track_dislocations(prev, flipped, max_jump=1.0)) == len(prev)


# ----------------------------------------------------------------------------- bad arguments
def test_bad_arguments_raise():
    pos, _, W, H = affine_lattice(8, 7)
    with pytest.raises(ValueError, match="pos_n2"):
        find_defects(pos[:, :1], W, H)
    with pytest.raises(ValueError, match="pos_n2"):
        find_defects(pos + [W, 0], W, H)
    with pytest.raises(ValueError, match="H"):
        find_defects(pos, W, -1.0)
    with pytest.raises(ValueError, match="max_jump"):
        track_dislocations([], [], max_jump=0.0)
    with pytest.raises(ValueError, match="mapping"):
        burgers_vector(pos, triangulate(pos), [0], mapping="nearest")
    with pytest.raises(ValueError, match="degenerate"):
        triangulate(np.stack([np.arange(5.0), np.zeros(5)], axis=1))
    with pytest.raises(ValueError, match="r_cut"):
        bond_order(pos, r_cut=-1.0)


def test_triangulation_of_more_particles_than_int32_edge_keys_hold():
    """Edges are keyed i * N + j: with qhull's int32 indices that overflowed from N = 46 341 on
    (the m = 317 size scan failed in np.bincount on negative indices). A perfect triangular patch
    of 47 000 points: every interior point has 6 neighbours, no edge index is negative."""
    from sim.lattice import all_sites, site_position
    m, n = 236, 200
    pos = np.array([site_position(k, j, m) for k, j in all_sites(m, n)], dtype=float)
    assert len(pos) > 46_341
    t = triangulate(pos)
    assert t.edge_e2.min() >= 0 and t.edge_e2.max() < len(pos)
    interior = ~t.boundary_n
    assert interior.sum() > 0.95 * len(pos) and np.all(t.z_n[interior] == 6)
