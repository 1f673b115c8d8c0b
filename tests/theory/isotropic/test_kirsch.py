"""Kirsch field of the compressed plate with a hole (theory.isotropic.kirsch): symbolic identities, the
paper's numbers, numeric == symbolic."""
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from tests.strategies import loads
from tests.reference import sympy_eval
from tests.tolerances import THEORY_IDENTITY_RTOL, THEORY_SYMPY_ATOL_SCALE, THEORY_SYMPY_RTOL
from theory.isotropic import kirsch
from theory.tools.frames import rotate_tensor_expr
from theory.tools.symbols import P, P1, P2, a, nu, r, theta, x, y
from theory.isotropic.uniform import uniform_stress_expr

LOAD = loads(-5.0, 5.0)
ANGLE = st.floats(-2 * math.pi, 2 * math.pi)
RADIUS = st.floats(0.1, 10.0)
FACTOR = st.floats(1.0, 50.0)


def _zero(matrix):
    return matrix.applyfunc(sp.simplify) == sp.zeros(*matrix.shape)


def polar_laplacian(u):
    return sp.diff(u, r, 2) + sp.diff(u, r) / r + sp.diff(u, theta, 2) / r**2


def test_airy_function_is_biharmonic():
    """nabla^4 phi = 0: compatibility of the stress field (plane elasticity)."""
    assert sp.simplify(polar_laplacian(polar_laplacian(kirsch.airy_expr()))) == 0


def test_airy_function_generates_the_papers_equations_exactly():
    """Eqs. sigma1-sigma3 of the paper as printed == the stresses of phi."""
    assert _zero(kirsch.kirsch_polar_expr() - kirsch.kirsch_paper_expr())
    assert _zero(kirsch.polar_stress_from_airy(kirsch.airy_expr()) - kirsch.kirsch_paper_expr())


def test_equilibrium_in_polar_form():
    """d_r s_rr + d_th s_rth / r + (s_rr - s_thth)/r = 0, d_r s_rth + d_th s_thth / r + 2 s_rth / r = 0."""
    s = kirsch.kirsch_polar_expr()
    srr, srt, stt = s[0, 0], s[0, 1], s[1, 1]
    assert sp.simplify(sp.diff(srr, r) + sp.diff(srt, theta) / r + (srr - stt) / r) == 0
    assert sp.simplify(sp.diff(srt, r) + sp.diff(stt, theta) / r + 2 * srt / r) == 0
    assert s[0, 1] == s[1, 0]


def test_equilibrium_in_cartesian_form():
    s = kirsch.kirsch_cartesian_expr()
    assert sp.simplify(sp.diff(s[0, 0], x) + sp.diff(s[0, 1], y)) == 0
    assert sp.simplify(sp.diff(s[1, 0], x) + sp.diff(s[1, 1], y)) == 0


def test_hole_is_traction_free():
    """sigma_rr(a, theta) = sigma_rtheta(a, theta) = 0 for every theta."""
    s = kirsch.kirsch_polar_expr()
    assert sp.simplify(s[0, 0].subs(r, a)) == 0
    assert sp.simplify(s[0, 1].subs(r, a)) == 0


def test_far_field_is_the_applied_load():
    """r -> oo: the polar field tends to diag(-P1, -P2) seen in the polar frame, and with
    P1 = nu P, P2 = P to the box's uniform solution."""
    far = kirsch.kirsch_polar_expr().applyfunc(lambda e: sp.limit(e, r, sp.oo))
    assert _zero(far - rotate_tensor_expr(kirsch.kirsch_far_field_expr(), theta))
    box = far.subs(dict(zip((P1, P2), kirsch.box_loads(P, nu))))
    assert _zero(box - rotate_tensor_expr(uniform_stress_expr(), theta))


def test_far_field_cartesian():
    far = kirsch.kirsch_cartesian_expr().subs(y, 0).applyfunc(lambda e: sp.limit(e, x, sp.oo))
    assert _zero(far - kirsch.kirsch_far_field_expr())


def test_cartesian_equals_rotated_polar():
    """The Cartesian field of phi(x, y) is the polar field rotated back by theta."""
    rho = sp.sqrt(x**2 + y**2)
    rotated = rotate_tensor_expr(kirsch.kirsch_polar_expr(), -theta).applyfunc(sp.expand_trig)
    in_xy = rotated.subs({sp.cos(theta): x / rho, sp.sin(theta): y / rho}).subs(r, rho)
    assert in_xy.free_symbols.isdisjoint({r, theta})
    diff = in_xy - kirsch.kirsch_cartesian_expr()
    assert diff.applyfunc(lambda e: sp.cancel(sp.together(e))) == sp.zeros(2, 2)


def test_concentration_factor_is_three_minus_nu():
    """sigma_thth at theta = 0 and pi on the hole edge is (3 - nu) times sigma_yy far away."""
    assert sp.simplify(kirsch.concentration_factor_expr() - (3 - nu)) == 0
    s_tt = kirsch.kirsch_polar_expr()[1, 1].subs(dict(zip((P1, P2), kirsch.box_loads(P, nu))))
    for angle in (0, sp.pi):
        assert sp.simplify(s_tt.subs({r: a, theta: angle}) + (3 - nu) * P) == 0


@pytest.mark.parametrize("nu_value", [0.0, 1 / 3, 0.5, -0.5])
def test_concentration_factor_numeric(nu_value):
    s = kirsch.kirsch_polar([1.0, 1.0], [0.0, math.pi], 1.0, *kirsch.box_loads(2.0, nu_value))
    np.testing.assert_allclose(s[:, 1, 1] / -2.0, 3 - nu_value, rtol=THEORY_IDENTITY_RTOL)


@settings(max_examples=40, deadline=None)
@given(RADIUS, FACTOR, ANGLE, LOAD, LOAD)
def test_polar_numeric_matches_sympy(a_value, factor, theta_value, p1, p2):
    r_value = a_value * factor
    got = kirsch.kirsch_polar(r_value, theta_value, a_value, p1, p2)
    want = sympy_eval(kirsch.kirsch_polar_expr(),
                      {r: r_value, theta: theta_value, a: a_value, P1: p1, P2: p2})
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL,
                               atol=THEORY_SYMPY_ATOL_SCALE * (abs(p1) + abs(p2)))


@settings(max_examples=40, deadline=None)
@given(RADIUS, FACTOR, ANGLE, LOAD, LOAD)
def test_cartesian_numeric_matches_sympy_and_rotated_polar(a_value, factor, theta_value, p1, p2):
    r_value = a_value * factor
    x_value, y_value = r_value * math.cos(theta_value), r_value * math.sin(theta_value)
    got = kirsch.kirsch_cartesian(x_value, y_value, a_value, p1, p2)
    want = sympy_eval(kirsch.kirsch_cartesian_expr(), {x: x_value, y: y_value, a: a_value, P1: p1, P2: p2})
    scale = THEORY_SYMPY_ATOL_SCALE * (abs(p1) + abs(p2))
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL, atol=scale)
    polar = kirsch.kirsch_polar(r_value, theta_value, a_value, p1, p2)
    c, s = math.cos(theta_value), math.sin(theta_value)
    Q = np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(got, Q.T @ polar @ Q, rtol=THEORY_IDENTITY_RTOL, atol=10 * scale)


@settings(max_examples=40, deadline=None)
@given(RADIUS, FACTOR, ANGLE, LOAD, LOAD)
def test_finite_outside_the_hole(a_value, factor, theta_value, p1, p2):
    s = kirsch.kirsch_polar(a_value * factor, theta_value, a_value, p1, p2)
    assert np.all(np.isfinite(s))
    # bounded by the largest concentration (|sigma| <= 3 (|P1| + |P2|) for a biaxial load)
    assert np.max(np.abs(s)) <= 3 * (abs(p1) + abs(p2)) * (1 + 1e-12)


@settings(max_examples=40, deadline=None)
@given(RADIUS, st.floats(0.0, 1.0 - 1e-9), ANGLE)
def test_raises_inside_the_hole(a_value, fraction, theta_value):
    r_value = a_value * fraction
    with pytest.raises(ValueError, match=r"^r must be >= a"):
        kirsch.kirsch_polar(r_value, theta_value, a_value, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"^r must be >= a"):
        kirsch.kirsch_cartesian(r_value * math.cos(theta_value), r_value * math.sin(theta_value),
                                a_value, 1.0, 1.0)


def test_hole_edge_is_accepted_and_free():
    t = np.linspace(0, 2 * math.pi, 17)
    s = kirsch.kirsch_cartesian(2.0 * np.cos(t), 2.0 * np.sin(t), 2.0, 0.3, 1.0)
    normal = np.stack([np.cos(t), np.sin(t)], -1)
    traction = np.einsum("nij,nj->ni", s, normal)
    np.testing.assert_allclose(traction, 0.0, atol=1e-14)


def test_vectorized_shape():
    s = kirsch.kirsch_polar(np.linspace(1, 3, 5)[:, None], np.linspace(0, 1, 4), 1.0, 0.3, 1.0)
    assert s.shape == (5, 4, 2, 2)


@pytest.mark.parametrize("args, message", [
    ((1.0, 0.0, 0.0, 1.0, 1.0), r"^a must be > 0"),
    ((1.0, 0.0, -1.0, 1.0, 1.0), r"^a must be > 0"),
    ((np.nan, 0.0, 1.0, 1.0, 1.0), r"^r must be finite"),
    ((2.0, np.inf, 1.0, 1.0, 1.0), r"^theta must be finite"),
    ((2.0, 0.0, 1.0, np.nan, 1.0), r"^P1 must be finite"),
    ((2.0, 0.0, 1.0, 1.0, np.inf), r"^P2 must be finite"),
    ((0.5, 0.0, 1.0, 1.0, 1.0), r"^r must be >= a"),
])
def test_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        kirsch.kirsch_polar(*args)
