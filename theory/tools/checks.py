"""Input validation for the numeric functions of ``theory``: each raises ValueError naming the
parameter and its valid range, and returns the value as a float64 array (or float)."""
from __future__ import annotations

import numpy as np

#: Relative slack allowed on ``r >= a``: a point placed on the hole edge as (a cos t, a sin t) can
#: come back from ``hypot`` a few ulp inside the hole; anything deeper than this is rejected.
RADIUS_RTOL = 1e-12


def finite(name: str, value) -> np.ndarray:
    """``value`` as a float64 array; ValueError unless every entry is finite."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a finite real number or array, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no nan or inf), got {value!r}")
    return arr


def positive(name: str, value) -> np.ndarray:
    """Finite and > 0, else ValueError ``'{name} must be > 0 ...'``."""
    arr = finite(name, value)
    if np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0 (finite), got {value!r}")
    return arr


def at_least(name: str, value, lower: float) -> np.ndarray:
    """Finite and >= ``lower``, else ValueError."""
    arr = finite(name, value)
    if np.any(arr < lower):
        raise ValueError(f"{name} must be >= {lower} (finite), got {value!r}")
    return arr


def open_interval(name: str, value, lower: float, upper: float) -> np.ndarray:
    """Finite and strictly inside (lower, upper), else ValueError."""
    arr = finite(name, value)
    if np.any((arr <= lower) | (arr >= upper)):
        raise ValueError(f"{name} must lie in the open interval ({lower}, {upper}), got {value!r}")
    return arr


def closed_interval(name: str, value, lower: float, upper: float) -> np.ndarray:
    """Finite and in [lower, upper], else ValueError naming the interval."""
    arr = finite(name, value)
    if np.any((arr < lower) | (arr > upper)):
        raise ValueError(f"{name} must lie in [{lower:g}, {upper:g}], got {value!r}")
    return arr


def poisson_ratio(value, name: str = "nu") -> np.ndarray:
    """The 2D isotropic Poisson ratio: finite and in (-1, 1) (positive-definite 2D elasticity)."""
    return open_interval(name, value, -1.0, 1.0)


def outside_hole(r, a) -> tuple[np.ndarray, np.ndarray]:
    """(r, a) as arrays, with a > 0 and r >= a (up to RADIUS_RTOL), else ValueError."""
    a = positive("a", a)
    r = finite("r", r)
    if np.any(r < a * (1.0 - RADIUS_RTOL)):
        raise ValueError(f"r must be >= a (the hole radius): the Kirsch field exists only outside the "
                         f"hole; got min r = {np.min(r)!r} with a = {a!r}")
    return r, a


def tensor22(name: str, value) -> np.ndarray:
    """A finite array of 2x2 tensors, shape (..., 2, 2)."""
    arr = finite(name, value)
    if arr.ndim < 2 or arr.shape[-2:] != (2, 2):
        raise ValueError(f"{name} must have shape (..., 2, 2), got {arr.shape}")
    return arr


def vector2(name: str, value, nonzero: bool = False) -> np.ndarray:
    """A finite array of 2-vectors, shape (..., 2); with ``nonzero`` every vector must have length > 0."""
    arr = finite(name, value)
    if arr.ndim < 1 or arr.shape[-1] != 2:
        raise ValueError(f"{name} must have shape (..., 2), got {arr.shape}")
    if nonzero and np.any(np.hypot(arr[..., 0], arr[..., 1]) == 0):
        raise ValueError(f"{name} must be a non-zero vector (length > 0)")
    return arr
