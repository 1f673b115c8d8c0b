"""Elastic constants of the triangular contact lattice from the lattice sum (theory.lattice.lattice_moduli)
and the pre-compressed Hertz lattice (theory.lattice.compressed_lattice)."""
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings, strategies as st

from tests.reference import hertz_lattice_stress, sympy_eval
from tests.tolerances import (LATTICE_FD_RTOL, LATTICE_FD_STEP, SELF_CONSISTENT_ATOL,
                              THEORY_IDENTITY_RTOL, THEORY_SYMPY_RTOL)
from theory.lattice import compressed_lattice as cl
from theory.lattice import lattice_moduli as lm
from theory.dislocation.passing import passing_strain
from theory.tools.symbols import a, alpha, c, delta, f, f_b, k, k_b

S3 = sp.sqrt(3)


def _tensor(C44):
    """4x4 Matrix -> dict (i, j, k, l) -> entry."""
    return {(i, j, kk, ll): C44[2 * i + j, 2 * kk + ll]
            for i in range(2) for j in range(2) for kk in range(2) for ll in range(2)}


def test_linear_springs_give_the_papers_constants():
    """f = 0: E = 2k/sqrt(3), nu = 1/3, mu = sqrt(3) k/4 (and K = sqrt(3) k/2), from the sum."""
    K_val, mu_val, nu_val, E_val = lm.linear_spring_moduli_expr()
    assert sp.simplify(E_val - 2 * k / S3) == 0
    assert sp.simplify(nu_val - sp.Rational(1, 3)) == 0
    assert sp.simplify(mu_val - S3 * k / 4) == 0
    assert sp.simplify(K_val - S3 * k / 2) == 0


def test_precompressed_moduli_confirm_the_claim():
    """The brief's K = (sqrt3/2)(k + f/a), mu = (sqrt3/4)(k - 3f/a), nu = (ka + 5f)/(3ka - f)
    agree with the lattice sum (incremental Cauchy-stress moduli about the hydrostatic prestress)."""
    got = lm.precompressed_moduli_expr()[:3, 0]
    assert (got - lm.spec_claimed_moduli_expr()).applyfunc(sp.simplify) == sp.zeros(3, 1)


def test_equilateral_prestress_is_hydrostatic():
    """sigma0 = -(sqrt(3) f / a) I: repulsive bonds compress (tension-positive convention)."""
    s0 = lm.prestress_expr().subs(lm.equilateral_subs())
    assert (s0 + S3 * f / a * sp.eye(2)).applyfunc(sp.simplify) == sp.zeros(2, 2)


def test_equilateral_tangent_is_isotropic_and_fully_symmetric():
    """C = lambda d d + mu (d d + d d) with lambda = (sqrt3/4)(k + 5 f/a), mu = (sqrt3/4)(k - 3 f/a)."""
    lam = S3 / 4 * (k + 5 * f / a)
    mu_val = S3 / 4 * (k - 3 * f / a)
    d = sp.eye(2)
    C = _tensor(lm.equilateral_tangent_expr())
    for (i, j, kk, ll), value in C.items():
        iso = lam * d[i, j] * d[kk, ll] + mu_val * (d[i, kk] * d[j, ll] + d[i, ll] * d[j, kk])
        assert sp.simplify(value - iso) == 0


def test_anisotropic_prestress_breaks_the_symmetries_as_expected():
    """Unequal bond forces: a rigid rotation H = W = [[0, -w], [w, 0]] only turns the prestress,
    d sigma = W sigma0 - sigma0 W != 0 (C loses minor symmetry in (k, l)), and the volume term
    -tr(H) sigma0 makes C_xxyy != C_yyxx (C loses major symmetry)."""
    subs = {lm.e1x: a, lm.e1y: 0, lm.e2x: a / 2, lm.e2y: S3 * a / 2}
    C = lm.lattice_tangent_expr().subs(subs)
    s0 = lm.prestress_expr().subs(subs)
    w = sp.Symbol("w", real=True)
    W = sp.Matrix([[0, -w], [w, 0]])
    dH = [W[0, 0], W[0, 1], W[1, 0], W[1, 1]]
    d_sigma = sp.Matrix(2, 2, lambda i, j: sum(C[2 * i + j, q] * dH[q] for q in range(4)))
    assert (d_sigma - (W * s0 - s0 * W)).applyfunc(sp.simplify) == sp.zeros(2, 2)
    assert sp.simplify((W * s0 - s0 * W)[0, 1]) != 0           # unequal forces: nonzero
    major = sp.simplify(C[0, 3] - C[3, 0])                     # C_xxyy - C_yyxx
    numeric_major = major.subs({a: 1, f_b[0]: 0.3, f_b[1]: 0.1, f_b[2]: 0.1,
                                k_b[0]: 1, k_b[1]: 2, k_b[2]: 2})
    assert abs(float(numeric_major)) > 1e-3


def test_isotropic_projection_of_an_isotropic_tensor():
    lam, mu_val = sp.symbols("lam mu_v", real=True)
    d = sp.eye(2)
    C44 = sp.Matrix(4, 4, lambda p, q: lam * d[p // 2, p % 2] * d[q // 2, q % 2]
                    + mu_val * (d[p // 2, q // 2] * d[p % 2, q % 2] + d[p // 2, q % 2] * d[p % 2, q // 2]))
    K_val, mu_got = lm.project_isotropic_expr(C44)
    assert sp.simplify(K_val - (lam + mu_val)) == 0 and sp.simplify(mu_got - mu_val) == 0


LATTICE_STATE = st.tuples(st.floats(1.80, 1.99), st.floats(-0.1, 0.1), st.floats(0.85, 1.0),
                          st.floats(-0.05, 0.05), st.sampled_from([2.0, 2.5, 3.5]))


@settings(max_examples=25, deadline=None)
@given(LATTICE_STATE)
def test_tangent_matches_finite_differences_of_the_nonlinear_lattice_sum(state):
    """C from the sympy sum == central differences of the Cauchy stress of a lattice with the
    nonlinear Hertz force law (tests/reference.py), for random compressed, sheared lattices."""
    length, tilt, height, skew, alpha_value = state
    e1 = np.array([length, skew])
    e2 = np.array([0.5 * length + tilt, math.sqrt(3) / 2 * length * height])
    bonds = [e1, e2, e2 - e1]
    overlap = np.array([2.0 - np.hypot(*v) for v in bonds])
    assume(np.all(overlap > 1e-3))     # every bond in contact: the force law is smooth there
    C = lm.lattice_tangent(e1, e2, cl.hertz_force(overlap, 1.0, alpha_value),
                           cl.hertz_stiffness(overlap, 1.0, alpha_value))
    fd = np.empty((2, 2, 2, 2))
    for kk in range(2):
        for ll in range(2):
            dH = np.zeros((2, 2))
            dH[kk, ll] = LATTICE_FD_STEP
            plus = hertz_lattice_stress(e1, e2, dH, alpha_value)
            minus = hertz_lattice_stress(e1, e2, -dH, alpha_value)
            fd[:, :, kk, ll] = (plus - minus) / (2 * LATTICE_FD_STEP)
    np.testing.assert_allclose(C, fd, rtol=LATTICE_FD_RTOL, atol=LATTICE_FD_RTOL * np.abs(C).max())


@settings(max_examples=25, deadline=None)
@given(st.floats(0.1, 5.0), st.floats(-0.19, 0.32), st.floats(0.5, 3.0))
def test_precompressed_numeric_matches_sympy(k_value, t, a_value):
    f_value = t * k_value * a_value
    got = lm.precompressed_moduli(k_value, f_value, a_value)
    want = sympy_eval(lm.precompressed_moduli_expr(), {k: k_value, f: f_value, a: a_value})[:, 0]
    np.testing.assert_allclose(got, want, rtol=THEORY_SYMPY_RTOL)
    C = lm.lattice_tangent([a_value, 0.0], [a_value / 2, math.sqrt(3) / 2 * a_value],
                           [f_value] * 3, [k_value] * 3)
    np.testing.assert_allclose(lm.isotropic_moduli(C), got, rtol=1e-11)
    np.testing.assert_allclose(lm.tangent_asymmetry(C), 0.0, atol=1e-14)


def test_hertz_law_derivatives():
    """F = dV/d delta and k = d^2V/d delta^2 for V = c delta^alpha; numeric vs central differences."""
    V = cl.hertz_energy_expr()
    assert sp.simplify(cl.hertz_force_expr() - c * alpha * delta**(alpha - 1)) == 0
    assert sp.simplify(cl.hertz_force_expr() - sp.diff(V, delta)) == 0
    assert sp.simplify(cl.hertz_stiffness_expr() - c * alpha * (alpha - 1) * delta**(alpha - 2)) == 0
    d = np.array([0.01, 0.05, 0.2])
    step = 1e-6
    for alpha_value in (2.0, 2.5, 3.5):
        fd = (cl.hertz_force(d + step, 0.7, alpha_value) - cl.hertz_force(d - step, 0.7, alpha_value)) / (2 * step)
        np.testing.assert_allclose(cl.hertz_stiffness(d, 0.7, alpha_value), fd, rtol=1e-7)
    assert float(cl.hertz_force(0.0, 1.0, 2.5)) == 0.0 and float(cl.hertz_stiffness(0.0, 1.0, 2.5)) == 0.0
    assert float(cl.hertz_stiffness(0.0, 1.0, 2.0)) == 2.0


def test_force_ratio_and_nu_eff():
    """t = f/(k l) = eps_b/((alpha - 1)(1 - eps_b)); nu_eff(0) = 1/3 (linear-spring value)."""
    e = cl.eps_b
    assert sp.simplify(cl.force_ratio_expr() - e / ((alpha - 1) * (1 - e))) == 0
    t = e / ((alpha - 1) * (1 - e))
    assert sp.simplify(cl.nu_eff_expr() - (1 + 5 * t) / (3 - t)) == 0
    assert float(cl.nu_eff(0.0, 2.5)) == pytest.approx(1 / 3, rel=1e-15)


@pytest.mark.parametrize("alpha_value", [2.0, 2.5, 3.5])
def test_nu_eff_agrees_with_the_moduli_of_hertz_bonds(alpha_value):
    """nu_eff(eps_b) == nu of precompressed_moduli with the Hertz f, k at overlap 2R eps_b, a = 2R(1 - eps_b)."""
    eps = np.array([0.005, 0.03, 0.06, 0.1])
    overlap = 2.0 * eps
    k_val = cl.hertz_stiffness(overlap, 0.3, alpha_value)
    f_val = cl.hertz_force(overlap, 0.3, alpha_value)
    nu_direct = lm.precompressed_moduli(k_val, f_val, 2.0 * (1 - eps))[..., 2]
    np.testing.assert_allclose(cl.nu_eff(eps, alpha_value), nu_direct, rtol=THEORY_IDENTITY_RTOL)
    assert np.all(np.diff(cl.nu_eff(eps, alpha_value)) > 0)          # compression stiffens nu


@pytest.mark.parametrize("alpha_value", [2.0, 2.5, 3.5])
def test_shear_instability_strain(alpha_value):
    """At eps_b = (alpha - 1)/(alpha + 2): f/(k l) = 1/3, so mu = 0 and nu_eff -> 1."""
    eps_star = float(cl.max_bond_strain(alpha_value))
    t = float(cl.force_ratio_expr().subs({cl.eps_b: eps_star, alpha: alpha_value}))
    assert t == pytest.approx(1 / 3, rel=1e-14)
    assert float(cl.nu_eff(eps_star * (1 - 1e-9), alpha_value)) == pytest.approx(1.0, abs=1e-7)


def test_passing_strain_with_the_compressed_nu():
    eps = np.array([0.0, 0.02, 0.06])
    np.testing.assert_allclose(cl.passing_strain_compressed(eps, 2.5),
                               passing_strain(cl.nu_eff(eps, 2.5)), rtol=1e-15)
    assert float(cl.passing_strain_compressed(0.0)) == pytest.approx(math.sqrt(3) / (8 * math.pi), rel=1e-13)


@pytest.mark.parametrize("alpha_value", [2.0, 2.5, 3.5])
def test_self_consistent_passing_strain_solves_its_equation(alpha_value):
    eps = cl.self_consistent_passing_strain(alpha_value)
    assert eps == pytest.approx(float(cl.passing_strain_compressed(eps, alpha_value)), abs=SELF_CONSISTENT_ATOL)
    assert eps > math.sqrt(3) / (8 * math.pi)        # nu_eff > 1/3 under compression
    grid = np.linspace(0.0, eps, 200)[:-1]           # and it is the first crossing
    assert np.all(grid < cl.passing_strain_compressed(grid, alpha_value))


def test_box_state_has_tangential_horizontal_bonds():
    """Side walls at W = 2Rm keep the horizontal bonds at exactly 2R: no force, no stiffness (alpha > 2)."""
    e1, e2, f3, k3 = cl.box_lattice_state(np.array([0.02, 0.06]), 2.5)
    assert np.all(f3[:, 0] == 0) and np.all(k3[:, 0] == 0)
    assert np.all(f3[:, 1:] > 0)
    np.testing.assert_allclose(f3[:, 1], f3[:, 2], rtol=1e-15)       # mirror-symmetric inclined bonds
    np.testing.assert_allclose(np.hypot(*e2.T), np.sqrt(1 + 3 * (1 - np.array([0.02, 0.06]))**2))


def test_box_moduli_limits():
    """eps_y -> 0: only the inclined bonds act; their incremental sigma_xx/sigma_yy under u_xx = 0
    tends to cot^2(60 deg) = 1/3 and the isotropic projection to nu = 1/3 (Cauchy relation); the
    anisotropic prestress breaks the tangent's symmetries by an amount growing with eps_y."""
    out = cl.box_moduli(np.array([1e-6, 0.02, 0.06]), 2.5)
    assert out["lateral_ratio"][0] == pytest.approx(1 / 3, abs=1e-5)
    assert out["nu"][0] == pytest.approx(1 / 3, abs=1e-5)
    assert np.all(np.diff(out["minor_asymmetry"]) > 0) and out["minor_asymmetry"][0] < 1e-5
    assert np.all(np.diff(out["nu"]) > 0)


@pytest.mark.parametrize("call, message", [
    (lambda: cl.hertz_force(0.1, 1.0, 1.5), r"^alpha must be >= 2"),
    (lambda: cl.hertz_force(-0.1, 1.0, 2.5), r"^delta must be >= 0"),
    (lambda: cl.hertz_stiffness(0.1, 0.0, 2.5), r"^c must be > 0"),
    (lambda: cl.nu_eff(0.34, 2.5), r"^bond_strain must be < \(alpha - 1\)/\(alpha \+ 2\)"),
    (lambda: cl.nu_eff(-0.01, 2.5), r"^bond_strain must be >= 0"),
    (lambda: cl.box_moduli(0.0), r"^eps_y must be > 0"),
    (lambda: cl.box_lattice_state(1.0), r"^eps_y must lie in \[0, 1\)"),
    (lambda: cl.self_consistent_passing_strain(2.5, -1.0), r"^h_over_b must be > 0"),
    (lambda: lm.precompressed_moduli(1.0, 0.4, 1.0), r"^f must lie in \(-k a / 5, k a / 3\)"),
    (lambda: lm.precompressed_moduli(0.0, 0.0, 1.0), r"^k must be > 0"),
    (lambda: lm.precompressed_moduli(1.0, 0.0, np.nan), r"^a must be finite"),
    (lambda: lm.lattice_tangent([1, 0], [1, 0], [0] * 3, [1] * 3), r"^e1_2, e2_2 must span"),
    (lambda: lm.lattice_tangent([1, 0], [0, 1], [0] * 2, [1] * 3), r"^f_3 and k_3 must have shape"),
    (lambda: lm.isotropic_moduli(np.zeros((2, 2))), r"^C_2222 must have shape"),
])
def test_bad_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()
