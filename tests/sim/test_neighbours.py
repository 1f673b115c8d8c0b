"""sim.neighbours: the O(N) cell list equals the O(N^2) search, and the Verlet rebuild criterion."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from sim.lattice import box_width, lattice_positions, row_length, stress_free_height
from sim.neighbours import all_pairs, cell_list_pairs, needs_rebuild
from tests.tolerances import LATTICE_CONTACT_REL

SETTINGS = settings(max_examples=80, deadline=None, derandomize=True)


@st.composite
def boxed_points(draw):
    """A box (W, H), a cut-off, and N points, some of them outside the box (up to 2 rcut away)."""
    W = draw(st.floats(0.3, 15.0))
    H = draw(st.floats(0.3, 15.0))
    rcut = draw(st.floats(0.05, 6.0))
    n = draw(st.integers(0, 60))
    seed = draw(st.integers(0, 2 ** 32 - 1))
    rng = np.random.default_rng(seed)
    out = 2.0 * rcut * draw(st.sampled_from([0.0, 0.1, 1.0]))
    pos = np.column_stack([rng.uniform(-out, W + out, n), rng.uniform(-out, H + out, n)])
    if n >= 2 and draw(st.booleans()):  # two coincident centres
        pos[1] = pos[0]
    return pos, W, H, rcut


def _numpy_pairs(pos_n2, rcut):
    """Pairs i < j closer than rcut, by numpy broadcasting (independent of sim.neighbours)."""
    d = np.hypot(*(pos_n2[None, :, :] - pos_n2[:, None, :]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(d < rcut, k=1))
    return i, j


@SETTINGS
@given(boxed_points())
def test_cell_list_equals_all_pairs(case):
    """The cell list finds exactly the pairs of the double loop, in the same (i, then j) order,
    also for centres outside the box (clamped into edge cells)."""
    pos, W, H, rcut = case
    i_c, j_c = cell_list_pairs(pos, W, H, rcut)
    i_a, j_a = all_pairs(pos, rcut)
    assert i_c.dtype == np.int64 and j_c.dtype == np.int64
    np.testing.assert_array_equal(i_c, i_a)
    np.testing.assert_array_equal(j_c, j_a)


@SETTINGS
@given(boxed_points())
def test_all_pairs_is_sorted_and_matches_numpy(case):
    """all_pairs: i < j, lexicographically sorted, and the same set as a numpy distance matrix."""
    pos, _, _, rcut = case
    i_a, j_a = all_pairs(pos, rcut)
    assert np.all(i_a < j_a)
    key = i_a * (len(pos) + 1) + j_a
    assert np.all(np.diff(key) > 0)
    i_n, j_n = _numpy_pairs(pos, rcut)
    np.testing.assert_array_equal(i_a, i_n)
    np.testing.assert_array_equal(j_a, j_n)


def test_cut_off_is_strict():
    """distance < rcut: a pair exactly at rcut is not listed, one just inside is."""
    pos = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.9999999]])
    for i_p, j_p in (cell_list_pairs(pos, 4.0, 4.0, 2.0), all_pairs(pos, 2.0)):
        assert list(zip(i_p.tolist(), j_p.tolist())) == [(0, 2)]


@pytest.mark.parametrize("W, H, rcut", [(1e6, 1e6, 1e-3), (1e300, 2.0, 1e-100), (2.0, 1e12, 1e-9)])
def test_cell_count_is_bounded(W, H, rcut):
    """A huge box or a tiny cut-off (10^18 cells of width rcut) still works: the grid is capped
    at 4N + 64 cells (wider cells stay exact), and the result equals the double loop."""
    pos = np.random.default_rng(3).uniform(0.0, 1.0, (50, 2)) * [min(W, 10.0), min(H, 10.0)]
    pos[1] = pos[0] + [0.5 * rcut, 0.0]
    got, want = cell_list_pairs(pos, W, H, rcut), all_pairs(pos, rcut)
    assert len(want[0]) >= 1
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("rcut", [0.1, 0.25, 1.0 / 3.0, 2.0])
def test_pairs_straddling_cell_boundaries_at_rcut(rcut):
    """Points on a row spaced rcut (1 - 2 ulp-ish) apart, so that pairs sit a hair inside the
    cut-off right across cell boundaries of a box that is a whole number of rcut wide: the cell
    list still finds exactly the double loop's pairs."""
    k = np.arange(40)
    for shrink in (1.0 - 4e-16, 1.0 - 1e-15, 1.0):
        pos = np.column_stack([k * rcut * shrink, np.full(k.size, 0.5)])
        got, want = cell_list_pairs(pos, 40 * rcut, 1.0, rcut), all_pairs(pos, rcut)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("m, n", [(20, 19), (6, 5), (5, 6)])
def test_lattice_contact_count(m, n):
    """Perfect lattice: the pairs at 2R are the horizontal neighbours, sum_k (len_k - 1), plus
    2 (m - 1) diagonal contacts between each two consecutive rows."""
    pos, _ = lattice_positions(m, n)
    i_p, _ = cell_list_pairs(pos, box_width(m), stress_free_height(n), 2.0 * (1.0 + LATTICE_CONTACT_REL))
    expected = sum(row_length(k, m) - 1 for k in range(n)) + (n - 1) * 2 * (m - 1)
    assert len(i_p) == expected


def test_needs_rebuild_threshold():
    """Rebuild exactly when the largest displacement exceeds skin / 2 (one particle moving is enough)."""
    ref = np.zeros((5, 2))
    pos = ref.copy()
    pos[3] = [0.3, 0.4]  # moved 0.5
    assert not needs_rebuild(pos, ref, 1.0)  # 0.5 is not more than 1.0 / 2
    assert needs_rebuild(pos, ref, 0.999)
    assert not needs_rebuild(ref, ref, 0.0)
    pos[0, 0] = math.nan
    assert needs_rebuild(pos, ref, 1e6)  # a broken state always rebuilds (and the build then raises)


@pytest.mark.parametrize("call, name", [
    (lambda: cell_list_pairs(np.zeros((3, 2)), 1.0, 1.0, 0.0), "rcut"),
    (lambda: cell_list_pairs(np.zeros((3, 2)), 1.0, 1.0, math.nan), "rcut"),
    (lambda: cell_list_pairs(np.zeros((3, 2)), 0.0, 1.0, 1.0), "W"),
    (lambda: cell_list_pairs(np.zeros((3, 2)), 1.0, -1.0, 1.0), "H"),
    (lambda: cell_list_pairs(np.full((3, 2), math.inf), 1.0, 1.0, 1.0), "pos_n2"),
    (lambda: cell_list_pairs(np.zeros((3, 3)), 1.0, 1.0, 1.0), "pos_n2"),
    (lambda: all_pairs(np.array([[0.0, math.nan]]), 1.0), "pos_n2"),
    (lambda: needs_rebuild(np.zeros((3, 2)), np.zeros((4, 2)), 1.0), "pos_n2"),
    (lambda: needs_rebuild(np.zeros((3, 2)), np.zeros((3, 2)), -1.0), "skin"),
])
def test_bad_arguments_raise(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@njit
def _jitted_verlet_step(pos_n2, pos_ref_n2, W, H, rcut, skin):
    """A minimizer-like caller: rebuild the list inside jitted code when the skin is used up."""
    i_p, j_p = cell_list_pairs(pos_ref_n2, W, H, rcut)
    if needs_rebuild(pos_n2, pos_ref_n2, skin):
        i_p, j_p = cell_list_pairs(pos_n2, W, H, rcut)
    return i_p.shape[0]


def test_callable_from_jitted_code():
    """cell_list_pairs and needs_rebuild compose inside @njit code (how the minimizers use them)."""
    ref = np.array([[1.0, 1.0], [3.5, 1.0]])
    moved = np.array([[1.0, 1.0], [3.0, 1.0]])  # moved 0.5 > skin / 2: rebuild finds the new pair
    assert _jitted_verlet_step(moved, ref, 5.0, 5.0, 2.2, 0.2) == 1
    assert _jitted_verlet_step(ref, ref, 5.0, 5.0, 2.2, 0.2) == 0


@SETTINGS
@given(m=st.integers(2, 30), n=st.integers(1, 30), first=st.booleans(), R=st.floats(0.25, 4.0),
       n_vac=st.integers(0, 4), seed=st.integers(0, 2 ** 32 - 1))
def test_lattice_positions_are_site_position_of_every_kept_site(m, n, first, R, n_vac, seed):
    """The vectorized lattice is the one the SCENE.md formulas give site by site, bit for bit, in
    row-by-row order, without the vacancy sites (some of them out of range, some repeated)."""
    from sim.lattice import site_position
    rng = np.random.default_rng(seed)
    vac = [(int(rng.integers(-1, n + 1)), int(rng.integers(-1, m + 1))) for _ in range(n_vac)]
    vac += vac[:1]
    pos, sites = lattice_positions(m, n, vac, R, first)
    ref = [(k, j) for k in range(n) for j in range(row_length(k, m, first)) if (k, j) not in set(vac)]
    assert sites.dtype == np.int64 and sites.shape == (len(ref), 2)
    assert [tuple(s) for s in sites.tolist()] == ref
    want = np.array([site_position(k, j, m, R, first) for k, j in ref]).reshape(-1, 2)
    assert np.array_equal(pos, want)
