"""The square-root law at a fold, fitted only where the branch is smooth.

Near a smooth fold lambda_min ~ sqrt(eps_c - eps). The branch is sampled on both sides of the
located fold (x_f, eps_c) along its null vector v: the pseudo-arclength corrector with tangent
(v, 0) from x_f + s v (regular at the fold, where Newton at fixed strain is not), s from
``SCALING_ARCLENGTHS`` (those whose eps_c - eps is resolved); on the stable side (Hessian positive definite) log lambda_min is fitted
against log(eps_c - eps) by least squares.

The law is the leading term of the fold's normal form, which needs the energy smooth on the
sampled scale. A Hertz contact is not: its stiffness V'' ~ delta^(1/2) (alpha = 5/2) changes by
half the relative change of its overlap delta, and vanishes where it opens. A sample is smooth
when no contact has opened or closed since the fold and no contact's overlap has changed by more
than ``SMOOTH_RTOL`` of its value at the fold; the fit uses the smooth samples nearest the fold up
to the first that is not (``FoldScaling.smooth`` False when any was left out, ``dropped`` their
number, ``switch_distance`` the nearest left out's eps_c - eps, ``nearest_overlap`` the smallest
overlap of a contact at the fold). Fewer than MIN_POINTS smooth samples: no slope (None), the
branch is not smooth on any sampled scale. The fit over every stable sample (``slope_all``) is kept
beside it: blind to the contacts, it is what the anomalous slopes were (one-point m = 32 over the
former window of 7 arclengths 1e-3..1e-6: 0.29; near the fold the local slope is 1/2 and drifts
down once the nearly tangent contact's overlap has changed by a fair part of itself).
"""
from __future__ import annotations

import math

import numpy as np

from sim.continuation import corrector

from .contacts import gaps, switched
from .records import FoldScaling

#: arclengths (weighted norm, sim.continuation) from a fold at which its stable side is sampled
SCALING_ARCLENGTHS = tuple(float(s) for s in np.geomspace(1e-3, 1e-9, 19))
#: the largest relative change of a contact's overlap in a smooth sample
SMOOTH_RTOL = 0.1
#: samples nearer the fold than RESOLUTION |eps_c| (+ 100 x the fold's error) are left out: their
#: distance eps_c - eps is not resolved in double precision
RESOLUTION = 1e-12
#: the fewest samples a slope is fitted to
MIN_POINTS = 4


def overlap_change(here: dict, there: dict) -> float:
    """The largest relative change |delta' - delta| / |delta| of the overlap of a contact at
    ``here`` ({contact: gap}, validation.branches.contacts.gaps), inf when one opened."""
    worst = 0.0
    for k, g in here.items():
        if g < 0.0:
            worst = max(worst, abs(there.get(k, math.inf) - g) / abs(g))
    return worst


def samples(packing, system, fold, sign, arclengths=SCALING_ARCLENGTHS, tol=1e-11):
    """[(eps_c - eps, lambda_min, smooth)] on one side of ``fold``, nearest the fold first,
    stable points only (module docstring)."""
    t_x = fold.null_vector / (math.sqrt(system.weight) * np.linalg.norm(fold.null_vector))
    here = gaps(packing, fold.x, fold.p)
    d_min = RESOLUTION * abs(fold.p) + 100.0 * fold.error
    out, v = [], None
    for s in sorted(arclengths):
        x, p, _, ok = corrector(system, fold.x + sign * s * t_x, fold.p, sign * t_x, 0.0,
                                tol=tol, max_iter=20)
        if not ok or not fold.p - p > d_min or packing.factor(x, p).n_negative != 0:
            continue
        lam, v = packing.lowest_eigenvalue(x, p, v0=v)
        if lam > 0:
            there = gaps(packing, x, p)
            opening, closing = switched(here, there)
            smooth = not (opening or closing) and overlap_change(here, there) <= SMOOTH_RTOL
            out.append((float(fold.p - p), float(lam), smooth))
    return out


def _fit(pts):
    """(slope, standard error) of log lambda against log(eps_c - eps) over the samples ``pts``,
    (None, None) below MIN_POINTS."""
    if len(pts) < MIN_POINTS:
        return None, None
    (slope, _), cov = np.polyfit(np.log([q[0] for q in pts]), np.log([q[1] for q in pts]), 1,
                                 cov=True)
    return float(slope), float(math.sqrt(cov[0, 0]))


def fold_scaling(packing, system, fold, arclengths=SCALING_ARCLENGTHS, tol=1e-11):
    """The :class:`FoldScaling` of the located fold ``fold`` (a sim Special of the full problem
    ``system``), fitted on its stable side where the branch is smooth (module docstring) and over
    every stable sample, or None when neither side has a stable sample."""
    best = []
    for sign in (1.0, -1.0):
        pts = samples(packing, system, fold, sign, arclengths, tol)
        if len(pts) > len(best):
            best = pts
    if not best:
        return None
    cut = next((k for k, (_, _, ok) in enumerate(best) if not ok), len(best))
    kept = best[:cut]
    slope, err = _fit(kept)
    slope_all, err_all = _fit(best)
    overlaps = [-g for g in gaps(packing, fold.x, fold.p).values() if g < 0.0]
    return FoldScaling(slope, err, len(kept), tuple(float(q[0]) for q in kept[::-1]),
                       tuple(float(q[1]) for q in kept[::-1]), cut == len(best), len(best) - cut,
                       None if cut == len(best) else best[cut][0],
                       min(overlaps) if overlaps else None, slope_all, err_all, len(best))
