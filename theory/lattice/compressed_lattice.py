"""The pre-compressed Hertzian lattice: contact stiffness, its effective Poisson ratio, and the
passing strain evaluated with it (a lattice-sum estimate, see ``theory.lattice.lattice_moduli``).

Pair law V = c delta^alpha of the overlap delta = d0 - l (d0 = 2R the contact distance, l the bond
length): repulsive force F = dV/d delta = c alpha delta^(alpha - 1) and stiffness
k = -dF/dl = c alpha (alpha - 1) delta^(alpha - 2) (alpha = 5/2 Hertz; alpha >= 2 keeps k finite at
zero overlap, alpha = 2 is a linear spring). The moduli of the equilateral lattice depend on the bond
state only through t = f / (k l) = delta / ((alpha - 1) l) = eps_b / ((alpha - 1)(1 - eps_b)) with
the bond strain eps_b = delta / d0, so

    nu_eff(eps_b) = (1 + 5 t) / (3 - t),     independent of c and of the units.

Two bond states are provided:
* isotropic: every bond shortened by eps_b (hydrostatic prestress; C exactly isotropic);
* box: the paper's uniaxial compression eps_y with rigid side walls; the horizontal bonds keep
  l = d0 exactly (zero force and, for alpha > 2, zero stiffness), the inclined ones have
  l = R sqrt(1 + 3 (1 - eps_y)^2). The prestress is anisotropic, the tangent is neither isotropic
  nor minor/major symmetric; ``box_moduli`` reports its isotropic projection and symmetry defects.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.tools.codegen import numeric
from theory.lattice.lattice_moduli import isotropic_moduli, lattice_tangent, precompressed_moduli_expr, tangent_asymmetry
from theory.dislocation.passing import passing_strain
from theory.tools.roots import smallest_fixed_point
from theory.tools.symbols import a, alpha, c, d0, delta, eps_b, f, k


@functools.lru_cache(maxsize=None)
def hertz_energy_expr() -> sp.Expr:
    """V = c delta^alpha (energy per unit length in 2D)."""
    return c * delta**alpha


@functools.lru_cache(maxsize=None)
def hertz_force_expr() -> sp.Expr:
    """Repulsive contact force F = dV/d delta = c alpha delta^(alpha - 1) (> 0 compressed).

    (powsimp keeps delta^(alpha - 1) as one power, finite at delta = 0, instead of delta^alpha/delta.)
    """
    return sp.powsimp(sp.diff(hertz_energy_expr(), delta), force=True)


@functools.lru_cache(maxsize=None)
def hertz_stiffness_expr() -> sp.Expr:
    """Contact stiffness k = -dF/dl = d^2 V / d delta^2 = c alpha (alpha - 1) delta^(alpha - 2)."""
    return sp.powsimp(sp.diff(hertz_energy_expr(), delta, 2), force=True)


@functools.lru_cache(maxsize=None)
def force_ratio_expr() -> sp.Expr:
    """t = f / (k l) of a Hertz bond at bond strain eps_b: eps_b / ((alpha - 1)(1 - eps_b)).

    >>> force_ratio_expr()
    -epsilon_b/((alpha - 1)*(epsilon_b - 1))
    """
    length = d0 * (1 - eps_b)
    t = (hertz_force_expr() / (hertz_stiffness_expr() * length)).subs(delta, eps_b * d0)
    return sp.factor(sp.simplify(t))


@functools.lru_cache(maxsize=None)
def nu_eff_expr() -> sp.Expr:
    """nu of the isotropically pre-compressed Hertz lattice at bond strain eps_b (lattice sum).

    >>> sp.simplify(nu_eff_expr().subs({eps_b: 0}))
    1/3
    """
    nu_lattice = precompressed_moduli_expr()[2].subs(f, force_ratio_expr() * k * a)
    return sp.factor(sp.simplify(nu_lattice))


def _alpha(alpha_value) -> np.ndarray:
    return checks.at_least("alpha", alpha_value, 2.0)


def hertz_force(delta_value, c_value, alpha_value) -> np.ndarray:
    """F = c alpha delta^(alpha - 1) (vectorized); delta >= 0, c > 0, alpha >= 2.

    >>> [round(float(v), 12) for v in hertz_force([0.0, 0.04], 1.0, 2.5)]
    [0.0, 0.02]
    """
    delta_value = checks.at_least("delta", delta_value, 0.0)
    c_value = checks.positive("c", c_value)
    return numeric(hertz_force_expr, (delta, c, alpha))(delta_value, c_value, _alpha(alpha_value))


def hertz_stiffness(delta_value, c_value, alpha_value) -> np.ndarray:
    """k = c alpha (alpha - 1) delta^(alpha - 2) (vectorized); delta >= 0, c > 0, alpha >= 2.

    >>> [round(float(v), 12) for v in hertz_stiffness([0.0, 0.04], 1.0, 2.5)]
    [0.0, 0.75]
    """
    delta_value = checks.at_least("delta", delta_value, 0.0)
    c_value = checks.positive("c", c_value)
    return numeric(hertz_stiffness_expr, (delta, c, alpha))(delta_value, c_value, _alpha(alpha_value))


@functools.lru_cache(maxsize=None)
def max_bond_strain_expr() -> sp.Expr:
    """The bond strain (alpha - 1)/(alpha + 2) at which t = 1/3 and the shear modulus vanishes."""
    return (alpha - 1) / (alpha + 2)


def max_bond_strain(alpha_value) -> np.ndarray:
    """``max_bond_strain_expr`` at alpha >= 2 (vectorized)."""
    return numeric(max_bond_strain_expr, (alpha,))(_alpha(alpha_value))


def nu_eff(bond_strain, alpha_value=2.5) -> np.ndarray:
    """Effective (incremental) Poisson ratio of the isotropically pre-compressed lattice (vectorized).

    bond_strain in [0, (alpha - 1)/(alpha + 2)) (mu > 0 there), alpha >= 2.

    >>> [round(float(v), 6) for v in nu_eff([0.0, 0.06], 2.5)]
    [0.333333, 0.410072]
    """
    alpha_value = _alpha(alpha_value)
    bond_strain = checks.at_least("bond_strain", bond_strain, 0.0)
    if np.any(bond_strain >= max_bond_strain(alpha_value)):
        raise ValueError("bond_strain must be < (alpha - 1)/(alpha + 2): there the shear modulus of "
                         "the pre-compressed lattice vanishes (nu_eff -> 1)")
    return numeric(nu_eff_expr, (eps_b, alpha))(bond_strain, alpha_value)


def passing_strain_compressed(bond_strain, alpha_value=2.5, h_over_b=1.0) -> np.ndarray:
    """The passing strain (b/h)/(4 sqrt(3) pi (1 - nu)) with nu = nu_eff(bond_strain) (vectorized).

    >>> round(float(passing_strain_compressed(0.0)), 6)
    0.068916
    """
    return passing_strain(nu_eff(bond_strain, alpha_value), h_over_b)


def self_consistent_passing_strain(alpha_value=2.5, h_over_b=1.0, tol=1e-12) -> float:
    """Smallest eps > 0 with eps = passing_strain_compressed(eps): the strain reaches the passing
    strain evaluated with the local nu_eff (isotropic bond state, bond strain = eps). Bisection on
    the first sign change of eps - u_P(eps) on a grid; ValueError if there is none.

    >>> round(self_consistent_passing_strain(2.5), 6)
    0.082306
    """
    alpha_value = float(_alpha(alpha_value))
    h_over_b = float(checks.positive("h_over_b", h_over_b))
    eps = smallest_fixed_point(lambda e: passing_strain_compressed(e, alpha_value, h_over_b),
                               float(max_bond_strain(alpha_value)), tol)
    if eps is None:
        raise ValueError("no self-consistent passing strain below the shear instability for "
                         f"alpha = {alpha_value}, h_over_b = {h_over_b}")
    return eps


def box_lattice_state(eps_y, alpha_value=2.5, R=1.0, c_value=1.0):
    """Bond state of the bulk lattice in the compressed box (affine uniaxial strain eps_y).

    Returns (e1_2, e2_2, f_3, k_3) for ``lattice_tangent``: e1 = (2R, 0), e2 = (R, sqrt(3) R (1 - eps_y)),
    bonds (e1, e2, e2 - e1) with Hertz force and stiffness at their overlaps; shapes (..., 2), (..., 3).
    eps_y in [0, 1), alpha >= 2, R > 0, c > 0.
    """
    eps_y = checks.at_least("eps_y", eps_y, 0.0)
    if np.any(eps_y >= 1.0):
        raise ValueError("eps_y must lie in [0, 1)")
    R = float(checks.positive("R", R))
    alpha_value = _alpha(alpha_value)
    e1 = np.stack(np.broadcast_arrays(2.0 * R, 0.0 * eps_y), axis=-1)
    e2 = np.stack(np.broadcast_arrays(R + 0.0 * eps_y, np.sqrt(3.0) * R * (1.0 - eps_y)), axis=-1)
    lengths = np.stack([np.hypot(*np.moveaxis(v, -1, 0)) for v in (e1, e2, e2 - e1)], axis=-1)
    overlap = np.clip(2.0 * R - lengths, 0.0, None)   # the horizontal bond is exactly tangential
    alpha_b = np.asarray(alpha_value)[..., None]
    return (e1, e2, hertz_force(overlap, c_value, alpha_b), hertz_stiffness(overlap, c_value, alpha_b))


def box_moduli(eps_y, alpha_value=2.5) -> dict:
    """Incremental moduli of the bulk lattice in the compressed box at strain eps_y (eps_y > 0).

    Returns a dict of arrays (shape of eps_y): K, mu, nu, E of the isotropic projection (symmetric
    strain increments; units of the Hertz prefactor c per R, only ratios are meaningful here);
    lateral_ratio = C_xxyy / C_yyyy, the sigma_xx / sigma_yy increment under u_xx = 0 (equal to nu
    for an isotropic solid); minor_asymmetry, major_asymmetry (``tangent_asymmetry``).

    >>> out = box_moduli(0.06)
    >>> round(float(out['lateral_ratio']), 4), round(float(out['nu']), 4)
    (0.41, 0.3893)
    """
    eps_y = checks.positive("eps_y", eps_y)
    C = lattice_tangent(*box_lattice_state(eps_y, alpha_value))
    K, mu, nu, E = np.moveaxis(isotropic_moduli(C), -1, 0)
    minor, major = np.moveaxis(tangent_asymmetry(C), -1, 0)
    return {"K": K, "mu": mu, "nu": nu, "E": E, "lateral_ratio": C[..., 0, 0, 1, 1] / C[..., 1, 1, 1, 1],
            "minor_asymmetry": minor, "major_asymmetry": major}
