"""sim.continuation.{symmetry, bifurcation, switching} on a manufactured D2-symmetric energy with
known branch points.

    U(u, a, b, c; p) = u^3/3 - (1 - p) u + (u - 1/2) a^2/2 + a^4/4
                       + (u - beta) b^2/2 - b^4/4 + b^6/6 + (2 + u) c^2/2 + gamma a b c

The x-mirror flips a and c, the y-mirror b and c (the half-turn a and b): D2, characters (-, +)
on a, (+, -) on b, (-, -) on c. The symmetric branch u = sqrt(1 - p), a = b = c = 0 has
U_bb = u - beta and U_aa = u - 1/2: with beta = 0.6 a y-pitchfork at p = 1 - beta^2 = 0.64,
normal form c1 = -1 / (2 beta), c3 = U_bbbb / 6 - U_bbu^2 / (2 U_uu) = -1 - 1 / (4 beta) < 0
(subcritical), an x-pitchfork at p = 3/4 with c1 = -1, c3 = 1 - 1/2 = 1/2 (supercritical), and its
fold at p = 1 (u = 0). The x-tines a^2 = 1/2 - u fold at u = 1/4, a = +-1/2, p = 13/16; the
y-tines u = beta + s - s^2 (s = b^2), p = 1 - u^2 - s/2 fold where dp/ds = 0. The c block (2 + u)
never turns singular, and gamma couples it without changing any of these points.
"""
import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import brentq

from sim.continuation import System, continue_branch, march, morse_index
from sim.continuation.bifurcation import (FOLD, PITCHFORK, SUBCRITICAL, SUPERCRITICAL,
                                          branch_points, spectra_of)
from sim.continuation.switching import predicted_ratio, tine_start
from sim.continuation.symmetry import Group, Involution, Symmetric, broken, subgroup_kept

BETA, GAMMA = 0.6, 0.1
TOL = 1e-12


def residual(q, p):
    u, a, b, c = q
    return np.array([u * u - (1 - p) + (a * a + b * b + c * c) / 2,
                     (u - 0.5) * a + a ** 3 + GAMMA * b * c,
                     (u - BETA) * b - b ** 3 + b ** 5 + GAMMA * a * c,
                     (2 + u) * c + GAMMA * a * b])


def jacobian(q, p):
    u, a, b, c = q
    return sp.csr_matrix(np.array([
        [2 * u, a, b, c],
        [a, u - 0.5 + 3 * a * a, GAMMA * c, GAMMA * b],
        [b, GAMMA * c, u - BETA - 3 * b * b + 5 * b ** 4, GAMMA * a],
        [c, GAMMA * b, GAMMA * a, 2 + u]]))


def d2_group():
    zero, ident = np.zeros(4), np.arange(4)
    gx = Involution("x-mirror", ident, np.array([1.0, -1, 1, -1]), zero, zero)
    gy = Involution("y-mirror", ident, np.array([1.0, 1, -1, -1]), zero, zero)
    return Group([gx, gy], names={(0, 1): "half-turn"})


FULL = System(residual, jacobian, lambda q, p: np.array([1.0, 0.0, 0.0, 0.0]), fd_step=1e-5,
              fd_step_p=1e-6)


def y_tine_fold():
    s = brentq(lambda s: -2 * (BETA + s - s * s) * (1 - 2 * s) - 0.5, 0.5, 0.8, xtol=1e-15)
    return 1 - (BETA + s - s * s) ** 2 - s / 2


@pytest.fixture(scope="module")
def symmetric():
    sym = Symmetric(FULL, d2_group())
    system = sym.system()
    br = continue_branch(system, np.array([math.sqrt(0.5)]), 0.5, ds=0.02, p_max=1.2,
                         max_folds=1, steps_after_fold=3, spectra=spectra_of(sym), tol=TOL)
    return sym, system, br, branch_points(sym, system, br, tol=TOL)


def test_group_bases_split_the_space_and_block_diagonalize_the_jacobian():
    g = d2_group()
    bases = [g.basis(chi) for chi in g.characters]
    full = sp.hstack(bases).toarray()
    assert np.allclose(full.T @ full, np.eye(4), atol=1e-15)
    j = jacobian(np.array([0.7, 0.0, 0.0, 0.0]), 0.5).toarray()   # a symmetric state
    for i, a in enumerate(bases):
        for k, b in enumerate(bases):
            if i != k:
                assert np.allclose(a.T.toarray() @ j @ b.toarray(), 0.0)
    assert [e.name for e in g.elements] == ["x-mirror", "y-mirror", "half-turn"]
    assert broken(g, (-1, -1)) == ("x-mirror", "y-mirror")
    kept = subgroup_kept(g, (-1, -1))
    assert [e.name for e in kept.elements] == ["half-turn"]


def test_the_three_points_are_located_to_1e_10_and_classified(symmetric):
    _, _, br, located = symmetric
    kinds = [(b.kind, b.broken) for b in located]
    assert kinds == [(PITCHFORK, ("y-mirror", "half-turn")), (PITCHFORK, ("x-mirror", "half-turn")),
                     (FOLD, ())]
    y, x, fold = located
    assert abs(y.p - (1 - BETA ** 2)) < 1e-10 and y.special.converged
    assert abs(x.p - 0.75) < 1e-10 and x.special.converged
    assert abs(fold.p - 1.0) < 1e-10 and fold.special.converged
    assert y.criticality == SUBCRITICAL and x.criticality == SUPERCRITICAL
    assert y.slope == pytest.approx(-1 / (2 * BETA), rel=1e-8)
    assert y.cubic == pytest.approx(-1 - 1 / (4 * BETA), rel=1e-6)
    assert x.slope == pytest.approx(-1.0, rel=1e-8) and x.cubic == pytest.approx(0.5, rel=1e-6)
    assert (y.morse_index, x.morse_index, fold.morse_index) == ((0, 1), (1, 2), (2, 3))
    assert [e.name for e in y.kept.elements] == ["x-mirror"]
    assert [e.name for e in x.kept.elements] == ["y-mirror"]
    # every change of the Morse index along the branch is one of them
    changes = [(a.p, b.p) for a, b in zip(br.points, br.points[1:])
               if morse_index(a) != morse_index(b)]
    assert len(changes) == 3
    for (lo, hi), pt in zip(changes, located):
        if pt.kind == FOLD:          # p is extremal at a fold: beyond both bracketing points
            assert 0.0 <= pt.p - max(lo, hi) < 1e-3
        else:
            assert min(lo, hi) <= pt.p <= max(lo, hi)


@pytest.mark.parametrize("which, fold_p", [(0, None), (1, 13 / 16)])
def test_both_tines_are_followed_to_their_fold_and_are_mirror_images(symmetric, which, fold_p):
    sym, _, _, located = symmetric
    pf = located[which]
    fold_p = y_tine_fold() if fold_p is None else fold_p
    tines = []
    for sign in (1, -1):
        ts = tine_start(sym, pf, sign, ds=0.02, tol=TOL, spectra=spectra_of)
        assert np.sign(ts.ratio) == np.sign(predicted_ratio(pf))   # the normal form's side
        assert ts.ratio == pytest.approx(predicted_ratio(pf), rel=0.05)
        br = march(ts.system, ts.point, ds=0.02, p_min=-0.5, p_max=1.2, max_folds=1,
                   steps_after_fold=3, spectra=spectra_of(ts.sym), tol=TOL)
        (f,) = [b for b in branch_points(ts.sym, ts.system, br, tol=TOL) if b.kind == FOLD]
        assert abs(f.p - fold_p) < 1e-10 and f.special.converged
        tines.append((ts, br, f))
    (t1, b1, f1), (t2, b2, f2) = tines
    g = next(e for e in sym.group.elements if e.name == pf.broken[0])
    assert np.max(np.abs(g.apply(f1.x, f1.p) - f2.x)) < 1e-9      # images under the broken mirror
    if which == 1:
        assert np.max(np.abs(np.abs(f1.x) - [0.25, 0.5, 0.0, 0.0])) < 1e-9
    # a subcritical tine leaves towards the stable side (p below the pitchfork)
    assert (b1.points[1].p < pf.p) == (pf.criticality == SUBCRITICAL)


def test_a_corner_is_stepped_across_with_the_state_as_parameter():
    """F(x; p) = |x| - (p0 - p): the branch p = p0 - |x| has a corner at x = 0, p = p0, where the
    tangent turns by 90 degrees (the hyperplane of the pseudo-arclength corrector ahead of the
    corner is parallel to the branch beyond it); the corner step along x crosses it, and the
    crossing is listed."""
    p0 = 0.5
    sysm = System(lambda x, p: np.array([abs(x[0]) - (p0 - p)]),
                  lambda x, p: sp.csr_matrix([[np.sign(x[0]) if x[0] else 1.0]]),
                  lambda x, p: np.array([1.0]))
    br = continue_branch(sysm, np.array([-0.2]), p0 - 0.2, ds=0.02, p_max=1.0, max_folds=2,
                         steps_after_fold=3, locate=False)
    assert any(name == "corner" for name, _, _ in br.crossings)
    assert max(p.x[0] for p in br.points) > 0.02 and max(p.p for p in br.points) <= p0 + 1e-12


@pytest.mark.parametrize("offset", [-0.3, 1e-3])
def test_block_spectrum_of_a_large_block_agrees_with_dense(offset):
    """Beyond DENSE_MAX rows: the count from the LDL^T inertia, the lowest eigenvalue by
    shift-invert Lanczos (warm start or none), the k lowest pairs by ARPACK."""
    from sim.continuation.spectrum import DENSE_MAX, block_summary, lowest_pairs
    n = DENSE_MAX + 100
    rng = np.random.default_rng(4)
    a = sp.random(n, n, density=0.01, random_state=5)
    a = (0.05 * (a + a.T) + sp.diags(np.linspace(offset, 2.0, n) + offset)).tocsr()
    lam = np.linalg.eigvalsh(a.toarray())
    floor = -1e-9
    count, low, vec = block_summary(a, floor, guess=lam[0] * 0.9, v0=rng.standard_normal(n),
                                    with_vector=True)
    assert count == int(np.sum(lam < floor)) and low == pytest.approx(lam[0], abs=1e-10)
    assert np.linalg.norm(a @ vec - low * vec) < 1e-8
    pl, pv = lowest_pairs(a, 3, guess=lam[0])
    assert np.allclose(pl, lam[:3], atol=1e-10)
