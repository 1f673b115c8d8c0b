"""sim.newton: both factorization paths (banded Cholesky, sparse LDL^T) give the same solves and
the true inertia; the band order is a pure renumbering (the identity on the lattice as built)."""
import numpy as np
import pytest

import sim.newton as nw
from sim.forcefield import hessian_triplets
from sim.lattice import lattice_positions
from sim.minimize import Law, relax
from sim.neighbours import cell_list_pairs
from sim.newton import Factor, band_order, factorize, factorize_shifted
from sim.scene import named_scene


@pytest.fixture(scope="module")
def minimum():
    """A relaxed m = 8 one-point state at 3 %: its Hessian (rows, cols, vals), dense, positions."""
    s = named_scene("one-point", m=8)
    law = Law.from_scene(s)
    pos, _ = lattice_positions(s.m, s.n, s.vacancies)
    pos = pos + 1e-3 * np.random.default_rng(5).uniform(-1, 1, pos.shape)
    H = s.height(0.03)
    pos[:, 1] *= H / s.H0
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


@pytest.mark.parametrize("path", ["banded", "sparse"])
def test_solve_matches_dense(minimum, path, monkeypatch):
    s, law, pos, H, (r, c, v), dense = minimum
    if path == "sparse":
        _sparse(monkeypatch)
    fac = Factor(r, c, v, dense.shape[0], band_order(pos, s.R))
    assert fac.kind == path and fac.positive_definite and fac.n_negative == 0
    b = np.random.default_rng(0).standard_normal(dense.shape[0])
    x = fac.solve(b)
    assert np.max(np.abs(dense @ x - b)) <= 1e-9 * np.max(np.abs(b)) * np.linalg.cond(dense) ** 0.5


@pytest.mark.parametrize("path", ["banded", "sparse"])
def test_inertia_of_a_shifted_hessian(minimum, path, monkeypatch):
    """H - sigma I with sigma between two eigenvalues: never positive definite; the sparse path
    counts exactly the eigenvalues below sigma (Sylvester)."""
    s, law, pos, H, (r, c, v), dense = minimum
    if path == "sparse":
        _sparse(monkeypatch)
    lam = np.linalg.eigvalsh(dense)
    for k in (1, 3):
        sigma = 0.5 * (lam[k - 1] + lam[k])
        n = dense.shape[0]
        diag = np.arange(n)
        fac = Factor(np.concatenate([r, diag]), np.concatenate([c, diag]),
                     np.concatenate([v, np.full(n, -sigma)]), n, band_order(pos, s.R))
        assert not fac.positive_definite
        if path == "sparse":
            assert fac.n_negative == k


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
