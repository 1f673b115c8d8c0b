"""Pseudo-arclength continuation and the minimally augmented locator on a manufactured energy with
closed-form special points.

    U(x, y; p) = x^3/3 - (1 - p) x + (x - 1/2) y^2/2 + y^4/4 - eta y

F = grad U = (x^2 - (1 - p) + y^2/2, (x - 1/2) y + y^3 - eta). With eta = 0 the mirror y -> -y is
a symmetry. The symmetric branch y = 0, x = sqrt(1 - p) is a minimum of the restricted problem up
to its fold at p = 1 (x = 0); its antisymmetric curvature U_yy = x - 1/2 crosses zero at the
supercritical pitchfork p = 3/4 (x = 1/2). The asymmetric branches y^2 = 1/2 - x have
det Hess = y^2 (4x - 1): stable for x > 1/4, fold at x = 1/4, y = +-1/2, p = 13/16.
"""
import math

import numpy as np
import pytest
import scipy.sparse as sp

from sim.continuation import System, continue_branch, corrector, point_at
from sim.continuation import bordered_test, locate_singular


def manufactured(eta=0.0):
    def residual(q, p):
        x, y = q
        return np.array([x * x - (1 - p) + y * y / 2, (x - 0.5) * y + y ** 3 - eta])

    def jacobian(q, p):
        x, y = q
        return sp.csr_matrix(np.array([[2 * x, y], [y, x - 0.5 + 3 * y * y]]))

    return System(residual, jacobian, lambda q, p: np.array([1.0, 0.0]))


def symmetric_restriction():
    """The problem restricted to y = 0 (one dof x), and its antisymmetric block U_yy = x - 1/2."""
    sysm = System(lambda z, p: np.array([z[0] ** 2 - (1 - p)]),
                  lambda z, p: sp.csr_matrix([[2 * z[0]]]), lambda z, p: np.array([1.0]))
    anti = lambda z, p: sp.csr_matrix([[z[0] - 0.5]])          # noqa: E731
    anti_gradient = lambda z, p, v: (np.array([v[0] ** 2]), 0.0)  # noqa: E731
    return sysm, anti, anti_gradient


def asymmetric_start(p):
    x = (0.5 + math.sqrt(13 / 4 - 4 * p)) / 2
    return np.array([x, math.sqrt(0.5 - x)])


def test_fold_of_the_asymmetric_branch_in_closed_form():
    s = manufactured()
    br = continue_branch(s, asymmetric_start(0.76), 0.76, ds=0.01, steps_after_fold=3)
    (f,) = br.folds
    assert f.converged
    assert abs(f.p - 13 / 16) < 1e-10 and f.error < 1e-9
    assert np.max(np.abs(f.x - [0.25, 0.5])) < 1e-10
    assert f.residual < 1e-10 and abs(f.psi) < 1e-10
    assert abs(f.transversality) > 0.1           # a fold, not a branch point: v . F_p != 0
    for pt in br.points:                         # every point on the analytic branch
        x, y = pt.x
        assert abs(y * y - (0.5 - x)) < 1e-9 and abs(x * x + y * y / 2 - (1 - pt.p)) < 1e-9
    before = [pt for pt in br.points if pt.t_p > 0]
    after = [pt for pt in br.points if pt.t_p < 0]
    assert before and after
    assert all(pt.n_negative == 0 for pt in before) and all(pt.n_negative == 1 for pt in after)


def test_test_function_changes_sign_across_the_fold():
    s = manufactured()
    br = continue_branch(s, asymmetric_start(0.78), 0.78, ds=0.005, steps_after_fold=2)
    v = br.folds[0].null_vector
    psi = [bordered_test(s.jacobian(pt.x, pt.p), v)[0] for pt in br.points]
    sign = [pt.t_p > 0 for pt in br.points]
    assert all(q > 0 for q, st in zip(psi, sign) if st) and all(q < 0 for q, st in zip(psi, sign) if not st)


def test_symmetric_fold_and_pitchfork_of_the_restricted_problem():
    sysm, anti, anti_gradient = symmetric_restriction()
    lowest_anti = lambda z, p, fac: z[0] - 0.5   # noqa: E731
    br = continue_branch(sysm, [math.sqrt(0.5)], 0.5, ds=0.02, monitors={"anti": lowest_anti})
    (f,) = br.folds
    assert abs(f.p - 1.0) < 1e-10 and abs(f.x[0]) < 1e-9 and f.residual < 1e-10
    ((name, i, j),) = br.crossings
    near = br.points[i]
    pf = locate_singular(sysm, near.x, near.p, [1.0], matrix=anti, gradient=anti_gradient,
                         kind="pitchfork")
    assert pf.converged and abs(pf.p - 0.75) < 1e-10 and abs(pf.x[0] - 0.5) < 1e-10
    assert pf.error < 1e-9


def test_full_symmetric_branch_stays_symmetric_and_loses_stability_at_the_pitchfork():
    s = manufactured()
    br = continue_branch(s, [math.sqrt(0.5), 0.0], 0.5, ds=0.02, p_max=0.95, max_folds=5)
    assert all(pt.x[1] == 0.0 for pt in br.points)
    for pt in br.points:
        assert pt.n_negative == (0 if pt.p < 0.75 else 1)
    assert not br.folds                          # a pitchfork is no fold: t_p keeps its sign


def test_imperfect_pitchfork_is_passed_smoothly_to_the_fold():
    eta = 1e-4
    s = manufactured(eta)
    br = continue_branch(s, [math.sqrt(0.5), eta / (math.sqrt(0.5) - 0.5)], 0.5, ds=0.02)
    (f,) = br.folds
    stable = [pt for pt in br.points if pt.t_p > 0]
    assert all(pt.n_negative == 0 for pt in stable)
    assert any(pt.p > 0.76 for pt in stable)     # through the imperfect pitchfork at 3/4
    x, y = f.x
    assert f.residual < 1e-10 and abs(np.linalg.det(s.jacobian(f.x, f.p).toarray())) < 1e-10
    assert abs(f.p - 13 / 16) < 0.02


def test_corrector_converges_quadratically():
    s = manufactured()
    br = continue_branch(s, asymmetric_start(0.76), 0.76, ds=0.02)
    checked = 0
    for pt in br.points[1:]:
        h = pt.history
        for a, b in zip(h[1:-1], h[2:]):
            if a > 1e-12:
                assert b <= 10.0 * a * a + 1e-15
                checked += 1
    assert checked >= 3
    # and the chord-free Newton's first step from a far prediction still contracts like r^2
    pt = br.points[2]
    x, p, hist, ok = corrector(s, pt.x + 0.02 * pt.t_x, pt.p + 0.02 * pt.t_p, pt.t_x, pt.t_p)
    assert ok and hist[2] <= 10 * hist[1] ** 2


def test_point_at_returns_the_equilibrium_at_that_parameter():
    s = manufactured()
    br = continue_branch(s, asymmetric_start(0.76), 0.76, ds=0.01)
    q = point_at(s, br, 0.8)
    assert np.max(np.abs(q - asymmetric_start(0.8))) < 1e-12


@pytest.mark.parametrize("ds", [0.0, -0.01, math.nan])
def test_bad_step_is_refused_naming_it(ds):
    with pytest.raises(ValueError, match="ds"):
        continue_branch(manufactured(), asymmetric_start(0.77), 0.77, ds=ds)
