"""Glide frame and Peach-Koehler force (theory.dislocation.glide, theory.tools.frames)."""
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from tests.reference import sympy_eval
from tests.tolerances import THEORY_IDENTITY_RTOL, THEORY_SYMPY_ATOL_SCALE, THEORY_SYMPY_RTOL
from theory.dislocation import glide
from theory.tools.symbols import P, bx, by, nu, phi, sxx, sxy, syx, syy

ENTRY = st.floats(-10.0, 10.0, allow_subnormal=False)
STRESS = arrays(np.float64, (2, 2), elements=ENTRY)
SYM_STRESS = STRESS.map(lambda s: 0.5 * (s + s.T))
BURGERS = arrays(np.float64, (2,), elements=ENTRY).filter(lambda v: np.hypot(*v) > 1e-3)
ANGLE = st.floats(-2 * math.pi, 2 * math.pi)
SCALAR = st.floats(-5.0, 5.0, allow_subnormal=False)


def _values(sigma, b=None):
    out = {sxx: sigma[0, 0], sxy: sigma[0, 1], syx: sigma[1, 0], syy: sigma[1, 1]}
    if b is not None:
        out.update({bx: b[0], by: b[1]})
    return out


def test_paper_glide_frame_components():
    """phi = pi/3, uniform box stress: -(3 + nu)P/4, -(3 nu + 1)P/4, sqrt(3)(nu - 1)P/4."""
    s = glide.paper_glide_frame_expr()
    assert sp.simplify(s[0, 0] + (3 + nu) * P / 4) == 0
    assert sp.simplify(s[1, 1] + (3 * nu + 1) * P / 4) == 0
    assert sp.simplify(s[0, 1] - sp.sqrt(3) * (nu - 1) * P / 4) == 0
    assert sp.simplify(s[1, 0] - s[0, 1]) == 0


def test_glide_frame_axes():
    """x' along b: rotating diag(1, 0) by phi gives cos^2, sin^2 (e_x' = (cos phi, sin phi))."""
    s = glide.glide_frame_stress_expr().subs({sxx: 1, sxy: 0, syx: 0, syy: 0})
    assert sp.simplify(s[0, 0] - sp.cos(phi)**2) == 0
    assert sp.simplify(s[1, 1] - sp.sin(phi)**2) == 0
    assert sp.simplify(s[0, 1] + sp.sin(phi) * sp.cos(phi)) == 0


def test_peach_koehler_components():
    """f_x = -(sigma_yx b_x + sigma_yy b_y), f_y = sigma_xx b_x + sigma_xy b_y (eps_xy = +1)."""
    f = glide.peach_koehler_expr()
    assert sp.expand(f[0] + syx * bx + syy * by) == 0
    assert sp.expand(f[1] - sxx * bx - sxy * by) == 0


def test_glide_and_climb_are_the_glide_frame_stresses():
    """glide = -|b| sigma_x'y' and climb = |b| sigma_x'x', with x' along b (any sigma, any b)."""
    length = sp.sqrt(bx**2 + by**2)
    frame = glide.glide_frame_stress_expr().subs({sp.cos(phi): bx / length, sp.sin(phi): by / length})
    gc = glide.glide_climb_expr()
    assert sp.simplify(gc[0] + length * frame[1, 0]) == 0
    assert sp.simplify(gc[1] - length * frame[0, 0]) == 0


def test_paper_dislocation_pair_glides_apart():
    """b at pi/3 in the box: glide force sqrt(3)(1 - nu) P b / 4 > 0 along b; the partner with -b
    is pushed the opposite way along the common slip line (its component along its own -b is the
    same, so the force vectors are opposite)."""
    b_up = np.array([0.5, math.sqrt(3) / 2])
    for nu_value in (0.0, 1 / 3, 0.6):
        sigma = np.array([[-nu_value, 0.0], [0.0, -1.0]])
        g_up = glide.glide_climb_force(sigma, b_up)[0]
        assert g_up == pytest.approx(math.sqrt(3) * (1 - nu_value) / 4, rel=THEORY_IDENTITY_RTOL)
        along_up = glide.peach_koehler_force(sigma, b_up) @ b_up
        along_down = glide.peach_koehler_force(sigma, -b_up) @ b_up
        assert along_up == pytest.approx(g_up, rel=THEORY_IDENTITY_RTOL)
        assert along_down == pytest.approx(-g_up, rel=THEORY_IDENTITY_RTOL)


@settings(max_examples=50, deadline=None)
@given(STRESS, ANGLE)
def test_rotation_numeric_matches_sympy(sigma, angle):
    got = glide.rotate_stress(sigma, angle)
    want = sympy_eval(glide.glide_frame_stress_expr(), {**_values(sigma), phi: angle})
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL,
                               atol=THEORY_SYMPY_ATOL_SCALE * np.abs(sigma).sum())


@settings(max_examples=50, deadline=None)
@given(STRESS, ANGLE)
def test_rotation_preserves_invariants(sigma, angle):
    """Trace and determinant are invariants; a rotation by pi changes nothing; -phi undoes phi."""
    scale = np.abs(sigma).sum()
    out = glide.rotate_stress(sigma, angle)
    assert np.trace(out) == pytest.approx(np.trace(sigma), rel=THEORY_IDENTITY_RTOL, abs=1e-13 * scale)
    assert np.linalg.det(out) == pytest.approx(np.linalg.det(sigma), rel=1e-10, abs=1e-12 * scale**2)
    np.testing.assert_allclose(glide.rotate_stress(sigma, angle + math.pi), out,
                               rtol=THEORY_IDENTITY_RTOL, atol=1e-13 * scale)
    np.testing.assert_allclose(glide.rotate_stress(out, -angle), sigma,
                               rtol=THEORY_IDENTITY_RTOL, atol=1e-13 * scale)


@settings(max_examples=50, deadline=None)
@given(STRESS, BURGERS)
def test_peach_koehler_numeric_matches_sympy(sigma, b):
    atol = THEORY_SYMPY_ATOL_SCALE * np.abs(sigma).sum() * np.abs(b).sum()
    got = glide.peach_koehler_force(sigma, b)
    want = sympy_eval(glide.peach_koehler_expr(), _values(sigma, b))[:, 0]
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL, atol=atol)
    got = glide.glide_climb_force(sigma, b)
    want = sympy_eval(glide.glide_climb_expr(), _values(sigma, b))[:, 0]
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL, atol=atol)


@settings(max_examples=50, deadline=None)
@given(STRESS, STRESS, BURGERS, BURGERS, SCALAR, SCALAR)
def test_peach_koehler_is_bilinear(s1, s2, b1, b2, c1, c2):
    """f(c1 s1 + c2 s2, b) = c1 f(s1, b) + c2 f(s2, b), and likewise in b."""
    pk = glide.peach_koehler_force
    scale = (abs(c1) + abs(c2)) * (np.abs(s1).sum() + np.abs(s2).sum()) * (np.abs(b1).sum() + np.abs(b2).sum())
    np.testing.assert_allclose(pk(c1 * s1 + c2 * s2, b1), c1 * pk(s1, b1) + c2 * pk(s2, b1),
                               rtol=THEORY_IDENTITY_RTOL, atol=1e-13 * scale)
    np.testing.assert_allclose(pk(s1, c1 * b1 + c2 * b2), c1 * pk(s1, b1) + c2 * pk(s1, b2),
                               rtol=THEORY_IDENTITY_RTOL, atol=1e-13 * scale)


@settings(max_examples=50, deadline=None)
@given(SYM_STRESS, BURGERS, ANGLE)
def test_glide_flips_with_b_and_is_frame_independent(sigma, b, angle):
    """The glide and climb force vectors (component times b/|b|, resp. z x b/|b|) flip with b; the
    components along b's own axes therefore do not; rotating sigma and b together changes neither."""
    scale = 1e-12 * np.abs(sigma).sum() * np.abs(b).sum()

    def vectors(b_vec):
        g, c = glide.glide_climb_force(sigma, b_vec)
        b_hat = b_vec / np.hypot(*b_vec)
        return g * b_hat, c * np.array([-b_hat[1], b_hat[0]])

    gc = glide.glide_climb_force(sigma, b)
    np.testing.assert_allclose(glide.glide_climb_force(sigma, -b), gc, rtol=THEORY_IDENTITY_RTOL, atol=scale)
    for plus, minus in zip(vectors(b), vectors(-b)):
        np.testing.assert_allclose(minus, -plus, rtol=THEORY_IDENTITY_RTOL, atol=scale)
    np.testing.assert_allclose(sum(vectors(b)), glide.peach_koehler_force(sigma, b),
                               rtol=THEORY_IDENTITY_RTOL, atol=scale)
    c, s = math.cos(angle), math.sin(angle)
    Q = np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(glide.glide_climb_force(Q @ sigma @ Q.T, Q @ b), gc,
                               rtol=1e-10, atol=scale)


def test_vectorized_over_stacks():
    rng = np.random.default_rng(7)
    sigma = rng.normal(size=(5, 3, 2, 2))
    b = rng.normal(size=(3, 2))
    out = glide.peach_koehler_force(sigma, b)
    assert out.shape == (5, 3, 2)
    np.testing.assert_allclose(out[2, 1], glide.peach_koehler_force(sigma[2, 1], b[1]), rtol=1e-15)
    assert glide.rotate_stress(sigma, np.zeros((5, 3))).shape == (5, 3, 2, 2)


@pytest.mark.parametrize("call, message", [
    (lambda: glide.rotate_stress(np.eye(3), 0.0), r"^sigma_22 must have shape"),
    (lambda: glide.rotate_stress(np.eye(2), np.nan), r"^phi must be finite"),
    (lambda: glide.peach_koehler_force(np.eye(2), [1.0, 2.0, 3.0]), r"^b_2 must have shape"),
    (lambda: glide.peach_koehler_force([[np.inf, 0], [0, 1]], [1.0, 0.0]), r"^sigma_22 must be finite"),
    (lambda: glide.glide_climb_force(np.eye(2), [0.0, 0.0]), r"^b_2 must be a non-zero vector"),
])
def test_bad_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()
