"""The rigidity on either side of the row drop, read from the piston force.

The paper fits quadratics to U(eps) before and after the vanishing and compares their quadratic
coefficients. Hertz contacts make U ~ eps^(5/2) under homogeneous compression (U(0) = U'(0) = 0),
so a quadratic's coefficients are not the branch's stiffness and move with the fit window. The
stiffness of the box at a strain is k = dP/deps (P the piston force; d^2U/deps^2 = H0 dP/deps).
Each reading below fits P over w points of one branch (w = WINDOWS); the value is the median over
the windows and its error half their range (the fits' own standard errors are far smaller):

- ``after``: the (n-1)-row branch at the jump's strain eps_j (the first point with fewer rows),
  a quadratic in eps - eps_j over its first w points (they stop before the next jump or drop);
- ``before_naive``: the n-row branch's last w points, a quadratic extrapolated to eps_j. The
  branch ends at a fold eps_f, where x(eps) ~ x_f - v c sqrt(eps_f - eps) and so
  dP/deps ~ (eps_f - eps)^(-1/2): this reading has no limit, and its spread over the windows
  shows it;
- ``before_regular``: the same points fitted by P_f + a (eps - eps_f) + c sqrt(eps_f - eps) +
  d (eps - eps_f)^2 with eps_f the branch's fold located by continuation: a, the stiffness
  without the fold's singular softening;
- ``equal_strain``: both branches at the Maxwell strain of the loop (validation.layering.hysteresis),
  where both are minima away from their folds: quadratics over the w points nearest eps_M on the
  loading (n rows) and the unloading ((n-1) rows) path, each within one branch (no jump between
  the points; none where that branch has fewer than 4).

Where jumps come before the drop (the perfect lattice's cascade), "the n-row branch" is the last
branch with at least min(WINDOWS) points, and its fold is that branch's own.
Units: P in E R^(alpha - 1/2), k in the same per unit strain.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.scene import named_scene
from sim.version import code_version

from .hysteresis import hysteresis_loop, loading_path
from .jumps import continued_fold
from ..record import Record, write_json

WINDOWS = (5, 6, 7, 8, 9, 10)


@dataclass(frozen=True)
class Slope(Record):
    """A stiffness: the median over the fit windows, its error (half their range) and the value of
    each window (w -> k)."""

    KEYED = {"by_window": int}

    value: float
    error: float
    by_window: dict


def _slope(values) -> Slope:
    v = np.array(list(values.values()))
    return Slope(float(np.median(v)), float(0.5 * (v.max() - v.min())), dict(values))


def end_slope(strain, force, eps0, windows=WINDOWS, side="before") -> Slope:
    """dP/deps at eps0 from a quadratic in eps - eps0 over the last (``side`` "before") or the first
    ("after") w points of a branch sampled at (strain, force), for each w of ``windows`` it has."""
    x = np.asarray(strain, float)
    y = np.asarray(force, float)
    out = {}
    for w in windows:
        if 4 <= w <= len(x):
            sel = slice(len(x) - w, len(x)) if side == "before" else slice(0, w)
            out[int(w)] = float(np.polynomial.polynomial.polyfit(x[sel] - eps0, y[sel], 2)[1])
    if not out:
        raise ValueError(f"strain: a slope needs at least 4 points on the {side} side, got {len(x)}")
    return _slope(out)


def regular_slope(strain, force, eps_fold, windows=WINDOWS) -> Slope:
    """a of P = P_f + a (eps - eps_f) + c sqrt(eps_f - eps) + d (eps - eps_f)^2 over the last w
    points before the fold eps_f (module docstring)."""
    x = np.asarray(strain, float)
    y = np.asarray(force, float)
    if np.any(x > eps_fold):
        raise ValueError(f"strain: every point must lie below the fold {eps_fold!r}")
    out = {}
    for w in windows:
        if 5 <= w <= len(x):
            xs, ys = x[-w:] - eps_fold, y[-w:]
            A = np.column_stack([np.ones(w), xs, np.sqrt(-xs), xs ** 2])
            out[int(w)] = float(np.linalg.lstsq(A, ys, rcond=None)[0][1])
    if not out:
        raise ValueError(f"strain: the regular slope needs at least 5 points, got {len(x)}")
    return _slope(out)


def centred_slope(strain, force, eps0, windows=WINDOWS) -> Slope:
    """dP/deps at eps0 from a quadratic over the w points nearest eps0."""
    x = np.asarray(strain, float)
    y = np.asarray(force, float)
    out = {}
    for w in windows:
        if 4 <= w <= len(x):
            i = np.argsort(np.abs(x - eps0), kind="stable")[:w]
            out[int(w)] = float(np.polynomial.polynomial.polyfit(x[i] - eps0, y[i], 2)[1])
    if not out:
        raise ValueError(f"strain: a slope needs at least 4 points, got {len(x)}")
    return _slope(out)


def smooth_run(points, eps0):
    """(start, stop) of the run of path points without a jump inside it that holds the point
    nearest eps0: one branch (a point's ``jumped`` says it lies on another branch than the one
    before it)."""
    i = int(np.argmin([abs(q.strain - eps0) for q in points]))
    a = i
    while a > 0 and not points[a].jumped:
        a -= 1
    b = i + 1
    while b < len(points) and not points[b].jumped:
        b += 1
    return a, b


@dataclass(frozen=True)
class Rigidity(Record):
    """The stiffness readings of one scene (module docstring): the jump's strain, the fold of the
    n-row branch fitted (its strain), the readings, the ratios after / before_regular and
    (n-1) / n at the Maxwell strain with their errors, and the (n-1)-row branch's points after
    the jump."""

    NESTED = {k: Slope for k in ("after", "before_naive", "before_regular", "equal_n", "equal_n1")}

    name: str
    m: int
    n: int
    eps_jump: float
    eps_fold: float | None
    after: Slope
    before_naive: Slope
    before_regular: Slope | None
    maxwell: float | None
    equal_n: Slope | None
    equal_n1: Slope | None
    ratio_regular: float | None
    ratio_regular_error: float | None
    ratio_equal: float | None
    ratio_equal_error: float | None
    n_after: int


def _ratio(a: Slope | None, b: Slope | None):
    if a is None or b is None:
        return None, None
    r = a.value / b.value
    return float(r), float(abs(r) * math.hypot(a.error / a.value, b.error / b.value))


def rigidity(scene, after=14, windows=WINDOWS) -> Rigidity:
    """The :class:`Rigidity` of ``scene``: its protocol run ``after`` pushes past the row drop and
    its hysteresis loop (validation.layering.hysteresis) for the equal-strain reading."""
    sc, load, pos = loading_path(scene, after=after)
    s, u, p, r = load.arrays()
    drop = int(np.argmax(r < r[0]))
    if not r[drop] < r[0]:
        raise ValueError(f"scene {sc.name!r}: the rows never drop; no jump to compare across")
    jumped = [q.jumped for q in load.points]
    end = drop  # the last branch before the drop with enough points (module docstring)
    while True:
        first = end - 1
        while first > 0 and not jumped[first]:
            first -= 1
        if end - first >= min(windows) or first == 0:
            break
        end = first
    a_end = drop + 1
    while a_end < len(s) and not jumped[a_end] and u[a_end] >= u[a_end - 1]:
        a_end += 1
    eps_j = float(s[drop])
    after_ = end_slope(s[drop:a_end], p[drop:a_end], eps_j, windows, "after")
    naive = end_slope(s[first:end], p[first:end], eps_j, windows, "before")
    fold, _ = continued_fold(sc, pos[end - 1], float(s[end - 1]), +1, float(s[end - 1]) + 0.004)
    regular = None if fold is None else regular_slope(s[first:end], p[first:end], fold.strain,
                                                      windows)
    loop = hysteresis_loop(scene)
    eq_n = eq_n1 = None
    if loop.maxwell is not None:
        sl, _, pl, _ = loop.loading.arrays()
        a, b = smooth_run(loop.loading.points, loop.maxwell)
        if b - a >= 4:
            eq_n = centred_slope(sl[a:b], pl[a:b], loop.maxwell, windows)
        su, _, pu, _ = loop.unloading.arrays()
        a, b = smooth_run(loop.unloading.points, loop.maxwell)
        if b - a >= 4:
            eq_n1 = centred_slope(su[a:b], pu[a:b], loop.maxwell, windows)
    rr, rr_err = _ratio(after_, regular)
    re, re_err = _ratio(eq_n1, eq_n)
    return Rigidity(sc.name, sc.m, sc.n, eps_j, None if fold is None else fold.strain, after_,
                    naive, regular, loop.maxwell, eq_n, eq_n1, rr, rr_err, re, re_err,
                    int(a_end - drop))


STUDY = (("one-point", 20), ("perfect", 20), ("one-point", 40), ("perfect", 40))
RESULT_FILE = "rigidity.json"


@dataclass(frozen=True)
class RigidityStudy(Record):
    """``rigidity.json``: the readings of the study, the fit windows and the code version."""

    NESTED = {"results": ("tuple", Rigidity)}
    TUPLES = ("windows",)

    code_version: str
    windows: tuple
    results: tuple


def write_rigidity(folder, study=STUDY) -> tuple:
    """``folder/rigidity.json``: the :class:`Rigidity` of each (base, m) (n = m - 1, seed 0)."""
    out = tuple(rigidity(named_scene(b, m=m)) for b, m in study)
    write_json(Path(folder) / RESULT_FILE, RigidityStudy(code_version(), tuple(WINDOWS), out))
    return out
