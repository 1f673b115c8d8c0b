"""The jitted kernels of the factorizations and of the Newton loop (sim.linalg.band,
sim.minimizers.anderson, sim.minimizers.newton): the
blocked band Cholesky and its solve against dense linear algebra (any size, any half bandwidth,
the failing column of an indefinite matrix), the matrix-free product of a factor, Anderson
acceleration as GMRES on the chord iteration, and the line search's fused trial point against the
separate force-field calls."""
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import sim.linalg.factor as nw
from sim.forcefield import energy_forces, hessian_triplets
from sim.linalg.band import band_cholesky, band_order, band_solve
from sim.contact import Law
from sim.linalg.factor import Factor
from sim.neighbours import cell_list_pairs
from sim.minimizers.anderson import anderson_step, step_stats
from sim.minimizers.newton import trial_point
from validation.bench.suite.scaling import compressed_start


def _band(dense, kd):
    """Lower band storage abt[j, r] = A[j + r, j]."""
    n = dense.shape[0]
    abt = np.zeros((n, kd + 1))
    for j in range(n):
        for r in range(min(kd, n - 1 - j) + 1):
            abt[j, r] = dense[j + r, j]
    return abt


def _random_band_spd(n, kd, seed, margin=1.0):
    rng = np.random.default_rng(seed)
    a = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kd), i):
            a[i, j] = a[j, i] = rng.uniform(-1.0, 1.0)
    lam = np.linalg.eigvalsh(a)[0] if n else 0.0
    return a + (margin - lam) * np.eye(n)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 70), kd=st.integers(0, 30), seed=st.integers(0, 2**31 - 1))
def test_band_cholesky_is_the_dense_cholesky(n, kd, seed):
    """Every size (shorter than, equal to or a few columns past a panel of 8) and bandwidth
    (also kd >= n): L equals numpy's Cholesky factor to round-off and L L^T = A."""
    a = _random_band_spd(n, kd, seed)
    abt = _band(a, kd)
    assert band_cholesky(abt) == 0
    low = np.linalg.cholesky(a)
    assert np.max(np.abs(_band(low, kd) - abt)) <= 1e-12 * np.max(np.abs(low))
    for j in range(n):  # nothing written outside the band
        assert np.all(low[j + kd + 1:, j] == 0.0)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 60), kd=st.integers(1, 25), seed=st.integers(0, 2**31 - 1))
def test_band_cholesky_stops_where_lapack_does(n, kd, seed):
    """An indefinite band matrix: the same failing column as LAPACK's dpbtrf, its pivot <= 0."""
    a = _random_band_spd(n, kd, seed, margin=-0.5)  # lowest eigenvalue -0.5
    abt = _band(a, kd)
    info = band_cholesky(abt)
    _, info_lapack = scipy.linalg.lapack.dpbtrf(np.asfortranarray(_band(a, kd).T), lower=1)
    assert info == info_lapack > 0
    assert abt[info - 1, 0] <= 0.0


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 60), kd=st.integers(0, 25), seed=st.integers(0, 2**31 - 1))
def test_band_solve_inverts_the_permuted_matrix(n, kd, seed):
    """band_solve takes and returns vectors in the original order: with dof_map a permutation
    p (old -> new), it solves A' x = b for A'[i, j] = A[p[i], p[j]]."""
    rng = np.random.default_rng(seed)
    a = _random_band_spd(n, kd, seed)
    abt = _band(a, kd)
    band_cholesky(abt)
    p = rng.permutation(n)
    b = rng.standard_normal(n)
    x = band_solve(abt, p.astype(np.int64), b)
    a_orig = a[np.ix_(p, p)]
    assert np.allclose(a_orig @ x, b, rtol=0, atol=1e-10 * np.linalg.cond(a) * np.max(np.abs(b)))


@pytest.fixture(scope="module")
def hessian():
    sc, pos, H = compressed_start(8, 0.02)
    law = Law.from_scene(sc)
    i_p, j_p = cell_list_pairs(pos, sc.W, H, 2.3)
    trip = hessian_triplets(pos, i_p, j_p, sc.W, H, *law.args())
    return sc, law, pos, H, i_p, j_p, trip


@pytest.mark.parametrize("shift", [0.0, 0.3])
def test_matvec_is_the_assembled_matrix(hessian, shift, monkeypatch):
    """Factor.matvec (matrix-free on the banded path) equals matrix() @ v on both paths."""
    sc, law, pos, H, i_p, j_p, (r, c, v) = hessian
    vec = np.random.default_rng(1).standard_normal(2 * pos.shape[0])
    fac = Factor(r, c, v, vec.size, band_order(pos), shift=shift)
    assert fac.kind == "banded"
    ref = fac.matrix() @ vec
    assert np.allclose(fac.matvec(vec), ref, rtol=1e-13, atol=1e-13 * np.max(np.abs(ref)))
    monkeypatch.setattr(nw, "BANDED_MAX_KD", -1)
    fac_c = Factor(r, c, v, vec.size, band_order(pos), shift=shift, pairs=(i_p, j_p))
    assert fac_c.kind == "cholmod"
    assert np.allclose(fac_c.matvec(vec), ref, rtol=1e-13, atol=1e-13 * np.max(np.abs(ref)))


def test_anderson_is_gmres_on_the_chord_iteration():
    """A quadratic energy U = (x - x*)^T A (x - x*) / 2 in 2N = 4 dofs, chord operator C = diag(A):
    plain chord iterations converge linearly and slowly; Anderson (depth 2: a truncated GMRES on
    C^-1 A) falls far faster."""
    rng = np.random.default_rng(3)
    q = np.linalg.qr(rng.standard_normal((4, 4)))[0]
    a = q @ np.diag([1.0, 2.0, 5.0, 9.0]) @ q.T
    x_star = rng.standard_normal(4)
    c_inv = 1.0 / np.diag(a)

    def run(accelerate, n_steps=12):
        x = np.zeros(4)
        xh, gh, nh = np.empty((3, 4)), np.empty((3, 4)), 0
        errs = []
        for _ in range(n_steps):
            g = c_inv * (-(a @ (x - x_star)))
            d = anderson_step(xh, gh, nh, x.reshape(2, 2), g) if accelerate else (g, 0)
            d, nh = d
            x = x + d
            errs.append(np.linalg.norm(x - x_star))
        return errs

    plain, aa = run(False), run(True)
    assert plain[-1] > 1e-2 * plain[0]  # the chord alone is slow here (rate ~0.8 per step)
    assert aa[-1] < 1e-3 * plain[-1]  # Anderson: rate ~0.4 per step
    # the first step is the plain chord step (no history yet)
    assert aa[0] == pytest.approx(plain[0], rel=1e-15)


def test_anderson_on_two_dofs_is_exact_after_three_steps():
    """In 2 dofs, AA(2) = full GMRES: exact (to round-off) after at most 3 steps."""
    a = np.array([[3.0, 1.0], [1.0, 2.0]])
    x_star = np.array([0.7, -1.3])
    c_inv = np.array([0.5, 0.5])
    x = np.zeros(2)
    xh, gh, nh = np.empty((3, 2)), np.empty((3, 2)), 0
    for _ in range(3):
        g = c_inv * (-(a @ (x - x_star)))
        d, nh = anderson_step(xh, gh, nh, x.reshape(1, 2), g)
        x = x + d
    assert np.max(np.abs(x - x_star)) <= 1e-13


def test_anderson_falls_back_to_the_plain_step_on_dependent_history():
    """A history with zero differences (the same point twice): the step is g itself."""
    xh, gh = np.empty((3, 2)), np.empty((3, 2))
    x = np.array([[1.0, 2.0]])
    g = np.array([0.3, -0.1])
    d, nh = anderson_step(xh, gh, 0, x, g)
    d, nh = anderson_step(xh, gh, nh, x, g)
    assert nh == 2 and np.array_equal(d, g)


def test_trial_point_is_the_force_field_at_the_trial(hessian):
    """trial_point = energy_forces at pos + t d, max force = max |f_i|; it rebuilds the pair list
    exactly when a particle moved more than skin / 2 from the list's reference."""
    sc, law, pos, H, i_p, j_p, _ = hessian
    rng = np.random.default_rng(2)
    d = 1e-2 * rng.standard_normal(2 * pos.shape[0])
    trial, f_t = np.empty_like(pos), np.empty_like(pos)
    for t, skin in ((1.0, 0.3), (20.0, 0.3)):
        e, fm, rebuilt, i2, j2 = trial_point(pos, d, t, i_p, j_p, pos, skin, sc.W, H, *law.args(),
                                             trial, f_t)
        x = pos + t * d.reshape(-1, 2)
        assert np.array_equal(trial, x)
        assert rebuilt == bool(np.max(np.hypot(*(x - pos).T)) > skin / 2)
        ip, jp = cell_list_pairs(x, sc.W, H, 2 * law.R + skin)
        f_ref = np.empty_like(pos)
        e_ref = energy_forces(x, ip, jp, sc.W, H, *law.args(), f_ref)
        assert e == e_ref and np.array_equal(f_t, f_ref)
        assert fm == np.max(np.hypot(f_ref[:, 0], f_ref[:, 1]))
    md, slope = step_stats(d, f_ref)
    assert md == pytest.approx(np.max(np.hypot(d[0::2], d[1::2])), rel=1e-15)
    assert slope == pytest.approx(float(f_ref.ravel() @ d), rel=1e-12)


def test_anderson_refuses_a_depth_it_cannot_solve():
    """The normal equations are solved in closed form for depth 1 or 2 only."""
    with pytest.raises(ValueError, match="depth"):
        anderson_step(np.empty((4, 2)), np.empty((4, 2)), 0, np.zeros((1, 2)), np.ones(2))
