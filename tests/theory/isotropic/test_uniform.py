"""The uniform solution of the compressed box (theory.isotropic.uniform)."""
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from tests.strategies import loads
from tests.reference import sympy_eval
from tests.tolerances import THEORY_SYMPY_RTOL
from theory.isotropic import uniform
from theory.tools.symbols import E, P, nu

NU = st.floats(-0.99, 0.99)
LOAD = loads(-10.0, 10.0)


def test_stress_from_boundary_conditions_is_the_papers():
    """u_xx = 0, sigma_yy = -P, sigma_xy = 0 with Hooke's law give sigma_xx = -nu P (paper)."""
    expected = sp.Matrix([[-nu * P, 0], [0, -P]])
    assert (uniform.uniform_stress_expr() - expected).applyfunc(sp.simplify) == sp.zeros(2, 2)


def test_strain_follows_from_hooke():
    """u_xx = u_xy = 0 and u_yy = -P (1 - nu^2)/E follow from Hooke with those stresses."""
    u = uniform.uniform_strain_expr()
    assert sp.simplify(u[0, 0]) == 0
    assert sp.simplify(u[0, 1]) == 0 and sp.simplify(u[1, 0]) == 0
    assert sp.simplify(u[1, 1] + P * (1 - nu**2) / E) == 0


def test_hooke_law_is_the_2d_isotropic_one():
    """u_xx = (sigma_xx - nu sigma_yy)/E, u_xy = (1 + nu) sigma_xy / E = sigma_xy / (2 mu)."""
    s = sp.symbols("s0:3", real=True)
    u = uniform.hooke_strain_expr(sp.Matrix([[s[0], s[2]], [s[2], s[1]]]))
    assert sp.simplify(u[0, 0] - (s[0] - nu * s[1]) / E) == 0
    assert sp.simplify(u[1, 1] - (s[1] - nu * s[0]) / E) == 0
    assert sp.simplify(u[0, 1] - s[2] / (2 * E / (2 * (1 + nu)))) == 0


@settings(max_examples=40, deadline=None)
@given(LOAD, NU)
def test_numeric_matches_sympy(P_value, nu_value):
    got = uniform.uniform_stress(P_value, nu_value)
    want = sympy_eval(uniform.uniform_stress_expr(), {P: P_value, nu: nu_value})
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL, atol=0)
    got = uniform.uniform_strain(P_value, nu_value, 2.0)
    want = sympy_eval(uniform.uniform_strain_expr(), {P: P_value, nu: nu_value, E: 2.0})
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL, atol=0)


def test_vectorized_shapes():
    assert uniform.uniform_stress(np.ones((3, 4)), 0.2).shape == (3, 4, 2, 2)
    assert uniform.uniform_strain([1.0, 2.0], [[0.1], [0.2]]).shape == (2, 2, 2, 2)


@pytest.mark.parametrize("kwargs, name", [
    ({"P_load": 1.0, "nu_value": 1.0}, "nu"),
    ({"P_load": 1.0, "nu_value": -1.0}, "nu"),
    ({"P_load": np.nan, "nu_value": 0.3}, "P"),
    ({"P_load": 1.0, "nu_value": np.inf}, "nu"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        uniform.uniform_stress(**kwargs)


def test_bad_young_modulus():
    with pytest.raises(ValueError, match=r"^E must be > 0"):
        uniform.uniform_strain(1.0, 0.3, 0.0)
