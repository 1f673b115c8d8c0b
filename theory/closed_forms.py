"""The closed forms the summary quotes, as sympy strings (in nu and b/h, b = |Burgers vector|,
h = dipole height; ``(1 - nu)`` is kept as written in the paper).

Each is its expression factored and simplified, which takes seconds: :mod:`theory.compiled` builds
them once per version of the theory sources and caches them with the numeric code.
"""
from __future__ import annotations

import sympy as sp

from theory.dislocation import glide, passing
from theory.isotropic import kirsch
from theory.lattice import lattice_moduli
from theory.tools.symbols import E, P, b, h, k, nu


def _closed(expr: sp.Expr) -> str:
    """sympy string of the factored expression, with nu - 1 written as -(1 - nu)."""
    one_minus_nu = sp.Symbol("(1 - nu)", positive=True)
    return sp.sstr(sp.factor(sp.simplify(expr)).xreplace({nu - 1: -one_minus_nu}))


def closed_forms() -> dict:
    """key of ``theory.summary.MEANINGS`` -> closed-form string, then
    ``lattice_precompressed_{K,mu,nu,E}_closed_form`` (equal bonds f, k, spacing a)."""
    glide_P = (glide.paper_glide_frame_expr() / P).applyfunc(sp.simplify)
    lin = lattice_moduli.linear_spring_moduli_expr()
    paper = passing.passing_strain_closed_form_expr().subs({nu: sp.Rational(1, 3), h: b})
    forms = {
        "passing_strain": passing.PASSING_STRAIN_CLOSED_FORM,
        "passing_strain_paper": sp.sstr(paper),
        "concentration_factor": _closed(kirsch.concentration_factor_expr()),
        "sigma_glide_xx_over_P": _closed(glide_P[0, 0]),
        "sigma_glide_yy_over_P": _closed(glide_P[1, 1]),
        "sigma_glide_xy_over_P": _closed(glide_P[0, 1]),
        "resolved_shear_over_P": _closed(passing.resolved_shear_magnitude_expr() / P),
        "glide_force_over_P_b": _closed(-glide_P[0, 1]),
        "passing_stress_over_mu": _closed(passing.passing_stress_expr() / passing.shear_modulus_expr()),
        "critical_P_over_E": _closed(passing.critical_pressure_expr() / E),
        "lattice_K_over_k": _closed(lin[0] / k),
        "lattice_mu_over_k": _closed(lin[1] / k),
        "lattice_nu": _closed(lin[2]),
        "lattice_E_over_k": _closed(lin[3] / k),
        "self_consistent_passing_strain_alpha_2_5": "eps = u_P(nu_eff(eps))",
    }
    for name, expr in zip(("K", "mu", "nu", "E"), lattice_moduli.precompressed_moduli_expr()):
        forms[f"lattice_precompressed_{name}"] = sp.sstr(expr)
    return forms
