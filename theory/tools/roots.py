"""Fixed points of a scalar map by grid scan and bisection (numpy only, shared by the symbolic and the
compiled numeric paths of the theory)."""
from __future__ import annotations

import numpy as np


def smallest_fixed_point(u, upper: float, tol: float) -> float | None:
    """Smallest eps in [0, upper) with eps = u(eps), or None if eps - u(eps) never turns from
    negative to non-negative there.

    ``u`` maps a float64 array to an array of the same shape. The sign change is located on a grid of
    2001 points up to upper (1 - 1e-9), then bisected to a bracket narrower than ``tol``.

    >>> round(smallest_fixed_point(lambda e: 0.5 + 0.0 * e, 1.0, 1e-12), 9)
    0.5
    >>> smallest_fixed_point(lambda e: e + 1.0, 1.0, 1e-12) is None
    True
    """
    top = float(upper) * (1.0 - 1e-9)
    grid = np.linspace(0.0, top, 2001)
    gap = grid - u(grid)
    change = np.nonzero((gap[:-1] < 0) & (gap[1:] >= 0))[0]
    if change.size == 0:
        return None
    lo, hi = grid[change[0]], grid[change[0] + 1]
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if mid - float(u(mid)) < 0:
            lo = mid
        else:
            hi = mid
    return float(0.5 * (lo + hi))
