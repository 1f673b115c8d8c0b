"""The glide frame of a dislocation and the Peach-Koehler force on it (paper Eq. fi).

Glide frame: x' along the Burgers vector b, which makes angle phi with the x axis; y' is x' turned
by +pi/2. Stress components in that frame are sigma' = Q(phi) sigma Q(phi)^T (``theory.tools.frames``).
For the box (uniform stress [[-nu P, 0], [0, -P]]) and the upper dislocation of the paper's Fig. 2a,
phi = pi/3 gives sigma_x'x' = -(3 + nu) P/4, sigma_y'y' = -(3 nu + 1) P/4,
sigma_x'y' = sqrt(3) (nu - 1) P/4.

Peach-Koehler force per unit dislocation length, 2D form of the paper:
f_i = -eps_il sigma_lm b_m with eps_xy = +1, eps_yx = -1, i.e.
f_x = -(sigma_yx b_x + sigma_yy b_y), f_y = sigma_xx b_x + sigma_xy b_y.
Its glide component (along b/|b|) is -|b| sigma_x'y' (needs the shear sigma_y'x', as the paper
says) and its climb component (along y', i.e. z x b/|b|) is |b| sigma_x'x'. The force is linear in
b, so the partner dislocation with -b feels the opposite force vector: measured along its own
axes (-b/|b|, -z x b/|b|) the components are the same numbers, along the common slip line they
have opposite signs.
Units: stress in the units of sigma, force per length = stress x length of b.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.tools.codegen import numeric
from theory.tools.frames import rotate_tensor_expr
from theory.tools.symbols import P, bx, by, nu, phi, sxx, sxy, syx, syy
from theory.isotropic.uniform import uniform_stress_expr

#: The angle of the upper dislocation's Burgers vector in the paper's Fig. 2a.
PAPER_BURGERS_ANGLE = sp.pi / 3

#: The 2D antisymmetric tensor, eps_xy = +1.
LEVI_CIVITA_2D = sp.Matrix([[0, 1], [-1, 0]])


def general_stress_expr() -> sp.Matrix:
    """A general 2x2 stress [[sigma_xx, sigma_xy], [sigma_yx, sigma_yy]] (symmetry not assumed)."""
    return sp.Matrix([[sxx, sxy], [syx, syy]])


@functools.lru_cache(maxsize=None)
def glide_frame_stress_expr() -> sp.Matrix:
    """General stress in the glide frame of a Burgers vector at angle phi: Q(phi) sigma Q(phi)^T."""
    return rotate_tensor_expr(general_stress_expr(), phi)


@functools.lru_cache(maxsize=None)
def uniform_glide_frame_expr() -> sp.Matrix:
    """The box's uniform stress in the glide frame at angle phi (units of P)."""
    return rotate_tensor_expr(uniform_stress_expr(), phi).applyfunc(sp.simplify)


@functools.lru_cache(maxsize=None)
def paper_glide_frame_expr() -> sp.Matrix:
    """The box's uniform stress in the glide frame at phi = pi/3 (paper): entries in nu, P.

    >>> paper_glide_frame_expr()[0, 1]
    sqrt(3)*P*(nu - 1)/4
    """
    return uniform_glide_frame_expr().subs(phi, PAPER_BURGERS_ANGLE).applyfunc(sp.factor)


@functools.lru_cache(maxsize=None)
def peach_koehler_expr() -> sp.Matrix:
    """Peach-Koehler force column (f_x, f_y) = -eps sigma b for a general stress and b = (b_x, b_y)."""
    return -LEVI_CIVITA_2D * general_stress_expr() * sp.Matrix([bx, by])


@functools.lru_cache(maxsize=None)
def glide_climb_expr() -> sp.Matrix:
    """(glide, climb) components of the Peach-Koehler force: along b/|b| and along z x b/|b|."""
    force = peach_koehler_expr()
    length = sp.sqrt(bx**2 + by**2)
    b_hat = sp.Matrix([bx, by]) / length
    y_hat = sp.Matrix([-by, bx]) / length
    return sp.Matrix([force.dot(b_hat), force.dot(y_hat)]).applyfunc(sp.simplify)


_STRESS_ARGS = (sxx, sxy, syx, syy)


def _split(sigma_22):
    return sigma_22[..., 0, 0], sigma_22[..., 0, 1], sigma_22[..., 1, 0], sigma_22[..., 1, 1]


def rotate_stress(sigma_22, phi_value) -> np.ndarray:
    """Stress components in the frame rotated by phi (glide frame of b at angle phi).

    sigma_22: (..., 2, 2), phi: broadcastable to (...); returns (..., 2, 2), units of sigma.

    >>> rotate_stress([[-1/3, 0.0], [0.0, -1.0]], np.pi / 3).round(6).tolist()   # nu = 1/3, P = 1
    [[-0.833333, -0.288675], [-0.288675, -0.5]]
    """
    sigma_22 = checks.tensor22("sigma_22", sigma_22)
    phi_value = checks.finite("phi", phi_value)
    return numeric(glide_frame_stress_expr, _STRESS_ARGS + (phi,))(*_split(sigma_22), phi_value)


def peach_koehler_force(sigma_22, b_2) -> np.ndarray:
    """Peach-Koehler force per unit length f = -eps sigma b, shape broadcast(...) + (2,).

    sigma_22: (..., 2, 2) stress (tension-positive); b_2: (..., 2) Burgers vector.

    >>> peach_koehler_force([[-1/3, 0.0], [0.0, -1.0]], [0.5, 3**0.5 / 2]).round(6).tolist()
    [0.866025, -0.166667]
    """
    sigma_22 = checks.tensor22("sigma_22", sigma_22)
    b_2 = checks.vector2("b_2", b_2)
    return numeric(peach_koehler_expr, _STRESS_ARGS + (bx, by))(*_split(sigma_22), b_2[..., 0],
                                                                b_2[..., 1])[..., 0]


def glide_climb_force(sigma_22, b_2) -> np.ndarray:
    """(glide, climb) components of the Peach-Koehler force, shape broadcast(...) + (2,).

    Glide is along b/|b| (= -|b| sigma_x'y'), climb along z x b/|b| (= |b| sigma_x'x');
    b must be non-zero.

    >>> glide_climb_force([[-1/3, 0.0], [0.0, -1.0]], [0.5, 3**0.5 / 2]).round(6).tolist()
    [0.288675, -0.833333]
    """
    sigma_22 = checks.tensor22("sigma_22", sigma_22)
    b_2 = checks.vector2("b_2", b_2, nonzero=True)
    return numeric(glide_climb_expr, _STRESS_ARGS + (bx, by))(*_split(sigma_22), b_2[..., 0],
                                                              b_2[..., 1])[..., 0]
