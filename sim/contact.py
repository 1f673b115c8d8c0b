"""Hertzian contact laws: the particle-particle and particle-wall power laws and their derivatives.

The paper (Model and Method, the two displayed equations for V_pp and V_pw):

    V_pp(r) = c_pp (2R - r)^alpha   for r <= 2R, else 0,     c_pp = sqrt(2R) / (5 D)
    V_pw(h) = c_pw (R - h)^alpha    for h <= R,  else 0,     c_pw = 2 sqrt(R) / (5 D'),  D' = D / 2
    D = 3 (1 - nu^2) / (2 E)

r is the centre-centre distance, h the *signed* distance from a particle centre to a wall (positive
on the box side, so a centre that has crossed a wall keeps a smooth, growing overlap). alpha = 5/2
is Hertz; the paper's stiffer variant uses alpha = 7/2 with the same prefactors. Any alpha > 2 is
accepted: then the value, the first and the second derivative all vanish continuously at contact,
so the total energy is C^2 and the Hessian is continuous.

Every kernel returns the value and its first and second derivatives side by side; units R = E = 1
unless stated (energies in E R^2 per unit thickness, lengths in R).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


def contact_prefactors(E: float = 1.0, nu: float = 1.0 / 3.0, R: float = 1.0) -> tuple[float, float]:
    """Prefactors ``(c_pp, c_pw)`` of the pair and wall laws (paper, Model and Method).

    c_pp = sqrt(2R) / (5D), c_pw = 2 sqrt(R) / (5D') with D = 3(1 - nu^2)/(2E) and D' = D/2, so
    c_pw / c_pp = 2 sqrt(2) for any E, nu, R.

    Parameters: E > 0 (Young's modulus, finite), -1 < nu < 1 (Poisson ratio), R > 0 (radius).

    >>> c_pp, c_pw = contact_prefactors()          # E = 1, nu = 1/3, R = 1: D = 4/3
    >>> round(c_pp, 12), round(c_pw, 12)
    (0.212132034356, 0.6)
    """
    E, nu, R = float(E), float(nu), float(R)
    if not (math.isfinite(E) and E > 0.0):
        raise ValueError(f"E must be finite and > 0, got {E!r}")
    if not (math.isfinite(nu) and -1.0 < nu < 1.0):
        raise ValueError(f"nu must satisfy -1 < nu < 1, got {nu!r}")
    if not (math.isfinite(R) and R > 0.0):
        raise ValueError(f"R must be finite and > 0, got {R!r}")
    D = 3.0 * (1.0 - nu * nu) / (2.0 * E)
    D_wall = D / 2.0
    return math.sqrt(2.0 * R) / (5.0 * D), 2.0 * math.sqrt(R) / (5.0 * D_wall)


def check_law(R: float, alpha: float, c_pp: float, c_pw: float) -> None:
    """Raise ValueError unless R > 0, alpha > 2 and c_pp, c_pw >= 0 (all finite)."""
    if not (math.isfinite(R) and R > 0.0):
        raise ValueError(f"R must be finite and > 0, got {R!r}")
    if not (math.isfinite(alpha) and alpha > 2.0):
        raise ValueError(f"alpha must be finite and > 2 (Hessian continuous at contact), got {alpha!r}")
    if not (math.isfinite(c_pp) and c_pp >= 0.0):
        raise ValueError(f"c_pp must be finite and >= 0, got {c_pp!r}")
    if not (math.isfinite(c_pw) and c_pw >= 0.0):
        raise ValueError(f"c_pw must be finite and >= 0, got {c_pw!r}")


@dataclass(frozen=True)
class Law:
    """The contact law: radius R, exponent alpha, pair and wall prefactors c_pp, c_pw (above).
    ``args()`` is the tuple (R, alpha, c_pp, c_pw) every jitted kernel of ``sim`` takes."""

    R: float = 1.0
    alpha: float = 2.5
    c_pp: float = 0.0
    c_pw: float = 0.0

    @classmethod
    def hertz(cls, E=1.0, nu=1.0 / 3.0, R=1.0, alpha=2.5) -> "Law":
        c_pp, c_pw = contact_prefactors(E, nu, R)
        return cls(float(R), float(alpha), c_pp, c_pw)

    @classmethod
    def from_scene(cls, scene) -> "Law":
        return cls.hertz(scene.E, scene.nu, scene.R, scene.alpha)

    def args(self):
        return (self.R, self.alpha, self.c_pp, self.c_pw)


@njit(cache=True)
def power_law(delta, c, alpha):
    """v(delta) = c delta^alpha for delta > 0, else 0; returns ``(v, dv_ddelta, d2v_ddelta2)``.

    delta is the overlap (length), c the prefactor, alpha > 2 the exponent. One power is taken,
    delta^(alpha - 2), which stays finite as delta -> 0+ because alpha - 2 > 0 (for alpha = 5/2 and
    7/2 it is a square root).

    >>> power_law(2.0, 1.0, 2.5)[0] == 2.0 ** 2.5
    True
    >>> power_law(-0.1, 1.0, 2.5)
    (0.0, 0.0, 0.0)
    """
    if not delta > 0.0:
        return 0.0, 0.0, 0.0
    e = alpha - 2.0
    if e == 0.5:  # Hertz, alpha = 5/2: a square root is exact to rounding and faster than pow
        p = math.sqrt(delta)
    elif e == 1.5:  # the stiff law, alpha = 7/2
        p = delta * math.sqrt(delta)
    else:
        p = delta ** e
    d2v = c * alpha * (alpha - 1.0) * p
    dv = c * alpha * p * delta
    v = c * p * delta * delta
    return v, dv, d2v


@njit(cache=True)
def pair_potential(r, R, alpha, c_pp):
    """V_pp(r) = c_pp (2R - r)^alpha for r <= 2R (paper, eq. for V_pp); ``(phi, dphi_dr, d2phi_dr2)``.

    >>> phi, dphi, d2phi = pair_potential(1.5, 1.0, 2.5, 1.0)   # overlap 1/2
    >>> round(phi, 12), round(dphi, 12), round(d2phi, 12)
    (0.176776695297, -0.883883476483, 2.65165042945)
    """
    v, dv, d2v = power_law(2.0 * R - r, c_pp, alpha)
    return v, 0.0 - dv, d2v  # 0.0 - dv: no -0.0 out of contact


@njit(cache=True)
def wall_potential(h, R, alpha, c_pw):
    """V_pw(h) = c_pw (R - h)^alpha for h <= R (paper, eq. for V_pw); ``(phi, dphi_dh, d2phi_dh2)``.

    h is the signed centre-to-wall distance (positive inside the box).

    >>> wall_potential(1.0, 1.0, 2.5, 0.6)      # tangential: no overlap, no force, no stiffness
    (0.0, 0.0, 0.0)
    """
    v, dv, d2v = power_law(R - h, c_pw, alpha)
    return v, 0.0 - dv, d2v  # 0.0 - dv: no -0.0 out of contact


@njit(cache=True)
def piston_strain_derivative(pos_n2, H, H0, R, alpha, c_pw):
    """dG/deps (2N,): H0 V_pw''(H - y_a) on the y-component of each particle within R of the
    piston (the only place where the strain enters)."""
    n = pos_n2.shape[0]
    g = np.zeros(2 * n)
    for a in range(n):
        h = H - pos_n2[a, 1]
        if h < R:
            _, _, d2phi = wall_potential(h, R, alpha, c_pw)
            g[2 * a + 1] = H0 * d2phi
    return g
