"""Resolved shear, passing stress and passing strain (theory.dislocation.passing)."""
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings, strategies as st

from tests.reference import sympy_eval
from tests.tolerances import THEORY_IDENTITY_RTOL, THEORY_SYMPY_RTOL
from theory.dislocation import passing
from theory.tools.symbols import E, P, b, h, nu

NU = st.floats(-0.99, 0.99)
H_OVER_B = st.floats(0.1, 10.0)


def test_resolved_shear_magnitude():
    """|tau| = sqrt(3) (1 - nu) P / 4, the magnitude of the signed sigma_x'y' for P > 0, nu < 1."""
    tau = passing.resolved_shear_magnitude_expr()
    assert sp.simplify(tau - sp.sqrt(3) * (1 - nu) * P / 4) == 0
    for nu_value in (-0.5, 0.0, 1 / 3, 0.9):
        signed = float(passing.resolved_shear_expr().subs({nu: nu_value, P: 1}))
        assert float(tau.subs({nu: nu_value, P: 1})) == pytest.approx(abs(signed), rel=1e-15)


def test_passing_stress_and_shear_modulus():
    assert sp.simplify(passing.shear_modulus_expr() - E / (2 * (1 + nu))) == 0
    mu_sym = sp.Symbol("mu_any", positive=True)
    tau_p = passing.passing_stress_expr().subs(E, 2 * (1 + nu) * mu_sym)
    assert sp.simplify(tau_p - mu_sym * b / (8 * sp.pi * (1 - nu) * h)) == 0


def test_critical_load_balances_the_passing_stress():
    P_c = passing.critical_pressure_expr()
    assert sp.simplify(passing.resolved_shear_magnitude_expr().subs(P, P_c) - passing.passing_stress_expr()) == 0
    assert sp.simplify(P_c - E * b / (4 * sp.sqrt(3) * sp.pi * (1 + nu) * (1 - nu)**2 * h)) == 0


def test_chain_of_substitutions_equals_the_closed_form():
    """P_c into |u_yy| = P (1 - nu^2)/E gives (b/h)/(4 sqrt(3) pi (1 - nu)) for every nu, h/b."""
    assert sp.simplify(passing.passing_strain_expr() - passing.passing_strain_closed_form_expr()) == 0
    typed = (b / h) / (4 * sp.sqrt(3) * sp.pi * (1 - nu))
    assert sp.simplify(passing.passing_strain_closed_form_expr() - typed) == 0


def test_papers_value():
    """nu = 1/3, h = b: sqrt(3)/(8 pi) = 0.0689161..."""
    value = passing.passing_strain_expr().subs({nu: sp.Rational(1, 3), h: b})
    assert sp.simplify(value - sp.sqrt(3) / (8 * sp.pi)) == 0
    assert float(passing.passing_strain(1 / 3, 1.0)) == pytest.approx(0.06891611192772, abs=1e-13)
    assert round(100 * float(passing.passing_strain(1 / 3)), 2) == 6.89


@settings(max_examples=40, deadline=None)
@given(NU, H_OVER_B)
def test_numeric_matches_sympy(nu_value, h_over_b):
    point = {nu: nu_value, b: 1.0, h: h_over_b}
    cases = [
        (passing.passing_strain(nu_value, h_over_b), passing.passing_strain_expr(), point),
        (passing.passing_stress_over_mu(nu_value, h_over_b),
         passing.passing_stress_expr() / passing.shear_modulus_expr(), point),
        (passing.critical_pressure_over_E(nu_value, h_over_b), passing.critical_pressure_expr() / E, point),
        (passing.resolved_shear_over_P(nu_value), passing.resolved_shear_magnitude_expr() / P, {nu: nu_value}),
    ]
    for got, expr, values in cases:
        assert float(got) == pytest.approx(sympy_eval(expr, values), rel=THEORY_SYMPY_RTOL)


@settings(max_examples=40, deadline=None)
@given(NU, NU, H_OVER_B)
def test_passing_strain_increases_with_nu(nu1, nu2, h_over_b):
    assume(nu2 - nu1 > 1e-9)   # resolvable in double precision
    assert passing.passing_strain(nu1, h_over_b) < passing.passing_strain(nu2, h_over_b)


@settings(max_examples=40, deadline=None)
@given(NU, H_OVER_B, st.floats(0.1, 10.0))
def test_passing_strain_scales_as_b_over_h(nu_value, h_over_b, factor):
    assert passing.passing_strain(nu_value, h_over_b * factor) == pytest.approx(
        passing.passing_strain(nu_value, h_over_b) / factor, rel=THEORY_IDENTITY_RTOL)


def test_consistency_of_the_numeric_chain():
    """u_P = P_c / E (1 - nu^2) and |tau|(P_c) = tau_P with mu = E/(2(1 + nu)), numerically."""
    nu_value = np.linspace(-0.9, 0.9, 19)
    P_c = passing.critical_pressure_over_E(nu_value, 2.0)
    np.testing.assert_allclose(P_c * (1 - nu_value**2), passing.passing_strain(nu_value, 2.0),
                               rtol=THEORY_IDENTITY_RTOL)
    np.testing.assert_allclose(passing.resolved_shear_over_P(nu_value) * P_c,
                               passing.passing_stress_over_mu(nu_value, 2.0) / (2 * (1 + nu_value)),
                               rtol=THEORY_IDENTITY_RTOL)


def test_closed_form_string_parses():
    expr = sp.sympify(passing.PASSING_STRAIN_CLOSED_FORM, locals={"b": b, "h": h, "nu": nu})
    assert sp.simplify(expr - passing.passing_strain_expr()) == 0
    assert math.isclose(float(expr.subs({b: 1, h: 1, nu: 0})), 1 / (4 * math.sqrt(3) * math.pi))


@pytest.mark.parametrize("args, message", [
    ((1.0, 1.0), r"^nu must lie in the open interval \(-1.0, 1.0\)"),
    ((-1.5, 1.0), r"^nu must lie in the open interval"),
    ((np.nan, 1.0), r"^nu must be finite"),
    ((0.3, 0.0), r"^h_over_b must be > 0"),
    ((0.3, -2.0), r"^h_over_b must be > 0"),
    ((0.3, np.inf), r"^h_over_b must be finite"),
])
def test_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        passing.passing_strain(*args)
