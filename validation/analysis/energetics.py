"""Energy against strain: quadratic fits of the two branches, the rigidity ratio and the gap.

The paper (Fig. 3a) fits E(eps) before and after the vacancy vanishes with quadratics; the
quadratic coefficient is the rigidity, which it finds ~70 % larger once the vacancy is gone.
Errors are one standard error from the least-squares covariance (np.polyfit cov=True), propagated
to the ratio and the gap to first order.
"""
from __future__ import annotations

import math

import numpy as np


def quadratic_fit(strain, energy) -> dict:
    """E = a eps^2 + b eps + c by least squares: {"a", "b", "c", "a_err", "b_err", "c_err",
    "cov" (3x3), "n", "rms"}; needs at least 4 points (so the covariance is defined)."""
    x = np.asarray(strain, float)
    y = np.asarray(energy, float)
    if len(x) < 4:
        raise ValueError(f"strain: a quadratic fit with errors needs >= 4 points, got {len(x)}")
    coef, cov = np.polyfit(x, y, 2, cov=True)
    res = y - np.polyval(coef, x)
    err = np.sqrt(np.clip(np.diag(cov), 0, None))
    return dict(a=float(coef[0]), b=float(coef[1]), c=float(coef[2]), a_err=float(err[0]),
                b_err=float(err[1]), c_err=float(err[2]), cov=cov.tolist(), n=int(len(x)),
                rms=float(np.sqrt(np.mean(res ** 2))))


def _value_err(fit, eps):
    g = np.array([eps * eps, eps, 1.0])
    return float(g @ [fit["a"], fit["b"], fit["c"]]), float(math.sqrt(max(g @ np.array(fit["cov"]) @ g, 0)))


def branch_fits(strain, energy, eps_event, skip_after=1, after_points=10) -> dict | None:
    """Fits of the branch before (eps < eps_event) and after (eps > eps_event, leaving out the first
    ``skip_after`` points while the lattice heals, and ending before the next energy drop or after
    ``after_points`` points: later rearrangements, such as the square belt healing, belong to other
    branches) and derived numbers: rigidity_ratio = a_after / a_before, its error, and the energy
    gap at eps_event (E_before - E_after, both fits evaluated there). None when a branch has < 4
    points."""
    x = np.asarray(strain, float)
    y = np.asarray(energy, float)
    bi = x < eps_event
    ai = np.flatnonzero(x > eps_event)[skip_after:]
    for n_ok in range(1, len(ai)):
        if y[ai[n_ok]] < y[ai[n_ok - 1]]:  # a later drop ends this branch
            ai = ai[:n_ok]
            break
    ai = ai[:after_points]
    if bi.sum() < 4 or len(ai) < 4:
        return None
    fb = quadratic_fit(x[bi], y[bi])
    fa = quadratic_fit(x[ai], y[ai])
    ratio = fa["a"] / fb["a"]
    ratio_err = abs(ratio) * math.hypot(fa["a_err"] / fa["a"], fb["a_err"] / fb["a"])
    eb, eb_err = _value_err(fb, eps_event)
    ea, ea_err = _value_err(fa, eps_event)
    return dict(before=fb, after=fa, rigidity_ratio=ratio, rigidity_ratio_err=ratio_err,
                gap=eb - ea, gap_err=math.hypot(eb_err, ea_err), eps_event=float(eps_event))
