"""The size law of the critical strains: eps (the vanishing of the vacancy, its split, the perfect
lattice's first instability) against the box size m, from a scan's table (validation.scans.table).

Per size the seeds give a mean and its standard error (floored at half the events' bisection
bracket: the seeds cannot make a value more precise than it was located). Three laws are fitted
to the means, weighted by those errors, each with a limit eps_inf for m -> infinity:

- ``inverse_m``:  eps = a + b / m                 (eps_inf = a)
- ``rows``:       eps = a + b eps_rows(m)         (eps_inf = a; eps_rows = sqrt(3) R / H0, the
                  strain at which one row fewer fits, validation.layering.geometry; -> 0 as m grows)
- ``power``:      eps = a + c m^-p                (eps_inf = a; p free)
- ``power0``:     eps = c m^-p                    (eps_inf = 0 by the form: the strain tends to
                  zero, as eps_rows does, at its own rate p)
- ``layering``:   eps = eps_rows(m) (k + d m^-q)  (eps_inf = 0 by the form: the strain tends to
                  zero as the row-squeezing strain does, eps / eps_rows -> k; the law of a
                  critical strain set by the layering geometry, with a finite-size correction)

and the law is chosen by its residuals: the smallest weighted residual per degree of freedom,
sqrt(chi^2 / (k - q)) for k sizes and q parameters, among the laws whose limit is a strain
(eps_inf >= 0 within two errors; a law that extrapolates to a negative strain is reported, not
chosen). Parameter errors are the fit's covariance,
scaled up by chi^2 / (k - q) where that exceeds 1 (a law that misses the points by more than their
errors gets errors as large as its misses), never scaled down.

The crossover: the perfect lattice's first instability and the vacancy's vanishing are two curves
in m; ``crossover`` is where the chosen laws of the two are equal (m*, by root finding on the
fitted curves), with the measured sizes at which the sign of their difference changes beside it,
and the smallest size from which the two measured means agree within their combined error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, curve_fit

from ..layering.geometry import row_geometry
from ..record import Record
from .table import read_tables

FORMS = ("inverse_m", "rows", "power", "power0", "layering")


def eps_rows(m, R=1.0):
    """sqrt(3) R / H0 of the size series (n = m - 1 rows), from validation.layering.geometry."""
    return row_geometry(R, m - 1)[1]


@dataclass(frozen=True)
class SizePoint(Record):
    """One size: the seeds' values (strain, fractions), their mean, its error (see module) and the
    spread max - min."""

    TUPLES = ("seeds", "values")

    m: int
    seeds: tuple
    values: tuple
    mean: float
    error: float
    spread: float


def size_points(rows, key, base) -> tuple:
    """The :class:`SizePoint` per m of the scan rows (validation.scans.table.PointResult) of scene
    ``base`` for event ``key``; rows where the event is not seen are left out."""
    by_m = {}
    for r in rows:
        p = r.params
        ev = r.event(key)
        if p.get("base", r.name) != base or ev is None:
            continue
        by_m.setdefault(int(p["m"]), []).append((int(p.get("seed", 0)), ev))
    out = []
    for m in sorted(by_m):
        evs = sorted(by_m[m], key=lambda se: se[0])
        v = np.array([e.value for _, e in evs])
        half = max(0.5 * (e.bracket[1] - e.bracket[0]) for _, e in evs)
        sem = float(np.std(v, ddof=1) / math.sqrt(len(v))) if len(v) > 1 else 0.0
        out.append(SizePoint(m, tuple(s for s, _ in evs), tuple(float(x) for x in v),
                             float(v.mean()), max(sem, half), float(v.max() - v.min())))
    return tuple(out)


@dataclass(frozen=True)
class LawFit(Record):
    """A fitted law: its form, parameters and their errors (names as in the module docstring),
    eps_inf and its error, the residuals (data - law, per size) and the weighted residual per
    degree of freedom ``score`` (None when there are no degrees of freedom)."""

    TUPLES = ("m", "residuals")

    form: str
    m: tuple
    params: dict
    errors: dict
    eps_inf: float
    eps_inf_error: float
    residuals: tuple
    rms_residual: float
    score: float | None

    def __call__(self, m):
        return law_value(self.form, self.params, m)


def law_value(form, params, m):
    m = np.asarray(m, dtype=float)
    if form == "inverse_m":
        return params["a"] + params["b"] / m
    if form == "rows":
        return params["a"] + params["b"] * np.vectorize(eps_rows)(m)
    if form == "power":
        return params["a"] + params["c"] * m ** -params["p"]
    if form == "power0":
        return params["c"] * m ** -params["p"]
    if form == "layering":
        return np.vectorize(eps_rows)(m) * (params["k"] + params["d"] * m ** -params["q"])
    raise ValueError(f"form must be one of {FORMS}, got {form!r}")


def fit_law(m, y, err, form) -> LawFit:
    """Fit ``form`` to the means ``y`` (errors ``err``) at sizes ``m`` (module docstring)."""
    m = np.asarray(m, dtype=float)
    y = np.asarray(y, dtype=float)
    err = np.asarray(err, dtype=float)
    if not len(m) == len(y) == len(err):
        raise ValueError("m, y and err must have one value per size")
    sig = np.where(err > 0, err, max(float(np.max(err)), 1e-12 * float(np.max(np.abs(y)))))
    if form == "power":
        names = ("a", "c", "p")
        # start: the 1/m law, p = 1
        a0, b0 = np.polyfit(1.0 / m, y, 1, w=1.0 / sig)[::-1]
        p0 = (a0, b0, 1.0)
        f = lambda x, a, c, p: a + c * x ** -p  # noqa: E731
    elif form == "power0":
        names = ("c", "p")
        p_, lc = np.polyfit(np.log(m), np.log(np.abs(y)), 1)  # start: the log-log line
        p0 = (math.exp(lc), -p_)
        f = lambda x, c, p: c * x ** -p  # noqa: E731
    elif form == "layering":
        names = ("k", "d", "q")
        er = np.vectorize(eps_rows)(m)
        table = dict(zip(m.tolist(), er.tolist()))
        r = y / er  # start: the ratio's last value, its change over the sizes as 1/m
        p0 = (float(r[-1]), float((r[0] - r[-1]) * m[0]), 1.0)
        f = lambda x, k, d, q: (np.array([table[v] for v in np.atleast_1d(x)])  # noqa: E731
                                * (k + d * x ** -q))
    else:
        names = ("a", "b")
        g = (1.0 / m) if form == "inverse_m" else np.vectorize(eps_rows)(m)
        if form not in FORMS:
            raise ValueError(f"form must be one of {FORMS}, got {form!r}")
        table = dict(zip(m.tolist(), g.tolist()))
        f = lambda x, a, b: a + b * np.array([table[v] for v in np.atleast_1d(x)])  # noqa: E731
        p0 = (float(y.mean()), 0.0)
    k, q = len(m), len(names)
    if k < q:
        raise ValueError(f"the {form} law needs at least {q} sizes, got {k}")
    popt, pcov = curve_fit(f, m, y, p0=p0, sigma=sig, absolute_sigma=True, maxfev=20000)
    params = dict(zip(names, (float(v) for v in popt)))
    res = y - law_value(form, params, m)
    chi2 = float(np.sum((res / sig) ** 2))
    dof = k - q
    scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    perr = np.sqrt(np.clip(np.diag(pcov), 0, None) * scale)
    errors = dict(zip(names, (float(v) for v in perr)))
    a, a_err = (params["a"], errors["a"]) if "a" in params else (0.0, 0.0)
    return LawFit(form, tuple(int(v) for v in m), params, errors, a, a_err,
                  tuple(float(v) for v in res), float(np.sqrt(np.mean(res ** 2))),
                  math.sqrt(chi2 / dof) if dof > 0 else None)


@dataclass(frozen=True)
class EventLaw(Record):
    """The size law of one event of one scene: its points, every form's fit and the chosen one."""

    NESTED = {"points": ("tuple", SizePoint), "fits": ("tuple", LawFit)}
    TUPLES = ("local_p", "window")

    base: str
    key: str
    points: tuple
    fits: tuple
    chosen: str | None
    m_min: int = 0
    local_p: tuple = ()
    window: tuple = ()

    def fit(self, form=None) -> LawFit | None:
        form = form or self.chosen
        return next((f for f in self.fits if f.form == form), None)


def event_law(rows, key, base, forms=FORMS, m_min=0) -> EventLaw:
    """The fits of ``forms`` to ``size_points(rows, key, base)`` at m >= ``m_min`` (every point
    is kept in ``points``); chosen: the smallest score among the physical limits."""
    pts = size_points(rows, key, base)
    use = [p for p in pts if p.m >= m_min]
    m = [p.m for p in use]
    fits = []
    for form in forms:
        try:
            fits.append(fit_law(m, [p.mean for p in use], [p.error for p in use], form))
        except (ValueError, RuntimeError):  # too few sizes, or no convergence: that form is absent
            continue
    scored = [f for f in fits if f.score is not None]
    physical = [f for f in scored if f.eps_inf + 2 * f.eps_inf_error >= 0] or scored
    chosen = min(physical, key=lambda f: f.score).form if physical else None
    return EventLaw(base, key, pts, tuple(fits), chosen, m_min, local_exponents(pts),
                    fit_window(pts, chosen, m_min) if chosen else ())


def limit_of(fit: LawFit):
    """The fit's prediction for m -> infinity: (name, value, error): eps_inf, or for the
    layering law the limit k of eps / eps_rows."""
    if fit.form == "layering":
        return "k", fit.params["k"], fit.errors["k"]
    return "eps_inf", fit.eps_inf, fit.eps_inf_error


def fit_window(points, form, m_min) -> tuple:
    """The systematic error of the fit window: ``form`` refitted from each measured size at or
    above ``m_min`` on while one degree of freedom is left: ((m_min', value, error), ...) of
    :func:`limit_of`."""
    out = []
    q = 3 if form in ("power", "layering") else 2
    for m0 in [p.m for p in points if p.m >= m_min]:
        use = [p for p in points if p.m >= m0]
        if len(use) < q + 1:
            break
        try:
            f = fit_law([p.m for p in use], [p.mean for p in use], [p.error for p in use], form)
        except (ValueError, RuntimeError):
            continue
        out.append((m0, *limit_of(f)[1:]))
    return tuple(out)


def local_exponents(points) -> tuple:
    """The local exponent p = -d ln eps / d ln m between consecutive sizes, at their geometric
    mean: ((sqrt(m1 m2), p), ...). A pure power law keeps it constant; a finite limit drives it
    to 0 (a + b/m: p = (b/m) / (a + b/m), falling from near 1 toward 0 as m grows)."""
    return tuple((math.sqrt(a.m * b.m), -math.log(b.mean / a.mean) / math.log(b.m / a.m))
                 for a, b in zip(points, points[1:]))


@dataclass(frozen=True)
class Crossover(Record):
    """Where the vacancy's and the perfect lattice's events meet. ``m_star``: the fitted laws are
    equal there (None if they do not cross within ``search``); ``sign_change``: consecutive
    measured sizes between which (vacancy - perfect) changes sign; ``agree_from``: the smallest
    measured size from which on every measured difference is within its combined error
    (None: none such); ``gaps``: per common size, (m, vacancy - perfect, combined error);
    ``ratios``: per common size, (m, vacancy / perfect)."""

    TUPLES = ("sign_change", "gaps", "search", "ratios")

    m_star: float | None
    sign_change: tuple
    agree_from: int | None
    gaps: tuple
    search: tuple
    ratios: tuple = ()


def crossover(vac: EventLaw, perf: EventLaw, search=(4.0, 1e6)) -> Crossover:
    """The :class:`Crossover` of two event laws (module docstring)."""
    pv = {p.m: p for p in vac.points}
    pp = {p.m: p for p in perf.points}
    common = sorted(set(pv) & set(pp))
    gaps = tuple((m, pv[m].mean - pp[m].mean, math.hypot(pv[m].error, pp[m].error)) for m in common)
    signs = tuple((a[0], b[0]) for a, b in zip(gaps, gaps[1:]) if a[1] * b[1] < 0)
    agree = None
    for i in range(len(gaps)):
        if all(abs(g) <= e for _, g, e in gaps[i:]):
            agree = gaps[i][0]
            break
    m_star = None
    fv, fp = vac.fit(), perf.fit()
    if fv is not None and fp is not None:
        d = lambda x: float(fv(x) - fp(x))  # noqa: E731
        grid = np.geomspace(search[0], search[1], 400)
        vals = [d(x) for x in grid]
        for (x0, v0), (x1, v1) in zip(zip(grid, vals), zip(grid[1:], vals[1:])):
            if v0 == 0 or v0 * v1 < 0:
                m_star = float(brentq(d, x0, x1)) if v0 != 0 else float(x0)
                break
    ratios = tuple((m, pv[m].mean / pp[m].mean) for m in common)
    return Crossover(m_star, signs, agree, gaps, tuple(search), ratios)


@dataclass(frozen=True)
class SizeLaw(Record):
    """The size study: the vacancy's vanishing and split, the perfect lattice's first instability
    (its rows drop), each an :class:`EventLaw`, and their :class:`Crossover`."""

    NESTED = {"vanish": EventLaw, "split": EventLaw, "perfect": EventLaw, "crossover": Crossover}

    vanish: EventLaw
    split: EventLaw
    perfect: EventLaw
    crossover: Crossover


def size_law(rows, vacancy="one-point", perfect="perfect", m_min=0) -> SizeLaw:
    """The :class:`SizeLaw` of a scan's rows (validation.scans.table.PointResult), the laws
    fitted at m >= ``m_min``."""
    van = event_law(rows, "eps_vanish", vacancy, m_min=m_min)
    spl = event_law(rows, "eps_split", vacancy, m_min=m_min)
    per = event_law(rows, "eps_vanish", perfect, m_min=m_min)
    return SizeLaw(van, spl, per, crossover(van, per))


# -- the scan tables ------------------------------------------------------------------------------
#: The committed size scans (validation.scans.table tables, NAME.json in scans/results).
SIZE_TABLES = ("sizes", "sizes-large", "sizes-317")
#: The laws are fitted at m >= SIZE_LAW_M_MIN (every size is kept in the points and the table).
SIZE_LAW_M_MIN = 28


def size_rows(folder, names=SIZE_TABLES) -> list:
    """The rows (validation.scans.table.PointResult) of the size scans' tables ``folder/NAME.json`` that
    exist (none: [])."""
    return read_tables(folder, names)


def size_law_of(folder, m_min=SIZE_LAW_M_MIN) -> SizeLaw | None:
    """The :class:`SizeLaw` of the size scans' tables in ``folder`` (the committed ones are in
    scans/results; ``make sizes``), or None when their tables are not there."""
    rows = size_rows(folder)
    return size_law(rows, m_min=m_min) if rows else None


