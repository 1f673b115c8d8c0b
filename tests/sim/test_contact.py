"""sim.contact: the Hertzian prefactors and the power-law kernels with their derivatives."""
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.contact import check_law, contact_prefactors, pair_potential, power_law, wall_potential
from tests.tolerances import CONTACT_SYMPY_RTOL

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)
ALPHAS = st.one_of(st.sampled_from([2.5, 3.5]), st.floats(2.01, 6.0))


def _sympy_power_law(delta, c, alpha):
    """v = c delta^alpha and its first two derivatives, from sympy's exact differentiation (30 digits)."""
    d = sp.Symbol("delta", positive=True)
    expr = sp.Float(c, 30) * d ** sp.Float(alpha, 30)
    at = {d: sp.Float(delta, 30)}
    return tuple(float(e.evalf(30, subs=at)) for e in (expr, sp.diff(expr, d), sp.diff(expr, d, 2)))


def test_prefactors_default_values():
    """E = 1, nu = 1/3: D = 4/3, so c_pp = sqrt(2) / (20/3) = 3 sqrt(2)/20 and c_pw = 2/(5 * 2/3) = 3/5."""
    c_pp, c_pw = contact_prefactors()
    assert c_pp == pytest.approx(3.0 * math.sqrt(2.0) / 20.0, rel=1e-15)
    assert c_pw == pytest.approx(0.6, rel=1e-15)


@SETTINGS
@given(E=st.floats(1e-3, 1e3), nu=st.floats(-0.99, 0.99), R=st.floats(0.1, 10.0))
def test_prefactors_formula_and_ratio(E, nu, R):
    """c_pp = sqrt(2R)/(5D), D = 3(1 - nu^2)/(2E); the wall is twice as stiff per D (D' = D/2) and
    sees R instead of R/2, so c_pw / c_pp = 2 sqrt(2) whatever E, nu, R."""
    c_pp, c_pw = contact_prefactors(E, nu, R)
    D = 3.0 * (1.0 - nu ** 2) / (2.0 * E)
    assert c_pp == pytest.approx(math.sqrt(2.0 * R) / (5.0 * D), rel=1e-14)
    assert c_pw / c_pp == pytest.approx(2.0 * math.sqrt(2.0), rel=1e-14)


@pytest.mark.parametrize("kwargs, name", [
    (dict(E=0.0), "E"), (dict(E=-1.0), "E"), (dict(E=math.inf), "E"), (dict(E=math.nan), "E"),
    (dict(nu=1.0), "nu"), (dict(nu=-1.0), "nu"), (dict(nu=math.nan), "nu"),
    (dict(R=0.0), "R"), (dict(R=-2.0), "R"),
])
def test_prefactors_reject_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} "):
        contact_prefactors(**kwargs)


@pytest.mark.parametrize("alpha", [2.0, 1.5, math.nan, math.inf])
def test_check_law_rejects_alpha_at_or_below_two(alpha):
    """alpha <= 2 would make the Hessian jump (or diverge) at contact."""
    with pytest.raises(ValueError, match="alpha"):
        check_law(1.0, alpha, 0.2, 0.6)


@SETTINGS
@given(delta=st.floats(1e-8, 3.0), c=st.floats(1e-3, 10.0), alpha=ALPHAS)
def test_power_law_matches_sympy(delta, c, alpha):
    """(v, dv/ddelta, d2v/ddelta2) against sympy's exact derivatives of c delta^alpha."""
    got = power_law(delta, c, alpha)
    want = _sympy_power_law(delta, c, alpha)
    np.testing.assert_allclose(got, want, rtol=CONTACT_SYMPY_RTOL, atol=0.0)


@pytest.mark.parametrize("alpha", [2.5, 3.5, 2.01])
def test_power_law_vanishes_out_of_contact_and_continuously_at_contact(alpha):
    """delta <= 0: all zero. delta -> 0+: all finite and -> 0 (alpha - 2 > 0), so U is C^2."""
    assert power_law(0.0, 1.0, alpha) == (0.0, 0.0, 0.0)
    assert power_law(-1e-3, 1.0, alpha) == (0.0, 0.0, 0.0)
    assert power_law(math.nan, 1.0, alpha) == (0.0, 0.0, 0.0)
    tiny, small = power_law(1e-300, 1.0, alpha), power_law(1e-10, 1.0, alpha)
    assert all(math.isfinite(x) and 0.0 <= x <= y for x, y in zip(tiny, small))
    assert tiny[2] == pytest.approx(alpha * (alpha - 1.0) * 1e-300 ** (alpha - 2.0), rel=1e-12)


@SETTINGS
@given(r=st.floats(0.05, 3.0), alpha=ALPHAS, R=st.floats(0.5, 1.5))
def test_pair_potential_is_the_paper_law(r, alpha, R):
    """V_pp(r) = c (2R - r)^alpha for r <= 2R, else 0; dV/dr = -dv/ddelta, d2V/dr2 = +d2v/ddelta2."""
    c = 0.3
    phi, dphi, d2phi = pair_potential(r, R, alpha, c)
    d = 2.0 * R - r
    if d <= 0.0:
        assert (phi, dphi, d2phi) == (0.0, 0.0, 0.0)
        return
    want = _sympy_power_law(d, c, alpha)
    np.testing.assert_allclose([phi, -dphi, d2phi], want, rtol=CONTACT_SYMPY_RTOL, atol=0.0)
    assert dphi < 0.0 < d2phi  # repulsive and convex


@SETTINGS
@given(h=st.floats(-0.5, 2.0), alpha=ALPHAS, R=st.floats(0.5, 1.5))
def test_wall_potential_is_the_paper_law(h, alpha, R):
    """V_pw(h) = c (R - h)^alpha for h <= R (h signed: a centre past the wall has h < 0), else 0."""
    c = 0.6
    phi, dphi, d2phi = wall_potential(h, R, alpha, c)
    d = R - h
    if d <= 0.0:
        assert (phi, dphi, d2phi) == (0.0, 0.0, 0.0)
        return
    want = _sympy_power_law(d, c, alpha)
    np.testing.assert_allclose([phi, -dphi, d2phi], want, rtol=CONTACT_SYMPY_RTOL, atol=0.0)
