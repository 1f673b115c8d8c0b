"""Newton's jitted step helpers: the Anderson-accelerated chord step and the step's statistics.

:func:`anderson_step` accelerates :func:`sim.minimizers.newton.newton`'s chord iterations;
:func:`step_stats` gives its line search the largest particle move and the slope of a step.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def anderson_step(x_hist, g_hist, n_hist, pos_n2, g):
    """Anderson acceleration of the chord iteration x <- x + g(x), g = C^-1 f(x) with a fixed
    factor C (type II, depth m = x_hist.shape[0] - 1, 1 or 2).

    ``x_hist``, ``g_hist`` (m + 1, 2N): the last iterates and their g, oldest first, ``n_hist``
    of them valid; the current (pos_n2, g) is appended (the oldest dropped when full). With k >= 1
    earlier ones, the step is d = g - (dX + dG) gamma, gamma minimizing |g - dG gamma| over the
    k <= m last differences (normal equations, solved directly for k <= 2); for the linearized
    problem that is GMRES on C^-1 H, so the iterates converge faster than the chord's linear rate.
    Falls back to d = g when the differences are (near) dependent. Returns (d, n_hist)."""
    m1, n = x_hist.shape
    if not 2 <= m1 <= 3:
        raise ValueError("anderson_step: depth (x_hist.shape[0] - 1) must be 1 or 2")
    if n_hist == m1:
        for q in range(m1 - 1):
            x_hist[q, :] = x_hist[q + 1, :]
            g_hist[q, :] = g_hist[q + 1, :]
        n_hist -= 1
    xr = pos_n2.ravel()
    for i in range(n):
        x_hist[n_hist, i] = xr[i]
        g_hist[n_hist, i] = g[i]
    n_hist += 1
    k = n_hist - 1  # differences available, at most the depth
    d = g.copy()
    if k == 0:
        return d, n_hist
    a = np.zeros((2, 2))
    b = np.zeros(2)
    last = n_hist - 1
    for p in range(k):
        for q in range(p, k):
            s = 0.0
            for i in range(n):
                s += ((g_hist[last - p, i] - g_hist[last - p - 1, i])
                      * (g_hist[last - q, i] - g_hist[last - q - 1, i]))
            a[p, q] = s
            a[q, p] = s
        s = 0.0
        for i in range(n):
            s += (g_hist[last - p, i] - g_hist[last - p - 1, i]) * g[i]
        b[p] = s
    if k == 1:
        if not a[0, 0] > 0.0:
            return d, n_hist
        gam0, gam1 = b[0] / a[0, 0], 0.0
    else:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1]
        if not det > 1e-12 * a[0, 0] * a[1, 1]:  # (near) dependent differences: depth 1
            if not a[0, 0] > 0.0:
                return d, n_hist
            gam0, gam1 = b[0] / a[0, 0], 0.0
        else:
            gam0 = (a[1, 1] * b[0] - a[0, 1] * b[1]) / det
            gam1 = (a[0, 0] * b[1] - a[0, 1] * b[0]) / det
    for i in range(n):
        c = gam0 * ((x_hist[last, i] - x_hist[last - 1, i])
                    + (g_hist[last, i] - g_hist[last - 1, i]))
        if k == 2:
            c += gam1 * ((x_hist[last - 1, i] - x_hist[last - 2, i])
                         + (g_hist[last - 1, i] - g_hist[last - 2, i]))
        d[i] -= c
    return d, n_hist


@njit(cache=True)
def step_stats(d, f_n2):
    """(largest particle displacement of the step ``d`` (2N,), slope f . d): what the line
    search needs."""
    slope = 0.0
    for a in range(f_n2.shape[0]):
        slope += f_n2[a, 0] * d[2 * a]
        slope += f_n2[a, 1] * d[2 * a + 1]
    return _max_disp(d), slope


@njit(cache=True)
def _max_disp(d):
    m = 0.0
    for i in range(d.shape[0] // 2):
        a = d[2 * i] * d[2 * i] + d[2 * i + 1] * d[2 * i + 1]
        if a > m:
            m = a
    return math.sqrt(m)
