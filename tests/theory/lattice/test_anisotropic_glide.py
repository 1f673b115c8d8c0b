"""The anisotropic glide force and passing estimate (theory.lattice.anisotropic_glide): the energy factor's
isotropic limit, the orthotropic closed form against the dislocation's own field, that field
against the isotropic edge dislocation, the passing stress and strain."""
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from tests.reference import edge_dislocation_displacement
from tests.tolerances import ANISO_FD_ATOL, ANISO_FIELD_ATOL
from theory.lattice import anisotropic as an
from theory.lattice import stiffness
from theory.lattice import anisotropic_glide as ag
from theory.dislocation.glide import paper_glide_frame_expr
from theory.tools.symbols import b, h, nu, phi

ISO = np.array([[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]])     # lambda = mu = 1, nu = 1/3


@st.composite
def orthotropic(draw):
    c11, c22, c66 = (draw(st.floats(0.05, 5.0)) for _ in range(3))
    t = draw(st.floats(-0.95, 0.95))
    c12 = t * math.sqrt(c11 * c22)
    return np.array([[c11, c12, 0.0], [c12, c22, 0.0], [0.0, 0.0, c66]])


def test_isotropic_energy_factor_is_mu_over_one_minus_plane_strain_nu():
    """K = 2 mu (lambda + mu)/(lambda + 2 mu) = mu / (1 - nu') with nu' = lambda / (2 (lambda + mu))
    (plane strain) = mu (1 + nu) with the 2D nu = lambda / (lambda + 2 mu); the paper's
    mu / (1 - nu) with the 2D nu is 1 / (1 - nu^2) times it (9/8 at lambda = mu, nu = 1/3)."""
    lam, mu = sp.symbols("lambda mu", positive=True)
    K = ag.isotropic_energy_factor_expr()
    assert sp.simplify(K - mu / (1 - lam / (2 * (lam + mu)))) == 0
    nu2 = lam / (lam + 2 * mu)
    assert sp.simplify(K - mu * (1 + nu2)) == 0
    assert sp.simplify((mu / (1 - nu2) / K).subs(lam, mu)) == sp.Rational(9, 8)


@settings(max_examples=40, deadline=None)
@given(C=orthotropic(), t=st.floats(0.0, math.pi))
def test_orthotropic_energy_factor_closed_form_equals_the_field(C, t):
    """K_x cos^2 + K_y sin^2 (Hirth & Lothe's closed form) equals 2 pi s b.t(s) / b^2 from the
    dislocation's own anisotropic stress field, for b at any angle."""
    b_2 = [math.cos(t), math.sin(t)]
    assert ag.energy_factor(C, t) == pytest.approx(ag.energy_factor_from_field(C, b_2), rel=1e-10)


def _fd_stress(x, y, b_2, C, nu3, h=1e-4):
    """Stress of the reference (Hirth & Lothe) isotropic edge dislocation by central differences of
    its displacement, Hooke's law with the 2D stiffness C."""
    def u(px, py):
        return edge_dislocation_displacement(np.array([[px, py]]), b_2, nu=nu3)[0]
    dux = (u(x + h, y) - u(x - h, y)) / (2 * h)
    duy = (u(x, y + h) - u(x, y - h)) / (2 * h)
    e = np.array([dux[0], duy[1], dux[1] + duy[0]])      # e_xx, e_yy, 2 e_xy
    s = C @ e
    return np.array([[s[0], s[2]], [s[2], s[1]]])


@pytest.mark.parametrize("lam, mu", [(1.0, 1.0), (0.3, 2.0)])
def test_isotropic_dislocation_field_is_the_edge_dislocation(lam, mu):
    """The field of ``dislocation_stress`` for an isotropic stiffness (the double root, interpolated)
    equals the stress of the isotropic edge dislocation (same Burgers circuit), plane-strain
    nu' = lambda / (2 (lambda + mu))."""
    C = np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])
    nu3 = lam / (2 * (lam + mu))
    b_2 = [math.cos(1.0), math.sin(1.0)]
    for x, y in ((1.0, 0.3), (-0.7, 1.2), (0.4, -2.0)):
        np.testing.assert_allclose(ag.dislocation_stress(x, y, b_2, C), _fd_stress(x, y, b_2, C, nu3),
                                   rtol=0, atol=1e-7)


def test_dislocation_field_turns_with_the_material():
    C = np.array([[0.5, 0.3, 0.0], [0.3, 4.0, 0.0], [0.0, 0.0, 0.7]])
    t = 0.7
    R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    p, b_2 = np.array([0.8, -1.1]), np.array([0.6, 0.8])
    s0 = ag.dislocation_stress(p[0], p[1], b_2, C)
    q = R @ p
    s1 = ag.dislocation_stress(q[0], q[1], R @ b_2, stiffness.rotate_stiffness(C, t))
    np.testing.assert_allclose(s1, R @ s0 @ R.T, atol=ANISO_FIELD_ATOL)


def test_dislocation_field_is_in_equilibrium():
    C = stiffness.rotate_stiffness(np.array([[0.5, 0.3, 0.0], [0.3, 4.0, 0.0], [0.0, 0.0, 0.7]]), 0.4)
    hh = 1e-3
    for x, y in ((1.0, 0.5), (-0.6, 1.4)):
        d_x = (ag.dislocation_stress(x + hh, y, [1.0, 0.0], C) - ag.dislocation_stress(x - hh, y, [1.0, 0.0], C)) / (2 * hh)
        d_y = (ag.dislocation_stress(x, y + hh, [1.0, 0.0], C) - ag.dislocation_stress(x, y - hh, [1.0, 0.0], C)) / (2 * hh)
        np.testing.assert_allclose(d_x[:, 0] + d_y[:, 1], 0.0, atol=ANISO_FD_ATOL)


def test_isotropic_passing_stress_is_K_b_over_8_pi_h():
    """Both lobes of the isotropic interaction reach K b / (8 pi h) at s = +-(1 + sqrt 2) h."""
    for hb in (1.0, 2.5):
        ps = ag.passing_stress(ISO, ag.GLIDE_ANGLE, hb)
        want = (4.0 / 3.0) / (8 * math.pi * hb)
        assert ps["tau_pair"] == pytest.approx(want, rel=1e-9)
        assert ps["tau_largest"] == pytest.approx(want, rel=1e-6)
        assert ps["tau_estimate"] == pytest.approx(want, rel=1e-12)
        assert ps["s_pair"] == pytest.approx((1 + math.sqrt(2)) * hb, rel=1e-5)


def test_isotropic_passing_strain_closed_form():
    """At isotropy the passing strain is (b/h)(1 + nu)/(4 sqrt(3) pi) at 60 deg (2D nu), 1/(3 sqrt(3) pi)
    = 6.13 % at nu = 1/3 against the paper's sqrt(3)/(8 pi) = 6.89 %."""
    lam, mu = sp.symbols("lambda mu", positive=True)
    e = ag.passing_strain_expr().subs({an.C11: lam + 2 * mu, an.C22: lam + 2 * mu, an.C12: lam,
                                       an.C66: mu, phi: sp.pi / 3})
    for lv, mv in ((1, 1), (2, 3), (sp.Rational(1, 5), 7)):     # exact: sqrt((l + 2 m)^2) evaluates
        nu2 = sp.Rational(lv) / (lv + 2 * mv)
        assert sp.simplify(e.subs({lam: lv, mu: mv}) - (b / h) * (1 + nu2) / (4 * sp.sqrt(3) * sp.pi)) == 0
    assert ag.passing_strain_estimate(ISO) == pytest.approx(1 / (3 * math.sqrt(3) * math.pi), rel=1e-12)
    ex = ag.passing_strain_exact(ISO)
    assert ex["strain_pair"] == pytest.approx(ex["strain_estimate"], rel=1e-9)


def test_box_glide_frame_is_the_isotropic_one_with_nu_the_lateral_ratio():
    """sigma = -P [[C12/C22, 0], [0, 1]] in the glide frame equals the paper's with nu = C12 / C22."""
    got = ag.box_glide_frame_expr().subs(phi, sp.pi / 3)
    want = paper_glide_frame_expr().subs(nu, an.C12 / an.C22)
    assert (got - want).applyfunc(sp.simplify) == sp.zeros(2, 2)
    np.testing.assert_allclose(ag.box_glide_frame(ISO)[0, 1], -math.sqrt(3) / 4 * (1 - 1 / 3), rtol=1e-12)


def test_hole_resolved_shear_far_away_is_the_box_value():
    C = np.array([[0.5, 0.3, 0.0], [0.3, 4.0, 0.0], [0.0, 0.0, 0.7]])
    far = -np.array([[0.3 / 4.0, 0.0], [0.0, 1.0]])
    got = ag.hole_resolved_shear(1e7, 3e6, 1.0, far, C)
    assert got == pytest.approx(ag.box_glide_frame(C)[0, 1], rel=1e-9)


def test_non_orthotropic_or_unloaded_stiffness_is_refused():
    with pytest.raises(ValueError, match="orthotropic"):
        ag.energy_factor(stiffness.rotate_stiffness(np.diag([1.0, 2.0, 0.5]), 0.3))
    with pytest.raises(ValueError, match="C22 > C12"):
        ag.passing_strain_estimate(np.array([[4.0, 1.5, 0.0], [1.5, 1.0, 0.0], [0.0, 0.0, 1.0]]))


def test_pair_passing_stress_is_the_largest_lobe_on_the_path():
    """A dislocation's stress is odd in the position (homogeneous of degree -1, centrosymmetric
    elasticity): sigma(-s, h) = -sigma(s, -h). On the partner's plane -h the pair starts at the
    stable zero s* (sigma1 = 0, rising) reached from s = 0 and passes at the largest sigma1 beyond
    it: checked on a fine grid; never above the largest |sigma| on the planes."""
    C = np.array([[0.33417, 0.33997, 0.0], [0.33997, 1.0, 0.0], [0.0, 0.0, 0.33553]])
    Cg = stiffness.rotate_stiffness(C, -ag.GLIDE_ANGLE)
    s = np.linspace(0.1, 5.0, 7)
    np.testing.assert_allclose(ag.dislocation_stress(-s, 1.0, [1.0, 0.0], Cg),
                               -ag.dislocation_stress(s, -1.0, [1.0, 0.0], Cg), atol=ANISO_FIELD_ATOL)
    ps = ag.passing_stress(C)
    grid = np.linspace(-20.0, 20.0, 40001)
    sig = ag.dislocation_stress(grid, -1.0, [1.0, 0.0], Cg)[:, 0, 1]
    k = np.argmin(np.abs(grid - ps["s_stable"]))
    assert abs(sig[k]) < 0.05 * np.abs(sig).max()            # s* is (next to) a zero of sigma1
    assert ps["tau_pair"] == pytest.approx(sig[grid >= ps["s_stable"]].max(), rel=1e-6)
    assert ps["tau_pair"] <= ps["tau_largest"]
