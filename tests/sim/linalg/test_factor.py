"""sim.linalg.factor: the three factorization paths (banded Cholesky, sparse supernodal Cholesky, sparse
LDL^T) give the same solves, the same certificate and (LDL^T) the true inertia; the band order is
a pure renumbering (the identity on the lattice as built)."""
import numpy as np
import pytest

import sim.linalg.factor as nw
from sim.linalg.band import band_order
from sim.contact import Law
from sim.linalg.factor import Factor, factorize, factorize_shifted, hessian
from sim.linalg.sparsity import PatternCache
from sim.forcefield import hessian_triplets
from sim.lattice import lattice_positions
from sim.minimizers.minimize import relax
from sim.neighbours import cell_list_pairs
from sim.scene import named_scene
from tests.reference import jittered_start


@pytest.fixture(scope="module")
def minimum():
    """A relaxed m = 8 one-point state at 3 %: its Hessian (rows, cols, vals), dense, positions."""
    s = named_scene("one-point", m=8)
    law = Law.from_scene(s)
    pos, H = jittered_start(s, 0.03, 1e-3, seed=5)
    r = relax(pos, s.W, H, law, method="newton", tol_abs=1e-11)
    assert r.converged
    i_p, j_p = cell_list_pairs(r.pos_n2, s.W, H, 2.3)
    trip = hessian_triplets(r.pos_n2, i_p, j_p, s.W, H, *law.args())
    n = 2 * r.pos_n2.shape[0]
    dense = np.zeros((n, n))
    np.add.at(dense, (trip[0], trip[1]), trip[2])
    return s, law, r.pos_n2, H, trip, dense


def _sparse(monkeypatch):
    monkeypatch.setattr(nw, "BANDED_MAX_KD", -1)


@pytest.mark.parametrize("path", ["banded", "cholmod", "ldl"])
def test_solve_matches_dense(minimum, path, monkeypatch):
    s, law, pos, H, (r, c, v), dense = minimum
    if path == "cholmod":
        _sparse(monkeypatch)
    fac = Factor(r, c, v, dense.shape[0], band_order(pos, s.R), inertia=path == "ldl")
    assert fac.kind == path and fac.positive_definite and fac.n_negative == 0
    b = np.random.default_rng(0).standard_normal(dense.shape[0])
    x = fac.solve(b)
    assert np.max(np.abs(dense @ x - b)) <= 1e-9 * np.max(np.abs(b)) * np.linalg.cond(dense) ** 0.5


@pytest.mark.parametrize("path", ["banded", "cholmod", "ldl"])
def test_inertia_of_a_shifted_hessian(minimum, path, monkeypatch):
    """H - sigma I with sigma between two eigenvalues: never positive definite; the LDL^T path
    counts exactly the eigenvalues below sigma (Sylvester)."""
    s, law, pos, H, (r, c, v), dense = minimum
    if path == "cholmod":
        _sparse(monkeypatch)
    lam = np.linalg.eigvalsh(dense)
    for k in (1, 3):
        sigma = 0.5 * (lam[k - 1] + lam[k])
        n = dense.shape[0]
        diag = np.arange(n)
        fac = Factor(np.concatenate([r, diag]), np.concatenate([c, diag]),
                     np.concatenate([v, np.full(n, -sigma)]), n, band_order(pos, s.R),
                     inertia=path == "ldl")
        assert not fac.positive_definite
        assert fac.n_negative == (k if path == "ldl" else -1)
        # the same through the shift argument
        fac2 = Factor(r, c, v, n, band_order(pos, s.R), shift=-sigma, inertia=path == "ldl")
        assert not fac2.positive_definite
        assert fac2.n_negative == fac.n_negative


def test_shift_ladder_is_levenberg(minimum, monkeypatch):
    """factorize_shifted on an indefinite Hessian returns the first shift of its ladder that is
    positive definite: sigma > -lambda_min, and sigma / 4 would not have been."""
    s, law, pos, H, (r, c, v), dense = minimum
    lam_min = np.linalg.eigvalsh(dense)[0]
    # make it indefinite by moving off the minimum along a random direction far enough
    rng = np.random.default_rng(2)
    bad = pos + 0.3 * rng.uniform(-1, 1, pos.shape)
    i_p, j_p = cell_list_pairs(bad, s.W, H, 2.3)
    rb, cb, vb = hessian_triplets(bad, i_p, j_p, s.W, H, *law.args())
    n = dense.shape[0]
    d_bad = np.zeros((n, n))
    np.add.at(d_bad, (rb, cb), vb)
    lo = np.linalg.eigvalsh(d_bad)[0]
    assert lo < 0 < lam_min
    fac, sigma = factorize_shifted(bad, i_p, j_p, s.W, H, *law.args())
    assert fac is not None and fac.positive_definite
    assert sigma > -lo and sigma / 4.0 <= -lo * (1 + 1e-9) + 1e-6 * np.max(np.abs(vb))


def test_band_order_is_identity_on_the_built_lattice():
    pos, _ = lattice_positions(20, 19, [(9, 9)])
    pos = pos + 1e-6 * np.random.default_rng(0).uniform(-1, 1, pos.shape)
    assert np.array_equal(band_order(pos, 1.0), np.arange(2 * pos.shape[0]))


def test_band_order_undoes_a_shuffle(minimum):
    """Particles listed in random order: the band order brings the half bandwidth back to the
    row-major one, and the factor's solve is the same up to round-off (renumbering only)."""
    s, law, pos, H, (r, c, v), dense = minimum
    rng = np.random.default_rng(1)
    perm = rng.permutation(pos.shape[0])
    pos_s = pos[perm]
    i_p, j_p = cell_list_pairs(pos_s, s.W, H, 2.3)
    fac_s = factorize(pos_s, i_p, j_p, s.W, H, *law.args())
    fac = factorize(pos, *cell_list_pairs(pos, s.W, H, 2.3), s.W, H, *law.args())
    assert fac_s.kd == fac.kd
    b = rng.standard_normal(2 * pos.shape[0])
    dof = np.stack([2 * perm, 2 * perm + 1], axis=1).ravel()
    x_s = fac_s.solve(b[dof])
    x = fac.solve(b)
    assert np.max(np.abs(x_s - x[dof])) <= 1e-9 * np.max(np.abs(x))


def test_live_sparse_factors_of_one_pattern_stay_independent(minimum, monkeypatch):
    """CHOLMOD writes a numeric factor into its symbolic analysis, which the sparse path reuses
    while the contact network is the same: factors alive at the same time (a chord operator and a
    new factorization) must each keep their own matrix, and a reused analysis must give the same
    solve, bit for bit, as a fresh one."""
    s, law, pos, H, (r, c, v), dense = minimum
    _sparse(monkeypatch)
    n = dense.shape[0]
    b = np.random.default_rng(3).standard_normal(n)
    fresh = Factor(r, c, v, n, shift=0.5).solve(b)
    patterns = nw.PatternCache()
    facs = [Factor(r, c, v, n, shift=sig, patterns=patterns)
            for sig in (0.0, 0.5, 2.0, 8.0, 0.5)]  # > pool size
    assert all(f.kind == "cholmod" and f.positive_definite for f in facs)
    for f, sig in zip(facs, (0.0, 0.5, 2.0, 8.0, 0.5)):
        x = f.solve(b)
        assert np.max(np.abs((dense + sig * np.eye(n)) @ x - b)) <= 1e-10 * np.max(np.abs(b)) * \
            np.linalg.cond(dense)
    assert np.array_equal(facs[1].solve(b), fresh) and np.array_equal(facs[4].solve(b), fresh)
    del facs
    assert np.array_equal(Factor(r, c, v, n, shift=0.5, patterns=patterns).solve(b),
                          fresh)  # a freed slot reused


def test_sparse_paths_agree_with_banded_on_the_shift_ladder(minimum, monkeypatch):
    """factorize_shifted picks the same shift on the banded and the supernodal path."""
    s, law, pos, H, (r, c, v), dense = minimum
    bad = pos + 0.3 * np.random.default_rng(2).uniform(-1, 1, pos.shape)
    i_p, j_p = cell_list_pairs(bad, s.W, H, 2.3)
    fac_b, sig_b = factorize_shifted(bad, i_p, j_p, s.W, H, *law.args())
    _sparse(monkeypatch)
    fac_c, sig_c = factorize_shifted(bad, i_p, j_p, s.W, H, *law.args())
    assert fac_b.kind == "banded" and fac_c.kind == "cholmod"
    assert sig_b == sig_c
    b = np.random.default_rng(4).standard_normal(dense.shape[0])
    x_b, x_c = fac_b.solve(b), fac_c.solve(b)
    assert np.max(np.abs(x_b - x_c)) <= 1e-8 * np.max(np.abs(x_b))


def test_sparse_factor_follows_its_pair_list(minimum, monkeypatch):
    """Why the checkpoint keeps the chord operator's pair list: on the sparse path the ordering
    and supernodes follow the pattern of the pair list, so the same Hessian factorized on a
    longer list (more pairs out of contact) solves the same to round-off, but not bit for bit;
    on the same list it is bit for bit the same."""
    s, law, pos, H, (r, c, v), dense = minimum
    _sparse(monkeypatch)
    short = cell_list_pairs(pos, s.W, H, 2.3)
    long_ = cell_list_pairs(pos, s.W, H, 4.5)
    b = np.random.default_rng(5).standard_normal(dense.shape[0])
    x1 = factorize(pos, *short, s.W, H, *law.args()).solve(b)
    x2 = factorize(pos, *long_, s.W, H, *law.args()).solve(b)
    x3 = factorize(pos, *short, s.W, H, *law.args()).solve(b)
    assert np.array_equal(x1, x3)
    assert np.max(np.abs(x1 - x2)) <= 1e-10 * np.max(np.abs(x1))
    assert not np.array_equal(x1, x2)


def test_a_held_pattern_cache_changes_no_number(minimum, monkeypatch):
    """The sparse path's ordering and symbolic analysis live in a PatternCache the caller holds:
    one cache kept over two relaxations and a fresh one per call give the same iterates bit for
    bit (the cache saves time only), and the cache keeps one pattern per pair list."""
    import cvxopt.cholmod
    s, law, pos, H, _, _ = minimum
    _sparse(monkeypatch)
    H2 = H * (1.0 - 1e-3)
    start = pos.copy()
    start[:, 1] *= H2 / H
    held = PatternCache()
    runs = []
    for patterns in (held, None):
        a = relax(start, s.W, H2, law, tol_abs=1e-11, patterns=patterns)
        b = relax(a.pos_n2, s.W, H2 * (1.0 - 1e-3), law, tol_abs=1e-11, patterns=patterns)
        runs.append((a, b))
    for x, y in zip(*runs):
        assert x.converged and np.array_equal(x.pos_n2, y.pos_n2) and x.residuals == y.residuals
    i_p, j_p = cell_list_pairs(pos, s.W, H, 2.3)
    assert held.pattern(i_p, j_p, len(pos)) is held.pattern(i_p.copy(), j_p.copy(), len(pos))
    assert held.pattern(*cell_list_pairs(pos, s.W, H, 4.5), len(pos)) is not \
        held.pattern(i_p, j_p, len(pos))
    assert cvxopt.cholmod.options == {}  # set only around CHOLMOD's own calls


def test_one_assembled_hessian_factorizes_as_the_wrappers_do(minimum):
    """hessian() then .factor(shift) / .factor_shifted() is what factorize / factorize_shifted
    compute, bit for bit (the minimum check assembles once and factorizes several shifts)."""
    s, law, pos, H, _, _ = minimum
    bad = pos + 0.3 * np.random.default_rng(2).uniform(-1, 1, pos.shape)
    i_p, j_p = cell_list_pairs(bad, s.W, H, 2.3)
    hess = hessian(bad, i_p, j_p, s.W, H, *law.args())
    b = np.random.default_rng(6).standard_normal(hess.n_dof)
    f1, sig1 = hess.factor_shifted()
    f2, sig2 = factorize_shifted(bad, i_p, j_p, s.W, H, *law.args())
    assert sig1 == sig2 > 0.0 and np.array_equal(f1.solve(b), f2.solve(b))
    g1 = hess.factor(shift=2 * sig1)
    g2 = factorize(bad, i_p, j_p, s.W, H, *law.args(), shift=2 * sig1)
    assert np.array_equal(g1.solve(b), g2.solve(b))
