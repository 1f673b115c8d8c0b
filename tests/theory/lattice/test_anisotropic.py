"""Lekhnitskii's anisotropic hole (theory.lattice.anisotropic): the isotropic limit is Kirsch, the edge is
traction free, the field is in equilibrium, compatible with the material and tends to the load,
the orthotropic concentration factor equals its closed form, rotations act as they must, bad
stiffnesses are refused."""
import math

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from tests.strategies import loads
from tests.tolerances import ANISO_DEGENERATE_ATOL, ANISO_FD_ATOL, ANISO_FIELD_ATOL
from theory.lattice import anisotropic as an
from theory.lattice import stiffness
from theory.isotropic.kirsch import kirsch_cartesian, kirsch_polar

ISO = np.array([[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]])     # lambda = mu = 1, nu = 1/3


def _isotropic(lam, mu):
    return np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


@st.composite
def orthotropic(draw):
    """A positive-definite orthotropic stiffness: C11, C22, C66 in [0.05, 5], C12 = t sqrt(C11 C22)."""
    c11, c22, c66 = (draw(st.floats(0.05, 5.0)) for _ in range(3))
    t = draw(st.floats(-0.95, 0.95))
    return np.array([[c11, t * math.sqrt(c11 * c22), 0.0], [t * math.sqrt(c11 * c22), c22, 0.0],
                     [0.0, 0.0, c66]])


@st.composite
def general(draw):
    """A positive-definite general stiffness: an orthotropic one turned by a random angle."""
    return stiffness.rotate_stiffness(draw(orthotropic()), draw(st.floats(0.0, math.pi)))


LOAD = loads(-2.0, 2.0)


def _points(seed, n=12, r_max=6.0):
    rng = np.random.default_rng(seed)
    r = rng.uniform(1.0, r_max, n)
    t = rng.uniform(-math.pi, math.pi, n)
    return r, t


# ---------------------------------------------------------------- isotropic limit

@pytest.mark.parametrize("lam, mu", [(1.0, 1.0), (0.3, 2.0), (4.0, 0.5), (-0.4, 1.0)])
def test_isotropic_stiffness_reproduces_kirsch(lam, mu):
    """An isotropic stiffness has the double root mu = i (its mean to 1e-12; a double root splits
    by sqrt(round-off) ~ 1e-8); the field (interpolated across the double root) equals Kirsch,
    polar and Cartesian, for the box load and a general biaxial one."""
    C = _isotropic(lam, mu)
    m1, m2 = an.characteristic_roots(C)
    assert abs(0.5 * (m1 + m2) - 1j) < 1e-12 and abs(m1 - m2) < 1e-7
    r, t = _points(1)
    for P1, P2 in ((1.0 / 3.0, 1.0), (-0.7, 0.4)):
        far = [[-P1, 0.0], [0.0, -P2]]
        np.testing.assert_allclose(an.hole_stress_polar(r, t, 1.0, far, C), kirsch_polar(r, t, 1.0, P1, P2),
                                   rtol=0, atol=ANISO_FIELD_ATOL)
        x, y = r * np.cos(t), r * np.sin(t)
        np.testing.assert_allclose(an.hole_stress_cartesian(x, y, 1.0, far, C),
                                   kirsch_cartesian(x, y, 1.0, P1, P2), rtol=0, atol=ANISO_FIELD_ATOL)


def test_near_isotropic_stiffness_converges_to_kirsch_linearly():
    """C11 -> (1 + eps) C11: the roots split like sqrt(eps), the field moves like eps (an analytic
    function of the stiffness): the error against Kirsch falls by 10 per decade of eps."""
    r, t = _points(2)
    kir = kirsch_polar(r, t, 1.0, 1.0 / 3.0, 1.0)
    errs = []
    for eps in (1e-2, 1e-3, 1e-4, 1e-5):
        C = ISO.copy()
        C[0, 0] *= 1 + eps
        errs.append(np.abs(an.hole_stress_polar(r, t, 1.0, [[-1 / 3, 0.0], [0.0, -1.0]], C) - kir).max())
    slopes = np.diff(np.log10(errs))
    np.testing.assert_allclose(slopes, -1.0, atol=0.1)


def _mp_field(mean, half, x, y, far, a=1.0, dps=80):
    """The Cartesian hole field from the sympy expression at dps digits (the split 1e-30 costs 30 of
    them) for the roots
    mean +- half (formed at that precision; zeta inverted at it too)."""
    with mpmath.workdps(dps):
        fn = sp.lambdify(an.FIELD_ARGS, an.hole_cartesian_expr(), modules="mpmath")
        mu1 = mpmath.mpc(mean) + mpmath.mpmathify(half)
        mu2 = mpmath.mpc(mean) - mpmath.mpmathify(half)
        zs = []
        for mu in (mu1, mu2):
            z = mpmath.mpf(x) + mu * mpmath.mpf(y)
            root = mpmath.sqrt(z * z - a * a * (1 + mu * mu))
            cand = [(z + s * root) / (a * (1 - 1j * mu)) for s in (1, -1)]
            zs.append(max(cand, key=abs))
        out = fn(mpmath.mpf(mu1.real), mpmath.mpf(mu1.imag), mpmath.mpf(mu2.real), mpmath.mpf(mu2.imag),
                 zs[0].real, zs[0].imag, zs[1].real, zs[1].imag, far[0][0], far[1][1], far[0][1], a)
        return np.array(out.tolist(), dtype=float)


@pytest.mark.parametrize("half", [0.0, 1e-9, 1e-5, 2.9e-3, 7e-3, 0.05, 0.3j, 0.1 + 0.05j])
def test_field_matches_its_expression_at_high_precision(half):
    """The float64 field (direct, or interpolated near the double root) against the same sympy
    expression evaluated at 80 digits, for roots i(1.2) +- half (half = 0: the exact double
    root, taken as the limit half -> 1e-30)."""
    mean = 0.1 + 1.2j
    mu1, mu2 = mean + half, mean - half
    far = [[0.3, -0.2], [-0.2, -1.0]]
    for x, y in ((1.0, 0.0), (0.6, 0.8), (-2.0, 1.5), (0.3, -3.0)):
        got = an._hole_field(np.array(x), np.array(y), 1.0, np.array(far), complex(mu1), complex(mu2))
        want = _mp_field(mean, half if half != 0 else mpmath.mpf("1e-30"), x, y, far)
        np.testing.assert_allclose(got, want, rtol=0, atol=ANISO_DEGENERATE_ATOL)


# ---------------------------------------------------------------- boundary, far field, field equations

@settings(max_examples=40, deadline=None)
@given(C=general(), sxx=LOAD, syy=LOAD, sxy=LOAD, t=st.floats(-math.pi, math.pi))
def test_hole_edge_is_traction_free(C, sxx, syy, sxy, t):
    """sigma_rr = sigma_rtheta = 0 on r = a for any stiffness and load."""
    s = an.hole_stress_polar(1.0, t, 1.0, [[sxx, sxy], [sxy, syy]], C)
    scale = max(abs(sxx), abs(syy), abs(sxy), 1e-300)
    assert abs(s[0, 0]) <= ANISO_FIELD_ATOL * scale
    assert abs(s[0, 1]) <= ANISO_FIELD_ATOL * scale


def test_far_field_tends_to_the_load_like_a2_over_r2():
    """|sigma - sigma_far| falls like (a / r)^2: slope -2 between r = 1e2 a and 1e4 a."""
    C = stiffness.rotate_stiffness(np.array([[1.0, 0.3, 0.0], [0.3, 4.0, 0.0], [0.0, 0.0, 0.7]]), 0.4)
    far = np.array([[0.3, 0.2], [0.2, -1.0]])
    t = np.linspace(0.1, 2 * math.pi, 9)
    dev = [np.abs(an.hole_stress_polar(r, t, 1.0, far, C)
                  - an.hole_stress_polar(1e12, t, 1.0, far, C)).max() for r in (1e2, 1e3, 1e4)]
    np.testing.assert_allclose(np.diff(np.log10(dev)), -2.0, atol=0.05)
    far_polar = an.hole_stress_polar(1e12, t, 1.0, far, C)
    c, s = np.cos(t), np.sin(t)
    srr = far[0, 0] * c * c + far[1, 1] * s * s + 2 * far[0, 1] * s * c
    np.testing.assert_allclose(far_polar[:, 0, 0], srr, atol=ANISO_FIELD_ATOL)


def _d(f, x, y, h, axis):
    """5-point central first derivative of f(x, y) along axis 0 (x) or 1 (y)."""
    dx, dy = (h, 0.0) if axis == 0 else (0.0, h)
    return (-f(x + 2 * dx, y + 2 * dy) + 8 * f(x + dx, y + dy) - 8 * f(x - dx, y - dy)
            + f(x - 2 * dx, y - 2 * dy)) / (12 * h)


@pytest.mark.parametrize("seed", [0, 1])
def test_field_is_in_equilibrium_and_compatible(seed):
    """div sigma = 0 and the strains e = a sigma (compliance of the material) satisfy
    e_xx,yy + e_yy,xx = 2 e_xy,xy: central differences at points near the hole."""
    rng = np.random.default_rng(seed)
    C = stiffness.rotate_stiffness(np.array([[0.4, 0.2, 0.0], [0.2, 3.0, 0.0], [0.0, 0.0, 0.6]]), rng.uniform(0, 3))
    comp = np.linalg.inv(C)
    far = [[rng.uniform(-1, 1), 0.3], [0.3, -1.0]]
    h = 1e-2

    def sig(x, y):
        return an.hole_stress_cartesian(x, y, 1.0, far, C)

    def strain(x, y):
        s = sig(x, y)
        v = np.stack([s[..., 0, 0], s[..., 1, 1], s[..., 0, 1]], -1) @ comp.T
        return v    # (e_xx, e_yy, 2 e_xy)

    r, t = rng.uniform(1.3, 3.0, 8), rng.uniform(-math.pi, math.pi, 8)
    x, y = r * np.cos(t), r * np.sin(t)
    dsx = _d(sig, x, y, h, 0)
    dsy = _d(sig, x, y, h, 1)
    np.testing.assert_allclose(dsx[..., 0, 0] + dsy[..., 0, 1], 0.0, atol=ANISO_FD_ATOL)
    np.testing.assert_allclose(dsx[..., 1, 0] + dsy[..., 1, 1], 0.0, atol=ANISO_FD_ATOL)

    def ex_y(xx, yy):
        return _d(strain, xx, yy, h, 1)[..., 0]

    def ey_x(xx, yy):
        return _d(strain, xx, yy, h, 0)[..., 1]

    def g_x(xx, yy):
        return _d(strain, xx, yy, h, 0)[..., 2]
    compat = _d(ex_y, x, y, h, 1) + _d(ey_x, x, y, h, 0) - _d(g_x, x, y, h, 1)
    np.testing.assert_allclose(compat, 0.0, atol=100 * ANISO_FD_ATOL)


def test_mapping_inverse_and_branch():
    """zeta(z) solves the map z = a[(1 - i mu) zeta + (1 + i mu)/zeta]/2 and lies outside the unit
    circle, on the edge on it."""
    mu = 0.3 + 0.7j
    fn = sp.lambdify((an.m1r, an.m1i, an.w1r, an.w1i, an.a), an.mapping_expr()[0], "numpy")
    r, t = _points(4, r_max=4.0)
    x, y = r * np.cos(t), r * np.sin(t)
    z = an.zeta(x, y, 1.0, mu)
    np.testing.assert_allclose(fn(mu.real, mu.imag, z.real, z.imag, 1.0), x + mu * y, atol=1e-13)
    assert np.all(np.abs(z) >= 1 - 1e-13)
    edge = an.zeta(np.cos(t), np.sin(t), 1.0, mu)
    np.testing.assert_allclose(edge, np.exp(1j * t), atol=1e-13)


@settings(max_examples=30, deadline=None)
@given(C=general())
def test_roots_solve_the_characteristic_equation(C):
    comp = np.linalg.inv(C)
    poly = sp.lambdify((an.mu_c,) + an.COMPLIANCE_SYMBOLS, an.characteristic_polynomial_expr())
    for m in an.characteristic_roots(C):
        assert m.imag > 0
        scale = np.abs(comp).max() * max(1.0, abs(m)) ** 4
        assert abs(poly(m, comp[0, 0], comp[0, 1], comp[0, 2], comp[1, 1], comp[1, 2], comp[2, 2])) <= 1e-12 * scale


def test_isotropic_characteristic_polynomial_is_a_double_root_at_i():
    """Symbolically: for C11 = C22 = lambda + 2 mu, C12 = lambda, C66 = mu the polynomial is
    a11 (mu^2 + 1)^2."""
    lam, mu = sp.symbols("lambda mu_s", positive=True)
    comp = an.compliance_voigt_expr().subs({an.C11: lam + 2 * mu, an.C22: lam + 2 * mu, an.C12: lam,
                                            an.C16: 0, an.C26: 0, an.C66: mu})
    poly = an.characteristic_polynomial_expr().subs(dict(zip(an.COMPLIANCE_SYMBOLS, [comp[i] for i in (0, 1, 2, 4, 5, 8)])))
    assert sp.simplify(poly - comp[0, 0] * (an.mu_c**2 + 1) ** 2) == 0


# ---------------------------------------------------------------- concentration factors

@settings(max_examples=60, deadline=None)
@given(C=orthotropic())
def test_orthotropic_concentration_factor_equals_the_closed_form(C):
    """sigma_thth(a, 0)/sigma_yy under a load along y is 1 + sqrt(2 (sqrt(Ey/Ex) - nu_yx) + Ey/Gxy)
    and sigma_thth(a, 90 deg)/sigma_xx under a load along x is the x <-> y swap."""
    ky, kx = an.orthotropic_concentration_closed_form(C)
    assert an.concentration_factor(C, [[0.0, 0.0], [0.0, 1.0]]) == pytest.approx(ky, rel=1e-11, abs=1e-11)
    edge = an.hole_stress_polar(1.0, math.pi / 2, 1.0, [[1.0, 0.0], [0.0, 0.0]], C)
    assert edge[1, 1] == pytest.approx(kx, rel=1e-11, abs=1e-11)


def test_isotropic_concentration_factors_3_and_3_minus_nu():
    """Isotropic: 3 under a uniaxial load, 3 - nu under the box's load sigma_xx = nu sigma_yy
    (rigid side walls: nu = C12 / C22 = lambda / (lambda + 2 mu))."""
    for lam, mu in ((1.0, 1.0), (0.2, 1.5)):
        C = _isotropic(lam, mu)
        nu = lam / (lam + 2 * mu)
        assert an.concentration_factor(C, [[0.0, 0.0], [0.0, -1.0]]) == pytest.approx(3.0, abs=ANISO_FIELD_ATOL)
        assert an.concentration_factor(C, [[-nu, 0.0], [0.0, -1.0]]) == pytest.approx(3.0 - nu, abs=ANISO_FIELD_ATOL)
        assert an.orthotropic_concentration_closed_form(C) == pytest.approx((3.0, 3.0), abs=1e-12)


# ---------------------------------------------------------------- rotations

def _rot(t):
    return np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])


@settings(max_examples=25, deadline=None)
@given(C=general(), t=st.floats(-math.pi, math.pi), sxx=LOAD, syy=LOAD, sxy=LOAD)
def test_turning_material_and_load_turns_the_field(C, t, sxx, syy, sxy):
    """Objectivity: material and load turned by t give at the turned point the turned stress."""
    R = _rot(t)
    far = np.array([[sxx, sxy], [sxy, syy]])
    p = np.array([1.3, -0.8])
    s0 = an.hole_stress_cartesian(p[0], p[1], 1.0, far, C)
    q = R @ p
    s1 = an.hole_stress_cartesian(q[0], q[1], 1.0, R @ far @ R.T, stiffness.rotate_stiffness(C, t))
    scale = max(np.abs(far).max(), 1e-300)
    np.testing.assert_allclose(s1, R @ s0 @ R.T, rtol=0, atol=1e-11 * scale)


def test_quarter_turn_swaps_x_and_y_and_half_turn_changes_nothing():
    C = np.array([[0.5, 0.3, 0.0], [0.3, 4.0, 0.0], [0.0, 0.0, 0.7]])
    C90 = stiffness.rotate_stiffness(C, math.pi / 2)
    np.testing.assert_allclose(C90, [[4.0, 0.3, 0.0], [0.3, 0.5, 0.0], [0.0, 0.0, 0.7]], atol=1e-15)
    ky, kx = an.orthotropic_concentration_closed_form(C)
    assert an.concentration_factor(C90, [[0.0, 0.0], [0.0, 1.0]]) == pytest.approx(kx, rel=1e-12)
    assert ky != pytest.approx(kx, rel=1e-3)
    C180 = stiffness.rotate_stiffness(C, math.pi)
    np.testing.assert_allclose(C180, C, atol=1e-15)
    r, t = _points(5)
    far = [[0.2, 0.4], [0.4, -1.0]]
    np.testing.assert_allclose(an.hole_stress_polar(r, t + math.pi, 1.0, far, C),
                               an.hole_stress_polar(r, t, 1.0, far, C), atol=ANISO_FIELD_ATOL)


# ---------------------------------------------------------------- validation

@pytest.mark.parametrize("bad, words", [
    ([1.0, 2.0, 0.5], "four numbers"),
    ([1.0, 2.0, 0.5, 0.3, 0.1], "four numbers"),
    ([1.0, float("nan"), 0.5, 0.3], "finite"),
    ([1.0, float("inf"), 0.5, 0.3], "finite"),
    ([1.0, 1.0, 1.5, 0.3], "positive definite"),
    ([1.0, 1.0, 0.5, 0.0], "positive definite"),
    ([-1.0, 1.0, 0.0, 0.3], "positive definite"),
    ("a,b", "four numbers"),
])
def test_bad_moduli_are_refused_by_name(bad, words):
    with pytest.raises(ValueError, match=f"--moduli must be.*{words}|--moduli.*{words}"):
        stiffness.orthotropic_stiffness(bad, name="--moduli")


def test_tensor_voigt_round_trip_and_symmetrization():
    C = stiffness.rotate_stiffness(np.array([[0.5, 0.3, 0.0], [0.3, 4.0, 0.0], [0.0, 0.0, 0.7]]), 0.3)
    np.testing.assert_allclose(stiffness.tensor_to_voigt(stiffness.voigt_to_tensor(C)), C, atol=1e-15)
    T = stiffness.voigt_to_tensor(C)
    T[0, 1, 0, 1] += 0.2          # a minor/major asymmetric part is averaged out
    T[0, 0, 1, 1] += 0.1
    Cs = stiffness.tensor_to_voigt(T)
    assert Cs[2, 2] == pytest.approx(C[2, 2] + 0.05)
    assert Cs[0, 1] == pytest.approx(C[0, 1] + 0.05)
