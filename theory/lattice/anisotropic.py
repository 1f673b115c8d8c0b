"""Lekhnitskii: a traction-free circular hole of radius a in an infinite, rectilinearly anisotropic
2D solid under a uniform far-field stress (sigma_xx, sigma_yy, sigma_xy) (Lekhnitskii, Anisotropic
Plates, Sec. 31; Savin, Stress Concentration around Holes, Ch. II).

Material. The in-plane stiffness in Voigt form, stress (s_xx, s_yy, s_xy) = C (e_xx, e_yy, 2 e_xy),

    C = [[C11, C12, C16], [C12, C22, C26], [C16, C26, C66]]   (C11 = C_xxxx, C22 = C_yyyy,
                                                               C12 = C_xxyy, C66 = C_xyxy),

symmetric positive definite (units of a 2D stress), and its compliance a = C^-1 (a_ij). The Airy
function F (s_xx = F_yy, s_yy = F_xx, s_xy = -F_xy) of a compatible field obeys
a22 F_xxxx - 2 a26 F_xxxy + (2 a12 + a66) F_xxyy - 2 a16 F_xyyy + a11 F_yyyy = 0, solved by
F = 2 Re[F1(z1) + F2(z2)], z_k = x + mu_k y, where mu_1, mu_2 (Im > 0) are roots of the
characteristic equation ``characteristic_polynomial_expr``. The field depends on the material
only through mu_1, mu_2; an isotropic solid has the double root mu = i.

Hole. The uniform load has the Airy function F_inf = (s_xx y^2 + s_yy x^2 - 2 s_xy x y)/2. The
maps z_k = a [(1 - i mu_k) zeta_k + (1 + i mu_k) / zeta_k] / 2 send |zeta_k| = 1 to the hole edge
(both to the point a (cos t, sin t) at zeta = e^{it}), and the perturbation potentials
Phi_k = F_k' = c_k / zeta_k decay far away. The edge is traction free when F_x and F_y of the
total field are constant on it, which fixes (``hole_constants_expr``)

    c_1 + c_2 = -a (s_yy - i s_xy) / 2,      mu_1 c_1 + mu_2 c_2 = a (s_xy - i s_xx) / 2.

The stresses are s_xx = s_xx^inf + 2 Re sum mu_k^2 Phi_k', s_yy = s_yy^inf + 2 Re sum Phi_k',
s_xy = s_xy^inf - 2 Re sum mu_k Phi_k', with Phi_k' = dPhi_k/dz_k
= -2 c_k / (a [(1 - i mu_k) zeta_k^2 - (1 + i mu_k)]) (``hole_cartesian_expr``; polar
components ``hole_polar_expr``). The tests prove the edge traction free, the field in
equilibrium and compatible, the far field equal to the load, the isotropic limit equal to Kirsch
and the orthotropic concentration factor equal to its closed form
(``orthotropic_concentration_expr``).

Numbers. ``zeta`` inverts the map (the root with |zeta| >= 1); the stresses are generated from
the expressions (``theory.tools.codegen.numeric``) over the real and imaginary parts of mu_k, zeta_k.
Each c_k carries 1/(mu_1 - mu_2), so near the isotropic double root the two terms cancel: for
|mu_1 - mu_2| < ``DEGENERATE_SPLIT`` Im(mu) the field, an even analytic function of
d = (mu_1 - mu_2)/2 at fixed mean, is interpolated in d^2 from three splits
(``symmetric_in_roots``), accurate to ~1e-12 of the load.

Tension-positive; stresses in the units of the load, lengths in any common unit.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from theory.tools import checks
from theory.tools.codegen import numeric
from theory.tools.frames import rotate_tensor_expr
from theory.lattice.stiffness import binary_exponent, voigt_stiffness
from theory.tools.symbols import a, sxx, sxy, syy, theta, x, y

# stiffness (Voigt) and compliance entries of a 2D solid
C11, C12, C16, C22, C26, C66 = sp.symbols("C_11 C_12 C_16 C_22 C_26 C_66", real=True)
a11, a12, a16, a22, a26, a66 = sp.symbols("a_11 a_12 a_16 a_22 a_26 a_66", real=True)
#: a complex root of the characteristic equation (no assumptions)
mu_c = sp.Symbol("mu")
# real and imaginary parts of mu_1, mu_2 and of the mapped points zeta_1, zeta_2
m1r, m1i, m2r, m2i = sp.symbols("mu_1r mu_1i mu_2r mu_2i", real=True)
w1r, w1i, w2r, w2i = sp.symbols("zeta_1r zeta_1i zeta_2r zeta_2i", real=True)

STIFFNESS_SYMBOLS = (C11, C12, C16, C22, C26, C66)
COMPLIANCE_SYMBOLS = (a11, a12, a16, a22, a26, a66)
FIELD_ARGS = (m1r, m1i, m2r, m2i, w1r, w1i, w2r, w2i, sxx, syy, sxy, a)

#: Below this |mu_1 - mu_2| / Im(mu) the field is interpolated from three wider splits (module).
DEGENERATE_SPLIT = 6e-3


@functools.lru_cache(maxsize=None)
def stiffness_voigt_expr() -> sp.Matrix:
    """The general in-plane stiffness [[C11, C12, C16], [C12, C22, C26], [C16, C26, C66]]."""
    return sp.Matrix([[C11, C12, C16], [C12, C22, C26], [C16, C26, C66]])


@functools.lru_cache(maxsize=None)
def compliance_voigt_expr() -> sp.Matrix:
    """The compliance a = C^-1 of ``stiffness_voigt_expr``, (e_xx, e_yy, 2 e_xy) = a s."""
    return stiffness_voigt_expr().inv().applyfunc(sp.factor)


@functools.lru_cache(maxsize=None)
def characteristic_polynomial_expr() -> sp.Expr:
    """Lekhnitskii's characteristic polynomial in mu of the compliance a_ij:
    a11 mu^4 - 2 a16 mu^3 + (2 a12 + a66) mu^2 - 2 a26 mu + a22 (the operator acting on F(x + mu y))."""
    return a11 * mu_c**4 - 2 * a16 * mu_c**3 + (2 * a12 + a66) * mu_c**2 - 2 * a26 * mu_c + a22


@functools.lru_cache(maxsize=None)
def orthotropic_roots_expr() -> sp.Matrix:
    """(beta_1 + beta_2, beta_1 beta_2) of the orthotropic roots mu_k = i beta_k (a16 = a26 = 0):
    (sqrt((2 a12 + a66)/a11 + 2 sqrt(a22/a11)), sqrt(a22/a11)); both are symmetric in the roots, so
    they stay well conditioned at the isotropic double root (1, 1).

    >>> orthotropic_roots_expr().T
    Matrix([[sqrt((2*a_12 + a_66)/a_11 + 2*sqrt(a_22)/sqrt(a_11)), sqrt(a_22)/sqrt(a_11)]])
    """
    p = sp.sqrt(a22) / sp.sqrt(a11)
    return sp.Matrix([sp.sqrt((2 * a12 + a66) / a11 + 2 * p), p])


@functools.lru_cache(maxsize=None)
def engineering_constants_expr() -> sp.Matrix:
    """(E_x, E_y, G_xy, nu_yx) of an orthotropic compliance: 1/a11, 1/a22, 1/a66 and
    nu_yx = -a12 / a22 = -e_xx / e_yy under a load along y alone."""
    return sp.Matrix([1 / a11, 1 / a22, 1 / a66, -a12 / a22])


@functools.lru_cache(maxsize=None)
def orthotropic_concentration_expr() -> sp.Matrix:
    """Closed forms of sigma_thth at the hole edge over the far load, orthotropic axes x, y:
    [K_y, K_x] with K_y = 1 + sqrt(2 (sqrt(E_y/E_x) - nu_yx) + E_y/G_xy) (load along y, edge point
    theta = 0) and K_x = 1 + sqrt(2 (sqrt(E_x/E_y) - nu_xy) + E_x/G_xy) (load along x, theta = 90 deg,
    nu_xy = nu_yx E_x / E_y), in the compliance a_ij (``engineering_constants_expr``)."""
    Ex, Ey, G, nu_yx = engineering_constants_expr()
    nu_xy = nu_yx * Ex / Ey
    return sp.Matrix([1 + sp.sqrt(2 * (sp.sqrt(Ey / Ex) - nu_yx) + Ey / G),
                      1 + sp.sqrt(2 * (sp.sqrt(Ex / Ey) - nu_xy) + Ex / G)])


def _complex_roots():
    return m1r + sp.I * m1i, m2r + sp.I * m2i


@functools.lru_cache(maxsize=None)
def mapping_expr() -> sp.Matrix:
    """[z_1, z_2] as functions of zeta_1, zeta_2 (complex; real and imaginary parts as symbols)."""
    out = []
    for mu_k, (wr, wi) in zip(_complex_roots(), ((w1r, w1i), (w2r, w2i))):
        zeta_k = wr + sp.I * wi
        out.append(a * ((1 - sp.I * mu_k) * zeta_k + (1 + sp.I * mu_k) / zeta_k) / 2)
    return sp.Matrix(out)


@functools.lru_cache(maxsize=None)
def hole_constants_expr() -> sp.Matrix:
    """[c_1, c_2] of the perturbation potentials Phi_k = c_k / zeta_k (the traction-free edge)."""
    mu1, mu2 = _complex_roots()
    rhs_1 = -a * (syy - sp.I * sxy) / 2
    rhs_2 = a * (sxy - sp.I * sxx) / 2
    c1 = (rhs_2 - mu2 * rhs_1) / (mu1 - mu2)
    c2 = (mu1 * rhs_1 - rhs_2) / (mu1 - mu2)
    return sp.Matrix([c1, c2])


@functools.lru_cache(maxsize=None)
def potential_derivatives_expr() -> sp.Matrix:
    """[Phi_1'(z_1), Phi_2'(z_2)] in terms of zeta_1, zeta_2 (complex)."""
    out = []
    for mu_k, c_k, (wr, wi) in zip(_complex_roots(), hole_constants_expr(), ((w1r, w1i), (w2r, w2i))):
        zeta_k = wr + sp.I * wi
        out.append(-2 * c_k / (a * ((1 - sp.I * mu_k) * zeta_k**2 - (1 + sp.I * mu_k))))
    return sp.Matrix(out)


@functools.lru_cache(maxsize=None)
def hole_cartesian_expr() -> sp.Matrix:
    """Cartesian stresses [[xx, xy], [yx, yy]] of the loaded plate with the hole, in FIELD_ARGS."""
    mu1, mu2 = _complex_roots()
    d1, d2 = potential_derivatives_expr()
    s_xx = sxx + 2 * sp.re(mu1**2 * d1 + mu2**2 * d2)
    s_yy = syy + 2 * sp.re(d1 + d2)
    s_xy = sxy - 2 * sp.re(mu1 * d1 + mu2 * d2)
    return sp.Matrix([[s_xx, s_xy], [s_xy, s_yy]])


@functools.lru_cache(maxsize=None)
def hole_polar_expr() -> sp.Matrix:
    """Polar stresses [[rr, r th], [th r, th th]] at angle theta (FIELD_ARGS + (theta,))."""
    return rotate_tensor_expr(hole_cartesian_expr(), theta)


@functools.lru_cache(maxsize=None)
def uniform_airy_expr() -> sp.Expr:
    """F_inf = (s_xx y^2 + s_yy x^2 - 2 s_xy x y) / 2, the Airy function of the far load."""
    return (sxx * y**2 + syy * x**2 - 2 * sxy * x * y) / 2


# ---------------------------------------------------------------- numeric: the roots


def characteristic_roots(C_33) -> tuple[complex, complex]:
    """(mu_1, mu_2), the roots with Im > 0 of the characteristic polynomial of the stiffness C_33
    (validated by ``voigt_stiffness``). Orthotropic (C16 = C26 = 0): mu = i beta from the
    symmetric functions of ``orthotropic_roots_expr``; otherwise numpy's companion-matrix roots.

    >>> [complex(round(m.real, 12), round(m.imag, 12)) for m in characteristic_roots(np.diag([3.0, 3.0, 1.5]))]
    [1j, 1j]
    """
    C = voigt_stiffness(C_33)
    comp = np.linalg.inv(np.ldexp(C, -binary_exponent(C)))  # the roots do not depend on the unit
    A11, A12, A16 = comp[0, 0], comp[0, 1], comp[0, 2]
    A22, A26, A66 = comp[1, 1], comp[1, 2], comp[2, 2]
    if C[0, 2] == 0.0 and C[1, 2] == 0.0:
        s, p = numeric(orthotropic_roots_expr, (a11, a12, a22, a66))(A11, A12, A22, A66)[:, 0]
        disc = complex(s * s - 4.0 * p)
        root = np.sqrt(disc)
        b1, b2 = 0.5 * (s + root), 0.5 * (s - root)
        return complex(1j * b1), complex(1j * b2)
    roots = np.roots([A11, -2.0 * A16, 2.0 * A12 + A66, -2.0 * A26, A22])
    upper = sorted(roots[roots.imag > 0], key=lambda m: (m.real, m.imag))
    if len(upper) != 2:
        raise ValueError(f"C_33: the characteristic roots {roots.tolist()} do not split into two "
                         "conjugate pairs (the stiffness is not positive definite)")
    return complex(upper[0]), complex(upper[1])


# ---------------------------------------------------------------- numeric: the field

def zeta(x_value, y_value, a_value, mu) -> np.ndarray:
    """zeta_k (complex array, shape of x, y) with z_k = x + mu y = a [(1 - i mu) zeta + (1 + i mu)/zeta]/2
    and |zeta| >= 1 (the root outside the unit circle; the other has |zeta| <= |1 + i mu|/|1 - i mu| < 1)."""
    z = np.asarray(x_value, dtype=np.float64) + mu * np.asarray(y_value, dtype=np.float64)
    root = np.sqrt(z * z - a_value * a_value * (1.0 + mu * mu) + 0j)
    plus = (z + root) / (a_value * (1.0 - 1j * mu))
    minus = (z - root) / (a_value * (1.0 - 1j * mu))
    return np.where(np.abs(plus) >= np.abs(minus), plus, minus)


def _field_at(x_value, y_value, a_value, far_22, mu1, mu2, polar_theta=None):
    z1 = zeta(x_value, y_value, a_value, mu1)
    z2 = zeta(x_value, y_value, a_value, mu2)
    args = (mu1.real, mu1.imag, mu2.real, mu2.imag, z1.real, z1.imag, z2.real, z2.imag,
            far_22[0, 0], far_22[1, 1], far_22[0, 1], a_value)
    if polar_theta is None:
        return numeric(hole_cartesian_expr, FIELD_ARGS)(*args)
    return numeric(hole_polar_expr, FIELD_ARGS + (theta,))(*args, polar_theta)


def symmetric_in_roots(fn, mu1: complex, mu2: complex):
    """fn(mu1, mu2) for a function symmetric in the two roots and analytic in them whose terms carry
    1/(mu1 - mu2) (the hole and dislocation fields): evaluated directly when the split is at least
    DEGENERATE_SPLIT Im(mu), else interpolated in d^2, d = (mu1 - mu2)/2 at the mean root, from the
    splits 1/3, 2/3 and 1 times that (fn is even in d: the quadratic in d^2 through them leaves
    ~(DEGENERATE_SPLIT)^6 of the field, round-off ~eps / DEGENERATE_SPLIT)."""
    mean, half = 0.5 * (mu1 + mu2), 0.5 * (mu1 - mu2)
    step = DEGENERATE_SPLIT / 3.0 * mean.imag
    if abs(half) >= 3.0 * step:
        return fn(mu1, mu2)
    unit = half / abs(half) if half != 0 else 1.0
    h2 = np.array([1.0, 4.0, 9.0]) * step**2
    vals = [fn(mean + np.sqrt(q) * unit, mean - np.sqrt(q) * unit) for q in h2]
    t = abs(half) ** 2
    weights = [np.prod([(t - h2[j]) / (h2[i] - h2[j]) for j in range(3) if j != i]) for i in range(3)]
    return sum(w * v for w, v in zip(weights, vals))


def _hole_field(x_value, y_value, a_value, far_22, mu1, mu2, polar_theta=None):
    """The field at the roots (mu_1, mu_2), safe at the double root (``symmetric_in_roots``)."""
    return symmetric_in_roots(lambda m1, m2: _field_at(x_value, y_value, a_value, far_22, m1, m2,
                                                       polar_theta), mu1, mu2)


def _far(sigma_far_22):
    far = checks.tensor22("sigma_far_22", sigma_far_22)
    if far.shape != (2, 2) or abs(far[0, 1] - far[1, 0]) > 1e-12 * np.abs(far).max():
        raise ValueError(f"sigma_far_22 must be one symmetric 2x2 stress, got {far.tolist()}")
    return 0.5 * (far + far.T)


def hole_stress_cartesian(x_value, y_value, a_value, sigma_far_22, C_33) -> np.ndarray:
    """Cartesian stresses (shape broadcast(x, y) + (2, 2)) of the plate with a traction-free hole of
    radius a centred at the origin, far load ``sigma_far_22`` (symmetric 2x2, tension-positive),
    stiffness C_33 (Voigt, ``voigt_stiffness``). Requires hypot(x, y) >= a > 0.

    >>> iso = [[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]]   # isotropic, nu = 1/3: Kirsch
    >>> round(float(hole_stress_cartesian(1.0, 0.0, 1.0, [[0.0, 0.0], [0.0, 1.0]], iso)[1, 1]), 10)
    3.0
    """
    x_value = checks.finite("x", x_value)
    y_value = checks.finite("y", y_value)
    _, a_value = checks.outside_hole(np.hypot(x_value, y_value), a_value)
    mu1, mu2 = characteristic_roots(C_33)
    return _hole_field(x_value, y_value, float(a_value), _far(sigma_far_22), mu1, mu2)


def hole_stress_polar(r_value, theta_value, a_value, sigma_far_22, C_33) -> np.ndarray:
    """Polar stresses [[rr, r th], [th r, th th]] (shape broadcast(r, theta) + (2, 2)) at (r, theta),
    r >= a > 0; otherwise as ``hole_stress_cartesian``."""
    r_value, a_value = checks.outside_hole(r_value, a_value)
    theta_value = checks.finite("theta", theta_value)
    mu1, mu2 = characteristic_roots(C_33)
    r_b, t_b = np.broadcast_arrays(r_value, theta_value)
    return _hole_field(r_b * np.cos(t_b), r_b * np.sin(t_b), float(a_value), _far(sigma_far_22),
                       mu1, mu2, polar_theta=t_b)


def concentration_factor(C_33, sigma_far_22) -> float:
    """sigma_thth at the hole edge theta = 0 over the far sigma_yy (the hole's side point under a
    load along y), for stiffness C_33 and far load ``sigma_far_22`` (sigma_yy != 0).

    >>> iso = [[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]]   # isotropic, nu = 1/3
    >>> round(concentration_factor(iso, [[-1/3, 0.0], [0.0, -1.0]]), 10)   # 3 - nu
    2.6666666667
    """
    far = _far(sigma_far_22)
    if far[1, 1] == 0:
        raise ValueError("sigma_far_22 must have sigma_yy != 0 (the factor is over it)")
    edge = hole_stress_polar(1.0, 0.0, 1.0, far, C_33)
    return float(edge[1, 1] / far[1, 1])


def orthotropic_concentration_closed_form(C_33) -> tuple[float, float]:
    """(K_y, K_x) of ``orthotropic_concentration_expr`` for an orthotropic stiffness C_33."""
    C = voigt_stiffness(C_33)
    if C[0, 2] != 0.0 or C[1, 2] != 0.0:
        raise ValueError("C_33 must be orthotropic in x, y (C16 = C26 = 0) for this closed form")
    comp = np.linalg.inv(C)
    ky, kx = numeric(orthotropic_concentration_expr, (a11, a12, a22, a66))(
        comp[0, 0], comp[0, 1], comp[1, 1], comp[2, 2])[:, 0]
    return float(ky), float(kx)
