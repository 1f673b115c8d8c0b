"""The uniform solution of the compressed box (paper, Sec. "Stress analysis of vacancy structure").

The piston pushes with P per unit length (P > 0 compresses); the side walls are rigid and shear
free, so u_xx = 0, sigma_xy = 0 and sigma_yy = -P. The 2D isotropic Hooke law
u_ij = ((1 + nu) sigma_ij - nu delta_ij sigma_kk) / E then fixes sigma_xx = -nu P, and
u_yy = -P (1 - nu^2) / E. The expressions below derive sigma_xx from these boundary conditions
(sympy ``solve``) instead of typing the paper's answer; the tests compare with the paper.
Stress in units of E when P is, strain dimensionless.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.tools.codegen import numeric
from theory.tools.symbols import E, P, nu


def hooke_strain_expr(stress: sp.Matrix) -> sp.Matrix:
    """2D isotropic Hooke law u = ((1 + nu) sigma - nu tr(sigma) I) / E for a 2x2 stress Matrix."""
    return ((1 + nu) * stress - nu * stress.trace() * sp.eye(2)) / E


@functools.lru_cache(maxsize=None)
def uniform_stress_expr() -> sp.Matrix:
    """sigma of the compressed box, [[-nu P, 0], [0, -P]], derived from u_xx = 0, sigma_yy = -P.

    >>> uniform_stress_expr()
    Matrix([
    [-P*nu,  0],
    [    0, -P]])
    """
    s = sp.Symbol("s_xx", real=True)
    trial = sp.Matrix([[s, 0], [0, -P]])
    (s_xx,) = sp.solve(sp.Eq(hooke_strain_expr(trial)[0, 0], 0), s)
    return sp.Matrix([[s_xx, 0], [0, -P]])


@functools.lru_cache(maxsize=None)
def uniform_strain_expr() -> sp.Matrix:
    """Strain of the compressed box, [[0, 0], [0, -P (1 - nu^2)/E]] (Hooke on the uniform stress).

    >>> uniform_strain_expr()[1, 1].factor()
    P*(nu - 1)*(nu + 1)/E
    """
    return sp.simplify(hooke_strain_expr(uniform_stress_expr()))


def uniform_stress(P_load, nu_value) -> np.ndarray:
    """Uniform stress of the box, shape broadcast(P, nu) + (2, 2); tension-positive, units of P.

    >>> uniform_stress(1.0, 1/3).round(6).tolist()
    [[-0.333333, 0.0], [0.0, -1.0]]
    """
    P_load = checks.finite("P", P_load)
    nu_value = checks.poisson_ratio(nu_value)
    return numeric(uniform_stress_expr, (P, nu))(P_load, nu_value)


def uniform_strain(P_load, nu_value, E_value=1.0) -> np.ndarray:
    """Uniform strain of the box, shape broadcast(P, nu, E) + (2, 2); only u_yy = -P(1-nu^2)/E != 0."""
    P_load = checks.finite("P", P_load)
    nu_value = checks.poisson_ratio(nu_value)
    E_value = checks.positive("E", E_value)
    return numeric(uniform_strain_expr, (P, nu, E))(P_load, nu_value, E_value)
