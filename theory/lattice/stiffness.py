"""The in-plane stiffness of a 2D solid, numerically: its Voigt form checked (finite, symmetric,
positive definite and not nearly singular, :func:`voigt_stiffness`), an orthotropic one from its
four moduli, the fourth-order tensor and back, and its rotation. Units: any 2D stress; Voigt
order (xx, yy, xy) with the engineering shear 2 e_xy (:mod:`theory.lattice.anisotropic`'s convention)."""
from __future__ import annotations

import math

import numpy as np

from theory.tools import checks


#: The smallest eigenvalue of a stiffness over its largest must be at least this (the eigenvalues
#: of its Mandel form diag(1, 1, sqrt 2) C diag(1, 1, sqrt 2), those of the fourth-order tensor
#: acting on strains: the same in every frame). The check is relative, so it does not depend on
#: the unit of the moduli; its reason is round-off: every number goes through C^-1 and the
#: characteristic roots, whose float64 error grows as the inverse of that ratio (measured on random
#: orthotropic stiffnesses: the numeric Lekhnitskii concentration factor and its closed form
#: differ by at most 1.2e-10 down to a ratio of 1e-6, 5.5e-8 at 1e-10, 3.1e-6 at 1e-12). At 1e-6
#: the numbers keep 9 digits (the 1e-9 the summary's own cross-check asks); a stiffness below it
#: is, to float64, one with a strain of zero energy. Compared to 1e-9 relative, so a stiffness
#: and its rotations (equal ratios up to round-off) pass or fail together.
MIN_EIGEN_RATIO = 1e-6


MANDEL = np.array([1.0, 1.0, math.sqrt(2.0)])


def binary_exponent(C) -> int:
    """e with max |C| in [2^(e-1), 2^e): ``np.ldexp(C, -e)`` is C in a unit of its own scale,
    exactly (a power of two: every later operation rounds as it would have on C)."""
    return int(np.frexp(np.abs(np.asarray(C, dtype=np.float64)).max())[1])


def voigt_stiffness(C_33, name: str = "C_33") -> np.ndarray:
    """A validated in-plane stiffness (3, 3): finite, symmetric (to 1e-12 of its largest entry)
    and positive definite with its eigenvalues within a factor 1 / MIN_EIGEN_RATIO of each other
    (checked on the stiffness over a power of two near its largest entry, so the scale drops out
    and nothing overflows), else ValueError naming ``name``."""
    C = checks.finite(name, C_33)
    if C.shape != (3, 3):
        raise ValueError(f"{name} must be a 3x3 Voigt stiffness, got shape {C.shape}")
    if not np.any(C):
        raise ValueError(f"{name} must be positive definite, got the zero stiffness")
    e = binary_exponent(C)
    unit = np.ldexp(C, -e)
    if not np.allclose(unit, unit.T, rtol=0.0, atol=1e-12):
        raise ValueError(f"{name} must be symmetric (a stiffness with major symmetry), got {C.tolist()}")
    sym = 0.5 * C + 0.5 * C.T  # = 0.5 (C + C^T) to the bit, without overflow
    eig = np.linalg.eigvalsh(MANDEL[:, None] * np.ldexp(sym, -e) * MANDEL[None, :])
    if eig[0] <= 0:
        raise ValueError(f"{name} must be positive definite (eigenvalues {np.ldexp(eig, e).tolist()}): "
                         "the solid would have a strain of zero or negative energy")
    if eig[0] < MIN_EIGEN_RATIO * (1.0 - 1e-9) * eig[-1]:
        raise ValueError(f"{name}: the stiffness is nearly singular, its smallest eigenvalue "
                         f"{eig[0] / eig[-1]:.3g} of its largest; valid: at least {MIN_EIGEN_RATIO:g} "
                         "(below, float64 round-off leaves fewer than 9 digits)")
    return sym


def orthotropic_stiffness(moduli, name: str = "moduli") -> np.ndarray:
    """The Voigt stiffness (3, 3) of the four orthotropic moduli (C_xxxx, C_yyyy, C_xxyy, C_xyxy);
    ValueError naming ``name`` for a wrong count, a non-finite value or a stiffness that is not
    positive definite (C_xxxx > 0, C_yyyy > 0, C_xyxy > 0 and C_xxyy^2 < C_xxxx C_yyyy) or
    nearly singular (:func:`voigt_stiffness`).

    >>> orthotropic_stiffness([3, 3, 1, 1]).tolist()
    [[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]]
    """
    try:
        vals = np.asarray(moduli, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be four numbers C_xxxx, C_yyyy, C_xxyy, C_xyxy, got {moduli!r}") from exc
    if vals.shape != (4,):
        raise ValueError(f"{name} must be four numbers C_xxxx, C_yyyy, C_xxyy, C_xyxy, got {vals.size}")
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"{name} must be finite, got {vals.tolist()}")
    cxx, cyy, cxy, css = np.ldexp(vals, -binary_exponent(vals)) if np.any(vals) else vals  # no overflow
    if not (cxx > 0 and cyy > 0 and css > 0 and cxy * cxy < cxx * cyy):
        raise ValueError(f"{name} must be positive definite (C_xxxx > 0, C_yyyy > 0, C_xyxy > 0, "
                         f"C_xxyy^2 < C_xxxx C_yyyy), got {vals.tolist()}")
    cxx, cyy, cxy, css = vals
    return voigt_stiffness([[cxx, cxy, 0.0], [cxy, cyy, 0.0], [0.0, 0.0, css]], name)


def voigt_to_tensor(C_33) -> np.ndarray:
    """The fully symmetric tensor C_ijkl (2, 2, 2, 2) of a Voigt stiffness (3, 3)."""
    C = np.asarray(C_33, dtype=np.float64)
    idx = {(0, 0): 0, (1, 1): 1, (0, 1): 2, (1, 0): 2}
    T = np.empty((2, 2, 2, 2))
    for (i, j), p in idx.items():
        for (k, l), q in idx.items():
            T[i, j, k, l] = C[p, q]
    return T


def tensor_to_voigt(C_2222) -> np.ndarray:
    """The Voigt stiffness (3, 3) of the fully symmetrized part of a tangent C_ijkl (2, 2, 2, 2):
    the mean over the minor (ij, kl) and major (ij <-> kl) index swaps."""
    T = np.asarray(C_2222, dtype=np.float64)
    T = 0.25 * (T + T.transpose(1, 0, 2, 3) + T.transpose(0, 1, 3, 2) + T.transpose(1, 0, 3, 2))
    T = 0.5 * (T + T.transpose(2, 3, 0, 1))
    pairs = ((0, 0), (1, 1), (0, 1))
    return np.array([[T[i, j, k, l] for (k, l) in pairs] for (i, j) in pairs])


def rotate_stiffness(C_33, angle) -> np.ndarray:
    """The Voigt stiffness of the material turned by ``angle`` (rad, counter-clockwise):
    C'_ijkl = R_ia R_jb R_kc R_ld C_abcd with R the rotation by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    T = np.einsum("ia,jb,kc,ld,abcd->ijkl", R, R, R, R, voigt_to_tensor(C_33))
    return tensor_to_voigt(T)
