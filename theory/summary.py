"""The theory numbers the report quotes, as a JSON-ready dict and an aligned text table.

Values come from the numeric functions (one code-generation path); closed forms are the sympy
expressions printed with ``sympy.sstr`` (in nu and b/h, b = |Burgers vector|, h = dipole height;
``(1 - nu)`` is kept as written in the paper). The closed forms are built once (cached).
"""
from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp

from theory import checks, glide, kirsch, lattice_moduli, passing, uniform
from theory.compressed_lattice import self_consistent_passing_strain
from theory.symbols import E, P, b, h, k, nu

#: key -> meaning, in table order
MEANINGS = {
    "passing_strain": "|u_yy,P|, strain of the box at the passing stress",
    "passing_strain_paper": "the paper's value, nu = 1/3 and h = b",
    "concentration_factor": "sigma_thth(a, 0) / sigma_yy(far), Kirsch",
    "sigma_glide_xx_over_P": "sigma_x'x' / P, glide frame at phi = pi/3",
    "sigma_glide_yy_over_P": "sigma_y'y' / P, glide frame at phi = pi/3",
    "sigma_glide_xy_over_P": "sigma_x'y' / P (signed), glide frame at phi = pi/3",
    "resolved_shear_over_P": "|tau| / P",
    "glide_force_over_P_b": "Peach-Koehler glide force / (P b), b at pi/3",
    "passing_stress_over_mu": "tau_P / mu",
    "critical_P_over_E": "P_c / E at |tau| = tau_P",
    "lattice_K_over_k": "2D bulk modulus, linear springs",
    "lattice_mu_over_k": "shear modulus, linear springs",
    "lattice_nu": "Poisson ratio, linear springs",
    "lattice_E_over_k": "2D Young modulus, linear springs",
    "self_consistent_passing_strain_alpha_2_5":
        "eps = u_P(nu_eff(eps)), isotropically pre-compressed Hertz lattice (if it exists)",
}


def _scalar_inputs(nu_value, h_over_b) -> tuple[float, float]:
    for name, value in (("nu", nu_value), ("h_over_b", h_over_b)):
        if np.ndim(value) != 0:
            raise ValueError(f"{name} must be a scalar, got shape {np.shape(value)}")
    return float(checks.poisson_ratio(nu_value)), float(checks.positive("h_over_b", h_over_b))


def _closed(expr: sp.Expr) -> str:
    """sympy string of the factored expression, with nu - 1 written as -(1 - nu)."""
    one_minus_nu = sp.Symbol("(1 - nu)", positive=True)
    return sp.sstr(sp.factor(sp.simplify(expr)).xreplace({nu - 1: -one_minus_nu}))


@functools.lru_cache(maxsize=None)
def closed_forms() -> dict:
    """key -> closed-form string (independent of the numbers, so built once)."""
    glide_P = (glide.paper_glide_frame_expr() / P).applyfunc(sp.simplify)
    lin = lattice_moduli.linear_spring_moduli_expr()
    paper = passing.passing_strain_closed_form_expr().subs({nu: sp.Rational(1, 3), h: b})
    return {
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


def _values(nu_value: float, h_over_b: float) -> dict:
    sigma_box = uniform.uniform_stress(1.0, nu_value)                  # P = 1
    sigma_glide = glide.rotate_stress(sigma_box, math.pi / 3)
    b_up = [0.5, math.sqrt(3) / 2]                                     # |b| = 1 at pi/3
    lat = lattice_moduli.precompressed_moduli(1.0, 0.0, 1.0)           # k = 1, f = 0, a = 1
    edge = kirsch.kirsch_polar(1.0, 0.0, 1.0, *kirsch.box_loads(1.0, nu_value))
    out = {
        "passing_strain": passing.passing_strain(nu_value, h_over_b),
        "passing_strain_paper": passing.passing_strain(1.0 / 3.0, 1.0),
        "concentration_factor": edge[1, 1] / sigma_box[1, 1],
        "sigma_glide_xx_over_P": sigma_glide[0, 0],
        "sigma_glide_yy_over_P": sigma_glide[1, 1],
        "sigma_glide_xy_over_P": sigma_glide[0, 1],
        "resolved_shear_over_P": passing.resolved_shear_over_P(nu_value),
        "glide_force_over_P_b": glide.glide_climb_force(sigma_box, b_up)[0],
        "passing_stress_over_mu": passing.passing_stress_over_mu(nu_value, h_over_b),
        "critical_P_over_E": passing.critical_pressure_over_E(nu_value, h_over_b),
        "lattice_K_over_k": lat[0], "lattice_mu_over_k": lat[1],
        "lattice_nu": lat[2], "lattice_E_over_k": lat[3],
    }
    try:
        out["self_consistent_passing_strain_alpha_2_5"] = self_consistent_passing_strain(2.5, h_over_b)
    except ValueError:      # no crossing below the shear instability (small h/b): omitted
        pass
    return {key: float(value) for key, value in out.items()}


def theory_numbers(nu=1.0 / 3.0, h_over_b=1.0) -> dict:
    """The theory's numbers as a JSON-serializable dict of floats and strings.

    Keys: nu, h_over_b, and for each quantity of ``MEANINGS`` (passing_strain,
    concentration_factor, sigma_glide_{xx,yy,xy}_over_P, resolved_shear_over_P,
    passing_stress_over_mu, critical_P_over_E, lattice_*...) its value and
    ``key + '_closed_form'``; ``self_consistent_passing_strain_alpha_2_5`` only when that equation
    has a root. Also ``lattice_precompressed_{K,mu,nu,E}_closed_form`` (equal bonds f, k,
    spacing a). nu in (-1, 1), h_over_b > 0, both finite scalars (ValueError otherwise).

    >>> out = theory_numbers()
    >>> round(out['passing_strain'], 6), out['passing_strain_closed_form']
    (0.068916, '(b/h)/(4*sqrt(3)*pi*(1 - nu))')
    >>> round(out['concentration_factor'], 12), out['concentration_factor_closed_form']
    (2.666666666667, '3 - nu')
    """
    nu_value, h_over_b = _scalar_inputs(nu, h_over_b)
    forms = closed_forms()
    out: dict = {"nu": nu_value, "h_over_b": h_over_b}
    for key, value in _values(nu_value, h_over_b).items():
        out[key] = value
        out[key + "_closed_form"] = forms[key]
    for name, expr in zip(("K", "mu", "nu", "E"), lattice_moduli.precompressed_moduli_expr()):
        out[f"lattice_precompressed_{name}_closed_form"] = sp.sstr(expr)
    return out


def format_table(nu=1.0 / 3.0, h_over_b=1.0) -> str:
    """A readable aligned text table: quantity, value, closed form, meaning (same checks as
    ``theory_numbers``).

    >>> print(format_table().splitlines()[0])
    theory numbers at nu = 0.333333, h/b = 1 (closed forms in nu and b/h)
    """
    nu_value, h_over_b = _scalar_inputs(nu, h_over_b)
    forms = closed_forms()
    values = _values(nu_value, h_over_b)
    header = ("quantity", "value", "closed form", "meaning")
    body = [(key, f"{value:.6g}", forms[key], MEANINGS[key]) for key, value in values.items()]
    widths = [max(len(row[i]) for row in [header] + body) for i in range(3)]
    lines = [f"theory numbers at nu = {nu_value:.6g}, h/b = {h_over_b:.6g} (closed forms in nu and b/h)"]
    for row in [header] + body:
        lines.append("  ".join(cell.ljust(w) for cell, w in zip(row[:3], widths)) + "  " + row[3])
        if row is header:
            lines.append("  ".join("-" * w for w in widths) + "  " + "-" * len(header[3]))
    return "\n".join(lines)
