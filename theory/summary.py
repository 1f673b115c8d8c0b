"""The theory numbers the report quotes, as a JSON-ready dict and an aligned text table.

Values come from the numeric functions (one code-generation path), closed forms from
:mod:`theory.closed_forms`; both through :mod:`theory.compiled`, which caches them on disk so that
this module runs without sympy. ``fn`` (default ``theory.compiled.load()``) is the namespace of
numeric functions and closed forms; ``theory.compiled.reference()`` gives the same from the theory
modules themselves.
"""
from __future__ import annotations

import math

import numpy as np

from theory.tools import checks
from theory import compiled

#: The inputs' ranges, each with its reason. nu: 2D isotropic elasticity needs -1 < nu < 1; the
#: numbers carry 1/(1 - nu)^2 and 1/(1 + nu), and 1 -+ nu in float64 carries a relative round-off
#: of 1.1e-16 / (1 -+ nu): within 1e-6 of the ends it is at most 1.1e-10, so every digit the
#: table prints (six) is exact.
NU_RANGE = (-1.0 + 1e-6, 1.0 - 1e-6)
#: h/b: the numbers scale as b/h or not at all; within [1e-6, 1e6] they stay within a factor 1e6
#: of their values at h = b, far inside float64 (h/b = 5e-324 overflowed).
H_OVER_B_RANGE = (1e-6, 1e6)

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
    return (float(checks.closed_interval("nu", nu_value, *NU_RANGE)),
            float(checks.closed_interval("h_over_b", h_over_b, *H_OVER_B_RANGE)))


def _values(nu_value: float, h_over_b: float, fn) -> dict:
    sigma_box = fn.uniform_stress(1.0, nu_value)                       # P = 1
    sigma_glide = fn.rotate_stress(sigma_box, math.pi / 3)
    b_up = [0.5, math.sqrt(3) / 2]                                     # |b| = 1 at pi/3
    lat = fn.precompressed_moduli(1.0, 0.0, 1.0)                       # k = 1, f = 0, a = 1
    # the hole in the box's far field: loads P1 = -sigma_xx, P2 = -sigma_yy
    edge = fn.kirsch_polar(1.0, 0.0, 1.0, -sigma_box[0, 0], -sigma_box[1, 1])
    out = {
        "passing_strain": fn.passing_strain(nu_value, h_over_b),
        "passing_strain_paper": fn.passing_strain(1.0 / 3.0, 1.0),
        "concentration_factor": edge[1, 1] / sigma_box[1, 1],
        "sigma_glide_xx_over_P": sigma_glide[0, 0],
        "sigma_glide_yy_over_P": sigma_glide[1, 1],
        "sigma_glide_xy_over_P": sigma_glide[0, 1],
        "resolved_shear_over_P": fn.resolved_shear_over_P(nu_value),
        "glide_force_over_P_b": fn.glide_climb_force(sigma_box, b_up)[0],
        "passing_stress_over_mu": fn.passing_stress_over_mu(nu_value, h_over_b),
        "critical_P_over_E": fn.critical_pressure_over_E(nu_value, h_over_b),
        "lattice_K_over_k": lat[0], "lattice_mu_over_k": lat[1],
        "lattice_nu": lat[2], "lattice_E_over_k": lat[3],
    }
    try:
        out["self_consistent_passing_strain_alpha_2_5"] = fn.self_consistent_passing_strain(2.5, h_over_b)
    except ValueError:      # no crossing below the shear instability (small h/b): omitted
        pass
    return {key: float(value) for key, value in out.items()}


def theory_numbers(nu=1.0 / 3.0, h_over_b=1.0, fn=None) -> dict:
    """The theory's numbers as a JSON-serializable dict of floats and strings.

    Keys: nu, h_over_b, and for each quantity of ``MEANINGS`` (passing_strain,
    concentration_factor, sigma_glide_{xx,yy,xy}_over_P, resolved_shear_over_P,
    passing_stress_over_mu, critical_P_over_E, lattice_*...) its value and
    ``key + '_closed_form'``; ``self_consistent_passing_strain_alpha_2_5`` only when that equation
    has a root. Also ``lattice_precompressed_{K,mu,nu,E}_closed_form`` (equal bonds f, k,
    spacing a). nu in NU_RANGE, h_over_b in H_OVER_B_RANGE, both scalars (ValueError otherwise).

    >>> out = theory_numbers()
    >>> round(out['passing_strain'], 6), out['passing_strain_closed_form']
    (0.068916, '(b/h)/(4*sqrt(3)*pi*(1 - nu))')
    >>> round(out['concentration_factor'], 12), out['concentration_factor_closed_form']
    (2.666666666667, '3 - nu')
    """
    nu_value, h_over_b = _scalar_inputs(nu, h_over_b)
    fn = fn or compiled.load()
    out: dict = {"nu": nu_value, "h_over_b": h_over_b}
    for key, value in _values(nu_value, h_over_b, fn).items():
        out[key] = value
        out[key + "_closed_form"] = fn.closed_forms[key]
    for name in ("K", "mu", "nu", "E"):
        key = f"lattice_precompressed_{name}"
        out[key + "_closed_form"] = fn.closed_forms[key]
    return out


def format_table(nu=1.0 / 3.0, h_over_b=1.0, fn=None) -> str:
    """A readable aligned text table: quantity, value, closed form, meaning (same checks as
    ``theory_numbers``).

    >>> print(format_table().splitlines()[0])
    theory numbers at nu = 0.333333, h/b = 1 (closed forms in nu and b/h)
    """
    nu_value, h_over_b = _scalar_inputs(nu, h_over_b)
    fn = fn or compiled.load()
    values = _values(nu_value, h_over_b, fn)
    header = ("quantity", "value", "closed form", "meaning")
    body = [(key, f"{value:.6g}", fn.closed_forms[key], MEANINGS[key]) for key, value in values.items()]
    widths = [max(len(row[i]) for row in [header] + body) for i in range(3)]
    lines = [f"theory numbers at nu = {nu_value:.6g}, h/b = {h_over_b:.6g} (closed forms in nu and b/h)"]
    for row in [header] + body:
        lines.append("  ".join(cell.ljust(w) for cell, w in zip(row[:3], widths)) + "  " + row[3])
        if row is header:
            lines.append("  ".join("-" * w for w in widths) + "  " + "-" * len(header[3]))
    return "\n".join(lines)
