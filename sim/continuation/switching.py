"""Branch switching at a symmetry-breaking pitchfork: the first point of each tine.

At a pitchfork of the block chi (a :class:`.bifurcation.Bifurcation` on a branch fixed by K) the
tines are fixed by the kernel K' of chi; in K' 's fixed space the null vector v is a regular
direction and the tines leave the parent x* as x* + a v, p* - (c3 / c1) a^2 + O(a^3) (the normal
form). The predictor is that point for amplitude +-a (BifurcationKit's ``continuation(br, ind)``
predicts the same way from the normal form), the corrector the pseudo-arclength Newton on the
restricted problem of K' with the hyperplane v . (x - x_pred) = 0 (tangent (v, 0)): it cannot
return to the parent branch, whose states have no v component. The amplitude is
min(ds / sqrt(w), a_max, sqrt(ds |c1 / c3|)) (the weighted arclength ds, at most a shift of ds
in p by the normal form); the first point is taken where the corrector converges and lands where
the normal form says ((p - p*) / a^2 of the same sign as -c3 / c1 and within a factor 3 of it:
a larger amplitude can reach a far part of the tine), the amplitude divided by SHRINK until it
does (the smallest amplitude's point when it never does). The tine is the branch of that point,
oriented away from x* (its tangent along +-v).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import Point, corrector, make_point
from .bifurcation import Bifurcation
from .symmetry import Symmetric


#: the amplitude's reduction between tries
SHRINK = 0.25


@dataclass(frozen=True, eq=False)
class TineStart:
    """The first point ``point`` of a tine (sign +-1 of its amplitude along v) in the restricted
    problem ``system`` of the tine's symmetry ``sym``; ``amplitude`` a = v . (x - x*) there and
    ``ratio`` (p - p*) / a^2 measured (the normal form predicts -c3 / c1)."""

    sign: int
    sym: Symmetric
    system: object
    point: Point
    amplitude: float
    ratio: float


def predicted_ratio(bif: Bifurcation) -> float:
    """-c3 / c1: the normal form's (p - p*) / a^2 on the tines (nan when unknown)."""
    if bif.slope is None or bif.cubic is None or bif.slope == 0.0:
        return math.nan
    return -bif.cubic / bif.slope


def tine_start(parent: Symmetric, bif: Bifurcation, sign, *, ds, a_max=math.inf, tol=1e-10,
               monitors=None, spectra=None, max_halvings=6) -> TineStart:
    """The first point of the tine of sign ``sign`` (+1 or -1) from the pitchfork ``bif`` of a
    branch in ``parent`` (module docstring). ``spectra(sym)`` -> the stepper's spectra callable
    for the tine's symmetry (or None); ``monitors(sym)`` -> its monitors (or None). Raises RuntimeError when the corrector fails at every
    amplitude tried.
    Signature: the parent, the point and the sign, then the step control (ds, a_max, tol,
    max_halvings) and the branch's callables, as march takes them."""
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    sym = Symmetric(parent.full, bif.kept, parent.floor)
    system = sym.system()
    p0, x0, v = bif.p, bif.x, bif.null_vector
    vz = sym.S.T @ v
    w = system.weight
    t_x = vz / (math.sqrt(w) * np.linalg.norm(vz))
    ratio = predicted_ratio(bif)
    a = min(ds / math.sqrt(w), a_max)
    if math.isfinite(ratio) and ratio != 0.0:
        a = min(a, math.sqrt(ds / abs(ratio)))
    z0 = sym.to_z(x0, p0)
    found = None
    for _ in range(max_halvings + 1):
        p_pred = p0 + (ratio * a * a if math.isfinite(ratio) else 0.0)
        z_pred = z0 + sign * a * vz
        z, p, hist, ok = corrector(system, z_pred, p_pred, t_x, 0.0, tol=tol, max_iter=20)
        if ok:
            pt = make_point(system, z, p, hist, (sign * t_x, 0.0),
                            None if monitors is None else monitors(sym),
                            None if spectra is None else spectra(sym))
            amp = float(v @ (sym.to_x(z, p) - x0))
            found = TineStart(sign, sym, system, pt, amp, (p - p0) / (amp * amp))
            if not math.isfinite(ratio) or _near(found.ratio, ratio):
                return found
        a *= SHRINK
    if found is None:
        raise RuntimeError(f"tine_start: no tine point found from the pitchfork at p = {p0!r}")
    return found  # the smallest amplitude's point: the normal form did not hold at any


def _near(measured, predicted, factor=3.0):
    """The same sign and within ``factor`` of each other."""
    return measured * predicted > 0 and 1.0 / factor <= measured / predicted <= factor
