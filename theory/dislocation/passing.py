"""Resolved shear, passing stress and the passing strain of the vacancy's dislocation pair
(paper, Sec. "Fractionalization of vacancies", the equation for u_yy,P).

Chain of substitutions (each an expression below):
  |tau| = sqrt(3) (1 - nu) P / 4            resolved shear on the glide plane at phi = pi/3
  tau_P = mu b / (8 pi (1 - nu) h)           passing stress of a dipole of height h
  mu    = E / (2 (1 + nu))
  P_c   : |tau|(P_c) = tau_P                 critical load
  |u_yy,P| = P_c (1 - nu^2) / E              strain of the box at P_c (theory.isotropic.uniform)
and the closed form |u_yy,P| = (b/h) / (4 sqrt(3) pi (1 - nu)), sqrt(3)/(8 pi) = 0.0689 at
nu = 1/3, h = b. Strains are reported as positive compressions; stresses per unit E.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.tools.codegen import numeric
from theory.dislocation.glide import paper_glide_frame_expr
from theory.tools.symbols import E, P, b, h, nu
from theory.isotropic.uniform import uniform_strain_expr

#: The closed form of the passing strain as a sympy-parsable string (tested against the chain).
PASSING_STRAIN_CLOSED_FORM = "(b/h)/(4*sqrt(3)*pi*(1 - nu))"


@functools.lru_cache(maxsize=None)
def shear_modulus_expr() -> sp.Expr:
    """mu = E / (2 (1 + nu)) (2D isotropic)."""
    return E / (2 * (1 + nu))


@functools.lru_cache(maxsize=None)
def resolved_shear_expr() -> sp.Expr:
    """Signed resolved shear sigma_x'y' at phi = pi/3 in the box: sqrt(3) (nu - 1) P / 4."""
    return paper_glide_frame_expr()[0, 1]


@functools.lru_cache(maxsize=None)
def resolved_shear_magnitude_expr() -> sp.Expr:
    """|tau| = sqrt(3) (1 - nu) P / 4 (its magnitude for P > 0, nu < 1).

    >>> resolved_shear_magnitude_expr()
    -sqrt(3)*P*(nu - 1)/4
    """
    return -resolved_shear_expr()


@functools.lru_cache(maxsize=None)
def passing_stress_expr() -> sp.Expr:
    """tau_P = mu b / (8 pi (1 - nu) h), with mu = E / (2 (1 + nu))."""
    return shear_modulus_expr() * b / (8 * sp.pi * (1 - nu) * h)


@functools.lru_cache(maxsize=None)
def critical_pressure_expr() -> sp.Expr:
    """P_c solving |tau|(P) = tau_P: E b / (4 sqrt(3) pi (1 + nu) (1 - nu)^2 h)."""
    (P_c,) = sp.solve(sp.Eq(resolved_shear_magnitude_expr(), passing_stress_expr()), P)
    return sp.simplify(P_c)


@functools.lru_cache(maxsize=None)
def passing_strain_expr() -> sp.Expr:
    """|u_yy| of the box at P = P_c: the chain of substitutions, simplified (no closed form typed)."""
    return sp.simplify(-uniform_strain_expr()[1, 1].subs(P, critical_pressure_expr()))


@functools.lru_cache(maxsize=None)
def passing_strain_closed_form_expr() -> sp.Expr:
    """The paper's closed form (b/h) / (4 sqrt(3) pi (1 - nu)), parsed from PASSING_STRAIN_CLOSED_FORM.

    >>> passing_strain_closed_form_expr().subs({nu: sp.Rational(1, 3), h: b})
    sqrt(3)/(8*pi)
    """
    return sp.sympify(PASSING_STRAIN_CLOSED_FORM, locals={"b": b, "h": h, "nu": nu})


def _nu_h(nu_value, h_over_b):
    return checks.poisson_ratio(nu_value), checks.positive("h_over_b", h_over_b)


def passing_strain(nu_value, h_over_b=1.0) -> np.ndarray:
    """|u_yy,P| for Poisson ratio nu in (-1, 1) and dipole height h/b > 0 (vectorized, dimensionless).

    >>> round(float(passing_strain(1/3)), 6)
    0.068916
    """
    nu_value, h_over_b = _nu_h(nu_value, h_over_b)
    return numeric(passing_strain_expr, (nu, b, h))(nu_value, 1.0, h_over_b)


def passing_stress_over_mu(nu_value, h_over_b=1.0) -> np.ndarray:
    """tau_P / mu = 1 / (8 pi (1 - nu) h/b) (vectorized)."""
    nu_value, h_over_b = _nu_h(nu_value, h_over_b)
    return numeric(_passing_stress_over_mu_expr, (nu, b, h))(nu_value, 1.0, h_over_b)


def critical_pressure_over_E(nu_value, h_over_b=1.0) -> np.ndarray:
    """P_c / E = (b/h) / (4 sqrt(3) pi (1 + nu) (1 - nu)^2) (vectorized).

    >>> round(float(critical_pressure_over_E(1/3)), 6)
    0.077531
    """
    nu_value, h_over_b = _nu_h(nu_value, h_over_b)
    return numeric(_critical_pressure_over_E_expr, (nu, b, h))(nu_value, 1.0, h_over_b)


def resolved_shear_over_P(nu_value) -> np.ndarray:
    """|tau| / P = sqrt(3) (1 - nu) / 4 (vectorized)."""
    nu_value = checks.poisson_ratio(nu_value)
    return numeric(_resolved_shear_over_P_expr, (nu,))(nu_value)


@functools.lru_cache(maxsize=None)
def _passing_stress_over_mu_expr() -> sp.Expr:
    return sp.simplify(passing_stress_expr() / shear_modulus_expr())


@functools.lru_cache(maxsize=None)
def _critical_pressure_over_E_expr() -> sp.Expr:
    return sp.simplify(critical_pressure_expr() / E)


@functools.lru_cache(maxsize=None)
def _resolved_shear_over_P_expr() -> sp.Expr:
    return sp.simplify(resolved_shear_magnitude_expr() / P)
