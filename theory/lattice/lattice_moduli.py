"""Elastic constants of the 2D triangular lattice of central-force nearest-neighbour contacts,
from the lattice sum (Cauchy-Born: one particle per cell, so a homogeneous strain is exact, with no
internal relaxation).

State and increment. The current (possibly pre-compressed) lattice has lattice vectors e1, e2 and
the three bonds r_0 = e1, r_1 = e2, r_2 = e2 - e1 per particle; bond b carries the repulsive force
f_b (> 0 compressed) and has stiffness k_b = -dF/dr at its current length l_b. A homogeneous
increment with displacement gradient H (F = I + H) maps r_b -> F r_b; the bond force becomes
f_b - k_b (|F r_b| - l_b) to first order, and the Cauchy (virial) stress of the deformed lattice is

    sigma(H) = -(1/A) sum_b f_b(|F r_b|) (F r_b) (x) (F r_b) / |F r_b|,   A = det[F e1, F e2].

The tangent C_ijkl = d sigma_ij / d H_kl at H = 0 are the *incremental Cauchy-stress moduli about the
prestressed state* (tension-positive; units of k, i.e. of a 2D stress when k is a force per length
per length). With an anisotropic prestress the Cauchy stress also turns with a rigid rotation W
(d sigma = W sigma0 - sigma0 W) and the volume change
multiplies the prestress (-tr(H) sigma0), so C loses minor symmetry in (k, l) and major symmetry
in general; ``isotropic_projection_expr`` reports K and mu of C restricted to symmetric strain
increments (kl-symmetrized), and ``tangent_asymmetry`` measures what that drops.

For three equal bonds (equilateral lattice, spacing a, force f, stiffness k) the prestress is
hydrostatic, sigma0 = -(sqrt(3) f / a) I, the rotation term vanishes and C is exactly isotropic and
fully symmetric with (derived here, tested against the spec's claim)

    lambda = (sqrt(3)/4)(k + 5 f/a),  mu = (sqrt(3)/4)(k - 3 f/a),  K = lambda + mu = (sqrt(3)/2)(k + f/a),
    nu = (K - mu)/(K + mu) = (k a + 5 f)/(3 k a - f),  E = 4 K mu / (K + mu).

At f = 0 (linear springs): K = sqrt(3) k/2, mu = sqrt(3) k/4, E = 2 k/sqrt(3), nu = 1/3.
Tensor index order in 4x4 matrices: row (i, j), column (k, l), pair index 2 i + j with x = 0, y = 1.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.tools.codegen import numeric
from theory.tools.symbols import K_t as K_SYM
from theory.tools.symbols import a, e1x, e1y, e2x, e2y, f, f_b, hxx, hxy, hyx, hyy, k, k_b
from theory.tools.symbols import mu_t as MU_SYM

H_SYMBOLS = (hxx, hxy, hyx, hyy)
LATTICE_ARGS = (e1x, e1y, e2x, e2y) + tuple(f_b) + tuple(k_b)

#: 16 symbols C_ijkl, pair-major order (for the isotropic projection of any tangent).
C_SYMBOLS = tuple(sp.Symbol(f"C_{'xy'[i]}{'xy'[j]}{'xy'[kk]}{'xy'[ll]}", real=True)
                  for i in range(2) for j in range(2) for kk in range(2) for ll in range(2))


def bond_vectors_expr() -> list[sp.Matrix]:
    """The three bonds per particle of the current lattice, r_0 = e1, r_1 = e2, r_2 = e2 - e1."""
    e1 = sp.Matrix([e1x, e1y])
    e2 = sp.Matrix([e2x, e2y])
    return [e1, e2, e2 - e1]


def equilateral_subs(spacing=a, force=f, stiffness=k) -> dict:
    """Substitution for the equilateral lattice of spacing a with equal bonds (f, k)."""
    subs = {e1x: spacing, e1y: 0, e2x: spacing / 2, e2y: sp.sqrt(3) * spacing / 2}
    subs.update({fb: force for fb in f_b})
    subs.update({kb: stiffness for kb in k_b})
    return subs


@functools.lru_cache(maxsize=None)
def lattice_stress_expr() -> sp.Matrix:
    """Cauchy stress sigma(H) of the lattice after the increment F = I + H (lattice sum, see module)."""
    F = sp.eye(2) + sp.Matrix([[hxx, hxy], [hyx, hyy]])
    e1, e2 = bond_vectors_expr()[:2]
    area = sp.Matrix.hstack(F * e1, F * e2).det()
    total = sp.zeros(2, 2)
    for r_b, force, stiff in zip(bond_vectors_expr(), f_b, k_b):
        rho = F * r_b
        length = sp.sqrt(rho.dot(rho))
        rest = sp.sqrt(r_b.dot(r_b))
        total += (force - stiff * (length - rest)) * (rho * rho.T) / length
    return -total / area


@functools.lru_cache(maxsize=None)
def prestress_expr() -> sp.Matrix:
    """sigma at H = 0, the prestress of the current lattice."""
    return lattice_stress_expr().subs({hh: 0 for hh in H_SYMBOLS})


@functools.lru_cache(maxsize=None)
def lattice_tangent_expr() -> sp.Matrix:
    """C_ijkl = d sigma_ij / d H_kl at H = 0 as a 4x4 Matrix (rows ij, columns kl, see module)."""
    sigma = lattice_stress_expr()
    zero = {hh: 0 for hh in H_SYMBOLS}
    return sp.Matrix(4, 4, lambda p, q: sp.diff(sigma[p // 2, p % 2], H_SYMBOLS[q]).subs(zero))


@functools.lru_cache(maxsize=None)
def equilateral_tangent_expr() -> sp.Matrix:
    """The tangent of the equilateral lattice with equal bonds (f, k), spacing a (4x4, in k, f, a)."""
    return lattice_tangent_expr().subs(equilateral_subs()).applyfunc(sp.simplify)


@functools.lru_cache(maxsize=None)
def isotropic_projection_expr() -> sp.Matrix:
    """(K, mu) of the isotropic part of C restricted to symmetric strain increments, in C_SYMBOLS.

    With C^s_ijkl = (C_ijkl + C_ijlk)/2: K = delta_ij C^s_ijkl delta_kl / 4 and
    mu = P^dev_ijkl C^s_ijkl / 4, P^dev = (d_ik d_jl + d_il d_jk)/2 - d_ij d_kl / 2 (2D). For an
    isotropic C = lambda d d + mu (d d + d d) this returns (lambda + mu, mu).
    """
    d = sp.eye(2)
    C = {(i, j, kk, ll): C_SYMBOLS[8 * i + 4 * j + 2 * kk + ll]
         for i in range(2) for j in range(2) for kk in range(2) for ll in range(2)}
    K_val, mu_val = 0, 0
    for (i, j, kk, ll), cval in C.items():
        sym = (cval + C[(i, j, ll, kk)]) / 2
        K_val += d[i, j] * d[kk, ll] * sym / 4
        p_dev = (d[i, kk] * d[j, ll] + d[i, ll] * d[j, kk]) / 2 - d[i, j] * d[kk, ll] / 2
        mu_val += p_dev * sym / 4
    return sp.Matrix([sp.expand(K_val), sp.expand(mu_val)])


def project_isotropic_expr(C4: sp.Matrix) -> tuple[sp.Expr, sp.Expr]:
    """(K, mu) of a symbolic 4x4 tangent (substituted into ``isotropic_projection_expr``)."""
    subs = dict(zip(C_SYMBOLS, list(C4)))
    K_val, mu_val = isotropic_projection_expr().subs(subs)
    return sp.simplify(K_val), sp.simplify(mu_val)


@functools.lru_cache(maxsize=None)
def poisson_young_expr() -> sp.Matrix:
    """(nu, E) of a 2D isotropic solid from (K, mu): nu = (K - mu)/(K + mu), E = 4 K mu/(K + mu)."""
    return sp.Matrix([(K_SYM - MU_SYM) / (K_SYM + MU_SYM), 4 * K_SYM * MU_SYM / (K_SYM + MU_SYM)])


@functools.lru_cache(maxsize=None)
def precompressed_moduli_expr() -> sp.Matrix:
    """(K, mu, nu, E) of the equilateral lattice with equal bonds (f, k), spacing a, from the sum.

    >>> precompressed_moduli_expr()[2]
    (a*k + 5*f)/(3*a*k - f)
    """
    K_val, mu_val = project_isotropic_expr(equilateral_tangent_expr())
    nu_val, E_val = poisson_young_expr().subs({K_SYM: K_val, MU_SYM: mu_val})
    return sp.Matrix([sp.factor(K_val), sp.factor(mu_val), sp.factor(nu_val), sp.factor(E_val)])


@functools.lru_cache(maxsize=None)
def spec_claimed_moduli_expr() -> sp.Matrix:
    """The brief's claim (K, mu, nu), kept only to be checked against the lattice sum."""
    s3 = sp.sqrt(3)
    return sp.Matrix([s3 / 2 * (k + f / a), s3 / 4 * (k - 3 * f / a), (k * a + 5 * f) / (3 * k * a - f)])


@functools.lru_cache(maxsize=None)
def linear_spring_moduli_expr() -> sp.Matrix:
    """(K, mu, nu, E) at f = 0: (sqrt(3) k/2, sqrt(3) k/4, 1/3, 2 k/sqrt(3)).

    >>> linear_spring_moduli_expr().T
    Matrix([[sqrt(3)*k/2, sqrt(3)*k/4, 1/3, 2*sqrt(3)*k/3]])
    """
    return precompressed_moduli_expr().subs(f, 0).applyfunc(sp.simplify)


# ---------------------------------------------------------------- numeric

def lattice_tangent(e1_2, e2_2, f_3, k_3) -> np.ndarray:
    """Incremental Cauchy-stress tangent C_ijkl of the lattice, shape (..., 2, 2, 2, 2).

    e1_2, e2_2: (..., 2) current lattice vectors with e1 x e2 > 0 (length units);
    f_3: (..., 3) bond forces of bonds (e1, e2, e2 - e1), > 0 compressed; k_3: (..., 3) stiffnesses
    -dF/dr (>= 0 for a contact). Stress per unit of k / length (i.e. force / length in 2D).

    >>> C = lattice_tangent([1.0, 0.0], [0.5, 3**0.5 / 2], [0.0] * 3, [1.0] * 3)
    >>> round(float(C[0, 0, 0, 0]), 12), round(float(C[0, 0, 1, 1]), 12)   # 3 sqrt(3)/4, sqrt(3)/4
    (1.299038105677, 0.433012701892)
    """
    e1_2 = checks.vector2("e1_2", e1_2)
    e2_2 = checks.vector2("e2_2", e2_2)
    f_3 = checks.finite("f_3", f_3)
    k_3 = checks.finite("k_3", k_3)
    if f_3.shape[-1:] != (3,) or k_3.shape[-1:] != (3,):
        raise ValueError(f"f_3 and k_3 must have shape (..., 3), got {f_3.shape} and {k_3.shape}")
    cross = e1_2[..., 0] * e2_2[..., 1] - e1_2[..., 1] * e2_2[..., 0]
    if np.any(cross <= 0):
        raise ValueError("e1_2, e2_2 must span a cell of positive area (e1 x e2 > 0)")
    values = (e1_2[..., 0], e1_2[..., 1], e2_2[..., 0], e2_2[..., 1],
              f_3[..., 0], f_3[..., 1], f_3[..., 2], k_3[..., 0], k_3[..., 1], k_3[..., 2])
    C44 = numeric(lattice_tangent_expr, LATTICE_ARGS)(*values)
    return C44.reshape(C44.shape[:-2] + (2, 2, 2, 2))


def isotropic_moduli(C_2222) -> np.ndarray:
    """(K, mu, nu, E) of the isotropic part of C for symmetric strain increments, shape (..., 4).

    C_2222: (..., 2, 2, 2, 2) tangent (e.g. from ``lattice_tangent``). nu, E from K, mu (2D).

    >>> C = lattice_tangent([1.0, 0.0], [0.5, 3**0.5 / 2], [0.0] * 3, [1.0] * 3)
    >>> isotropic_moduli(C).round(6).tolist()    # sqrt(3)/2, sqrt(3)/4, 1/3, 2/sqrt(3)
    [0.866025, 0.433013, 0.333333, 1.154701]
    """
    C = checks.finite("C_2222", C_2222)
    if C.shape[-4:] != (2, 2, 2, 2):
        raise ValueError(f"C_2222 must have shape (..., 2, 2, 2, 2), got {C.shape}")
    flat = C.reshape(C.shape[:-4] + (16,))
    K_mu = numeric(isotropic_projection_expr, C_SYMBOLS)(*np.moveaxis(flat, -1, 0))[..., 0]
    nu_E = numeric(poisson_young_expr, (K_SYM, MU_SYM))(K_mu[..., 0], K_mu[..., 1])[..., 0]
    return np.concatenate([K_mu, nu_E], axis=-1)


def tangent_asymmetry(C_2222) -> np.ndarray:
    """(minor, major) relative asymmetry of C, shape (..., 2):
    |C_ijkl - C_ijlk| / |C| and |C_ijkl - C_klij| / |C| (Frobenius norms); 0 for the isotropic case."""
    C = checks.finite("C_2222", C_2222)
    if C.shape[-4:] != (2, 2, 2, 2):
        raise ValueError(f"C_2222 must have shape (..., 2, 2, 2, 2), got {C.shape}")
    norm = np.sqrt(np.sum(C**2, axis=(-4, -3, -2, -1)))
    minor = np.sqrt(np.sum((C - np.swapaxes(C, -1, -2))**2, axis=(-4, -3, -2, -1)))
    major = np.sqrt(np.sum((C - np.moveaxis(C, (-4, -3), (-2, -1)))**2, axis=(-4, -3, -2, -1)))
    return np.stack([minor / norm, major / norm], axis=-1)


def precompressed_moduli(k_value, f_value, a_value) -> np.ndarray:
    """(K, mu, nu, E) of the equilateral lattice, equal bonds (k, f), spacing a; shape (..., 4).

    k = -dF/dr > 0, f > 0 compressed, a > 0; requires mu > 0, i.e. f < k a / 3.

    >>> precompressed_moduli(1.0, 0.0, 1.0).round(6).tolist()
    [0.866025, 0.433013, 0.333333, 1.154701]
    """
    k_value = checks.positive("k", k_value)
    f_value = checks.finite("f", f_value)
    a_value = checks.positive("a", a_value)
    if np.any(f_value * 3 >= k_value * a_value) or np.any(f_value * 5 <= -k_value * a_value):
        raise ValueError("f must lie in (-k a / 5, k a / 3): outside it the lattice has no positive "
                         "bulk and shear moduli (nu leaves (-1, 1))")
    return numeric(precompressed_moduli_expr, (k, f, a))(k_value, f_value, a_value)[..., 0]
