"""The glide force and the passing estimate in an anisotropic 2D solid: the resolved shear of the
box's far field and of the hole field on the +-60 degree glide planes, the energy factor of a
straight edge dislocation (Stroh; Eshelby, Read & Shockley) and the passing stress and strain of
the vacancy's dislocation pair with it in place of the isotropic mu / (1 - nu).

Box. Rigid shear-free side walls (e_xx = 0) and a piston load P along y give, for an orthotropic
stiffness (Voigt C11, C12, C22, C66 of ``theory.lattice.anisotropic``), sigma = -P [[C12/C22, 0], [0, 1]]
and e_yy = -P / C22; in the glide frame at phi the resolved shear is
sigma_x'y' = (sigma_yy - sigma_xx) sin phi cos phi, so |tau| = |sin phi cos phi| (C22 - C12) |e_yy|.

Energy factor. A straight dislocation with Burgers vector b (line along z) stores
E = K(b) b^2 / (4 pi) ln(R / r0) per unit length; its shear on its own glide plane is
K b / (2 pi s) at distance s. For orthotropic axes x, y (Hirth & Lothe, Theory of Dislocations,
Sec. 13-4; C' = sqrt(C11 C22)):

    K_x = (C' + C12) sqrt(C66 (C' - C12) / (C22 (C' + C12 + 2 C66)))     (b along x)
    K_y = (C' + C12) sqrt(C66 (C' - C12) / (C11 (C' + C12 + 2 C66)))     (b along y)

and K(phi) = K_x cos^2 phi + K_y sin^2 phi (K is a tensor, diagonal in the orthotropic axes). An
isotropic 2D solid (Lame lambda, mu) gives K = 2 mu (lambda + mu) / (lambda + 2 mu) = mu / (1 - nu')
with the plane-strain ratio nu' = lambda / (2 (lambda + mu)), i.e. mu (1 + nu) = E / 2 in the 2D
Poisson ratio nu = lambda / (lambda + 2 mu) and 2D Young modulus E: the paper's mu / (1 - nu) with
the 2D nu = 1/3 is 9/8 of it.

Passing. Two edge dislocations on parallel glide planes h apart pass when the applied shear exceeds
the largest shear one exerts on the other's plane: tau_P = K b / (8 pi h) for the isotropic field
(the maximum of x (x^2 - h^2) / (x^2 + h^2)^2 is 1 / (4 h)); the estimate keeps that form with
K(phi). The exact maximum along the vacancy pair's path in the anisotropic field
(``passing_stress``) is computed from the dislocation's stress field (Lekhnitskii potentials
A_k ln z_k, ``dislocation_stress``); off the symmetry planes its lobes are unequal. Passing
strain: |e_yy| at |tau| = tau_P,

    e_P = K(phi) (b / h) / (8 pi |sin phi cos phi| (C22 - C12)),

which at isotropy and phi = 60 deg is (b/h)(1 + nu) / (4 sqrt(3) pi); the paper's
(b/h) / (4 sqrt(3) pi (1 - nu)) is the same with mu / (1 - nu) for K.

Units: stresses and moduli in any common 2D-stress unit, lengths in units of b.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.lattice.anisotropic import (C11, C12, C22, C66, characteristic_roots, hole_stress_cartesian,
                                symmetric_in_roots)
from theory.tools.codegen import numeric
from theory.tools.frames import rotate_tensor_expr
from theory.dislocation.glide import rotate_stress
from theory.lattice.stiffness import rotate_stiffness, voigt_stiffness
from theory.tools.symbols import P, b, h, phi

#: The glide angle of the paper's upper dislocation (Fig. 2a): 60 degrees.
GLIDE_ANGLE = math.pi / 3
ORTHO_ARGS = (C11, C12, C22, C66)


@functools.lru_cache(maxsize=None)
def orthotropic_energy_factors_expr() -> sp.Matrix:
    """[K_x, K_y]: energy factors of an edge dislocation with b along x and along y (module)."""
    cb = sp.sqrt(C11 * C22)
    common = (cb + C12) * sp.sqrt(C66 * (cb - C12) / (cb + C12 + 2 * C66))
    return sp.Matrix([common / sp.sqrt(C22), common / sp.sqrt(C11)])


@functools.lru_cache(maxsize=None)
def energy_factor_expr() -> sp.Expr:
    """K(phi) = K_x cos^2 phi + K_y sin^2 phi for b at angle phi (orthotropic axes x, y)."""
    kx, ky = orthotropic_energy_factors_expr()
    return kx * sp.cos(phi) ** 2 + ky * sp.sin(phi) ** 2


@functools.lru_cache(maxsize=None)
def box_stress_expr() -> sp.Matrix:
    """The box's far field for piston load P: [[-P C12/C22, 0], [0, -P]] (e_xx = 0, sigma_yy = -P)."""
    return sp.Matrix([[-P * C12 / C22, 0], [0, -P]])


@functools.lru_cache(maxsize=None)
def box_glide_frame_expr() -> sp.Matrix:
    """The box's far field in the glide frame at phi, units of P."""
    return rotate_tensor_expr(box_stress_expr(), phi).applyfunc(sp.simplify)


@functools.lru_cache(maxsize=None)
def passing_strain_expr() -> sp.Expr:
    """e_P = K(phi) (b/h) / (8 pi |sin phi cos phi| (C22 - C12)): |e_yy| of the box at
    |sigma_x'y'| = K(phi) b / (8 pi h) (e_yy = -P / C22)."""
    tau_over_P = -box_glide_frame_expr()[0, 1] / P        # > 0 for 0 < phi < pi/2, C22 > C12
    P_c = energy_factor_expr() * b / (8 * sp.pi * h) / tau_over_P
    return sp.simplify(P_c / C22)


@functools.lru_cache(maxsize=None)
def isotropic_energy_factor_expr() -> sp.Expr:
    """The energy factor of the 2D isotropic solid (Lame lambda, mu): the orthotropic closed form at
    C11 = C22 = lambda + 2 mu, C12 = lambda, C66 = mu, simplified.

    >>> isotropic_energy_factor_expr()
    2*mu*(lambda + mu)/(lambda + 2*mu)
    """
    lam, mu_s = sp.symbols("lambda mu", positive=True)
    kx = orthotropic_energy_factors_expr()[0]
    return sp.factor(sp.simplify(kx.subs({C11: lam + 2 * mu_s, C22: lam + 2 * mu_s, C12: lam, C66: mu_s})))


# ---------------------------------------------------------------- numeric

def _orthotropic(C_33, name="C_33"):
    C = voigt_stiffness(C_33, name)
    if C[0, 2] != 0.0 or C[1, 2] != 0.0:
        raise ValueError(f"{name} must be orthotropic in x, y (C16 = C26 = 0)")
    return C


def _ortho_values(C):
    return C[0, 0], C[0, 1], C[1, 1], C[2, 2]


def energy_factor(C_33, phi_value=GLIDE_ANGLE) -> float:
    """K(phi) of an orthotropic stiffness C_33 (Voigt, axes x, y), units of C.

    >>> round(energy_factor([[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]]), 12)  # 2 mu (l + mu)/(l + 2 mu)
    1.333333333333
    """
    C = _orthotropic(C_33)
    phi_value = float(checks.finite("phi", phi_value))
    return float(numeric(energy_factor_expr, ORTHO_ARGS + (phi,))(*_ortho_values(C), phi_value))


def box_glide_frame(C_33, phi_value=GLIDE_ANGLE) -> np.ndarray:
    """The box's far field over P in the glide frame at phi, (2, 2), for an orthotropic C_33."""
    C = _orthotropic(C_33)
    return numeric(box_glide_frame_expr, ORTHO_ARGS + (P, phi))(*_ortho_values(C), 1.0, float(phi_value))


def passing_strain_estimate(C_33, phi_value=GLIDE_ANGLE, h_over_b=1.0) -> float:
    """e_P with the energy factor K(phi) (``passing_strain_expr``), orthotropic C_33, h/b > 0.

    >>> round(passing_strain_estimate([[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]]), 6)
    0.061259
    """
    C = _orthotropic(C_33)
    if C[1, 1] <= C[0, 1]:
        raise ValueError("C_33 must have C22 > C12: else the box's load resolves no shear on the "
                         "glide plane that opposes the pair's attraction")
    h_over_b = float(checks.positive("h_over_b", h_over_b))
    return float(numeric(passing_strain_expr, ORTHO_ARGS + (phi, b, h))(*_ortho_values(C), float(phi_value),
                                                                        1.0, h_over_b))


def _dislocation_coefficients(comp, b_2, mu1, mu2):
    """A_1, A_2 of Phi_k = A_k ln z_k: zero net force and the displacement jump b (counter-clockwise)
    with u = 2 Re sum p_k Phi_k, v = 2 Re sum q_k Phi_k (Lekhnitskii); B_k = 2 pi i A_k solve a real
    4x4 system."""
    mus = (mu1, mu2)
    p = [comp[0, 0] * m * m + comp[0, 1] - comp[0, 2] * m for m in mus]
    q = [comp[0, 1] * m + comp[1, 1] / m - comp[1, 2] for m in mus]
    rows = [(1.0, 1.0), mus, p, q]
    M = np.empty((4, 4))
    for i, r in enumerate(rows):
        r0, r1 = complex(r[0]), complex(r[1])
        M[i] = [r0.real, -r0.imag, r1.real, -r1.imag]         # Re(c B) = c_r B_r - c_i B_i
    rhs = np.array([0.0, 0.0, 0.5 * b_2[0], 0.5 * b_2[1]])
    B = np.linalg.solve(M, rhs)
    return (B[0] + 1j * B[1]) / (2j * math.pi), (B[2] + 1j * B[3]) / (2j * math.pi)


def dislocation_stress(x_value, y_value, b_2, C_33) -> np.ndarray:
    """Cartesian stress (shape broadcast(x, y) + (2, 2)) of a straight dislocation at the origin with
    Burgers vector b_2 (the counter-clockwise displacement jump), line along z, in the solid of
    stiffness C_33 (Voigt; any symmetric positive-definite one). Lengths in units of |b|.
    sigma_xx = 2 Re sum mu_k^2 A_k / z_k, sigma_yy = 2 Re sum A_k / z_k, sigma_xy = -2 Re sum mu_k A_k / z_k."""
    C = voigt_stiffness(C_33)
    comp = np.linalg.inv(C)
    b_2 = checks.vector2("b_2", b_2, nonzero=True)
    x_value, y_value = np.broadcast_arrays(checks.finite("x", x_value), checks.finite("y", y_value))
    if np.any(np.hypot(x_value, y_value) == 0):
        raise ValueError("x, y must avoid the dislocation line at the origin")

    def field(m1, m2):
        A = _dislocation_coefficients(comp, b_2, m1, m2)
        out = np.zeros(x_value.shape + (2, 2))
        for m, Ak in zip((m1, m2), A):
            g = Ak / (x_value + m * y_value)
            out[..., 0, 0] += 2 * (m * m * g).real
            out[..., 1, 1] += 2 * g.real
            out[..., 0, 1] -= 2 * (m * g).real
        out[..., 1, 0] = out[..., 0, 1]
        return out
    return symmetric_in_roots(field, *characteristic_roots(C))


def energy_factor_from_field(C_33, b_2) -> float:
    """K(b) = 2 pi s |b . t(s)| / |b|^2 from the traction t_i = sigma_i2 of ``dislocation_stress`` on
    the plane y = 0 at s = 1 (the field is ~1/s): the energy E = (1/2) int b . t ds = K b^2 ln / (4 pi)."""
    b_2 = np.asarray(b_2, dtype=float)
    s = dislocation_stress(1.0, 0.0, b_2, C_33)
    return float(2 * math.pi * abs(b_2 @ s[:, 1]) / (b_2 @ b_2))


def passing_stress(C_33, phi_value=GLIDE_ANGLE, h_over_b=1.0) -> dict:
    """The passing stress of the vacancy's dislocation pair from the anisotropic field.

    Frame and signs: x' along the Burgers vector b_1 = +x' (|b| = 1) of one dislocation at angle
    phi, its partner b_2 = -b_1 at (s, -h): for a vacancy the partner sits on the -y' side
    (measured in report section 7.3; the interstitial pair has it at +h). With the glide force
    f_x' = sigma_x'y' b_x' (the sign that makes opposite dislocations on one plane attract, for the
    Burgers circuit of ``dislocation_stress``) the pair's separation obeys
    ds/dt ~ -(tau + sigma1(s)), sigma1(s) = sigma1_x'y'(s, -h), so the box's compression
    (tau = sigma_x'y' < 0 at 0 < phi < 90 deg) drives s up against sigma1 > 0. A pair split at
    s = 0 first settles at the stable zero s* of sigma1 it reaches from there (left if
    sigma1(0) > 0, right if < 0); as |tau| grows it climbs the lobes ahead and passes when |tau|
    exceeds tau_pair = max over s > s* of sigma1(s) (isotropic: K / (8 pi h) at s = (1 + sqrt 2) h).

    Computed with the material turned into the glide frame, on a grid s in [-20 h, 20 h] refined
    by three 100-fold zooms about the maximum. Returns dict: tau_pair, s_pair, s_stable (units of b); tau_largest, the
    largest |sigma1_x'y'| on the planes +-h (the largest lobe, any direction); tau_estimate =
    K(phi) / (8 pi h) (energy-factor form; None unless C is orthotropic)."""
    C = voigt_stiffness(C_33)
    h_value = float(checks.positive("h_over_b", h_over_b))
    Cg = rotate_stiffness(C, -float(phi_value))

    def shear(s):
        return dislocation_stress(s, -h_value, [1.0, 0.0], Cg)[..., 0, 1]

    grid = h_value * np.linspace(-20.0, 20.0, 1601)
    tau = dislocation_stress(grid, -h_value, [1.0, 0.0], Cg)[:, 0, 1]
    i0 = len(grid) // 2                                    # s = 0
    if tau[i0] > 0:
        left = np.flatnonzero(tau[:i0] <= 0)
        start = int(left[-1]) if left.size else 0
    else:
        right = np.flatnonzero(tau[i0:] >= 0)
        start = i0 + int(right[0]) - 1 if right.size else len(grid) - 2
    i = start + int(np.argmax(tau[start:]))
    lo, hi = grid[max(i - 1, start)], grid[min(i + 1, len(grid) - 1)]
    for _ in range(3):            # zoom: each pass narrows the bracket 100-fold (step 5e-9 h at the end)
        fine = np.linspace(lo, hi, 201)
        j = int(np.argmax(shear(fine)))
        lo, hi = fine[max(j - 1, 0)], fine[min(j + 1, 200)]
    s_pair = 0.5 * (lo + hi)
    tau_pair = float(shear(s_pair))
    largest = float(np.abs(tau).max())
    ortho = C[0, 2] == 0.0 and C[1, 2] == 0.0
    return dict(tau_pair=tau_pair, s_pair=float(s_pair), s_stable=float(grid[start]),
                tau_largest=max(largest, tau_pair),
                tau_estimate=energy_factor(C, phi_value) / (8 * math.pi * h_value) if ortho else None)


def passing_strain_exact(C_33, phi_value=GLIDE_ANGLE, h_over_b=1.0) -> dict:
    """|e_yy| of the box at |tau| = tau_P for an orthotropic C_33, with tau_P from ``passing_stress``:
    strain_pair (the vacancy pair's path), strain_largest (the largest lobe), strain_estimate
    (energy factor), and the stresses of ``passing_stress``."""
    C = _orthotropic(C_33)
    ps = passing_stress(C, phi_value, h_over_b)
    tau_per_strain = abs(box_glide_frame(C, phi_value)[0, 1]) * C[1, 1]
    return dict(strain_pair=float(ps["tau_pair"] / tau_per_strain),
                strain_largest=float(ps["tau_largest"] / tau_per_strain),
                strain_estimate=passing_strain_estimate(C, phi_value, h_over_b), **ps)


def hole_resolved_shear(x_value, y_value, a_value, sigma_far_22, C_33, phi_value=GLIDE_ANGLE) -> np.ndarray:
    """sigma_x'y' of the anisotropic hole field (``theory.lattice.anisotropic.hole_stress_cartesian``) in the
    glide frame at phi, shape broadcast(x, y)."""
    return rotate_stress(hole_stress_cartesian(x_value, y_value, a_value, sigma_far_22, C_33), phi_value)[..., 0, 1]
