"""What sets the critical strains: the box height H0 and the width W taken apart.

The size series n = m - 1 changes H0 = 2 R + (n - 1) sqrt(3) R and W = 2 R m together (at a
nearly fixed aspect W / H0 ~ 2 / sqrt(3)), so a law in m cannot say which length sets an event.
The scans of this module's tables vary them apart (scans/heights.toml: m fixed, n varied;
scans/widths.toml: n fixed, m varied; scans/aspect.toml: the map m x n). From their rows this
module fits, for each event (the vanishing, the split, the symmetry breaking) of each scene (the
centred one-point vacancy, the perfect lattice):

- ``power``: ln eps = ln c - p_H ln(H0 / R) - p_W ln(W / R) by least squares over a set of boxes
  (all, the wide ones W / H0 >= WIDE, the tall ones W / H0 <= TALL): the exponents against H0 and
  W separately, with their standard errors (the covariance scaled by the residual variance:
  the scatter of the points about the law, from the lattice's discreteness, is far larger than
  the bisection brackets);
- ``cut``: eps = c x^-p along one cut (fixed m, x = H0; fixed n, x = W), the same way;
- ``two_length``: eps = ((a sqrt(3) R / H0)^s + (c R / W)^s)^(1/s), least squares in ln eps:
  the event set by the height (the row-squeezing strain eps_rows = sqrt(3) R / H0 times a) in
  wide boxes and by the width (c R / W) in tall ones, s the sharpness of the crossover; beside
  it the one-length laws a eps_rows and c R / W (their rms relative misfit).

Strains are fractions; lengths in R.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

from sim.lattice import SQRT3, box_width, stress_free_height

from ..record import Record, read_json, write_json

#: the scan tables read (scans/results/<name>.json); their points are shared through the store
TABLES = ("aspect", "heights", "widths")
#: the events of a row
BOX_EVENT_KEYS = ("eps_vanish", "eps_split", "eps_symmetry_break")
#: aspect ratios W / H0 of the wide and the tall boxes
WIDE = 1.5
TALL = 0.6


@dataclass(frozen=True)
class BoxPoint(Record):
    """One box: the scene (``base``), its m and n, H0 and W (R) and the event's strain (the mean
    over the seeds of that box)."""

    base: str
    m: int
    n: int
    H0: float
    W: float
    eps: float

    @property
    def aspect(self) -> float:
        return self.W / self.H0

    @property
    def eps_rows(self) -> float:
        """The row-squeezing strain sqrt(3) R / H0 (R = 1)."""
        return SQRT3 / self.H0


def box_points(rows, key, base) -> tuple:
    """The :class:`BoxPoint` per (m, n) of scan rows (``validation.scans.table.PointResult`` or their
    JSON) of scene ``base`` for event ``key``, seeds averaged; rows without the event left out."""
    by = {}
    for r in rows:
        d = r if isinstance(r, dict) else r.to_json()
        p = d["params"]
        if p.get("base", d["name"]) != base or d.get(key) is None:
            continue
        m = int(p["m"])
        n = int(p.get("n", m - 1))
        by.setdefault((m, n), []).append(float(d[key]["value"]))
    return tuple(BoxPoint(base, m, n, stress_free_height(n), box_width(m), float(np.mean(v)))
                 for (m, n), v in sorted(by.items()))


def table_rows(folder, names=TABLES) -> list:
    """The rows (JSON) of the scan tables ``names`` in ``folder`` that are there."""
    out = []
    for name in names:
        data = read_json(Path(folder) / f"{name}.json")
        if data is not None:
            out.extend(data["rows"])
    return out


# -- fits ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PowerFit(Record):
    """ln eps = ln c - sum_i p_i ln x_i: ``variables`` (names of the x_i), exponents ``p`` and their
    standard errors, c, the number of boxes and the rms of the residuals in ln eps (a relative
    misfit)."""

    TUPLES = ("variables", "p", "p_err")

    variables: tuple
    p: tuple
    p_err: tuple
    c: float
    n_points: int
    rms: float


def power_fit(x_columns, eps, variables) -> PowerFit:
    """Least squares of ln eps on -ln x_i (module docstring); needs more points than unknowns."""
    y = np.log(np.asarray(eps, float))
    X = np.column_stack([np.ones_like(y)] + [-np.log(np.asarray(x, float)) for x in x_columns])
    k = X.shape[1]
    if len(y) <= k:
        raise ValueError(f"eps: a power law in {len(variables)} variable(s) with errors needs more "
                         f"than {k} boxes, got {len(y)}")
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    res = y - X @ coef
    var = float(res @ res) / (len(y) - k)
    cov = np.linalg.inv(X.T @ X) * var
    err = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return PowerFit(tuple(variables), tuple(float(v) for v in coef[1:]),
                    tuple(float(v) for v in err[1:]), float(math.exp(coef[0])), int(len(y)),
                    float(np.sqrt(np.mean(res ** 2))))


@dataclass(frozen=True)
class TwoLengthFit(Record):
    """eps = ((a sqrt(3) R / H0)^s + (c R / W)^s)^(1/s) (module docstring): a, c, s with their
    standard errors, the rms misfit in ln eps, and the rms misfits of the one-length laws
    a' eps_rows and c' R / W (each with its own best prefactor, given)."""

    a: float
    a_err: float
    c: float
    c_err: float
    s: float
    s_err: float
    n_points: int
    rms: float
    height_only: float
    height_only_rms: float
    width_only: float
    width_only_rms: float

    def __call__(self, H0, W):
        return two_length_value(H0, W, self.a, self.c, self.s)


def two_length_value(H0, W, a, c, s):
    """((a sqrt(3) / H0)^s + (c / W)^s)^(1/s), lengths in R."""
    H0 = np.asarray(H0, float)
    W = np.asarray(W, float)
    return ((a * SQRT3 / H0) ** s + (c / W) ** s) ** (1.0 / s)


def two_length_fit(H0, W, eps) -> TwoLengthFit:
    """Fit the two-length law (module docstring) in ln eps; needs at least 4 boxes."""
    H0 = np.asarray(H0, float)
    W = np.asarray(W, float)
    y = np.log(np.asarray(eps, float))
    if len(y) < 4:
        raise ValueError(f"eps: the two-length law has 3 parameters; give at least 4 boxes, got {len(y)}")

    def law(X, a, c, s):
        return np.log(two_length_value(X[0], X[1], a, c, s))
    # start: each prefactor from the boxes where its length is the shorter one
    r_h = y - np.log(SQRT3 / H0)
    r_w = y - np.log(1.0 / W)
    a0 = math.exp(float(np.min(r_h)))
    c0 = math.exp(float(np.min(r_w)))
    popt, pcov = curve_fit(law, (H0, W), y, p0=(a0, c0, 2.0), bounds=([1e-3, 1e-3, 0.2],
                                                                      [1e3, 1e3, 50.0]))
    res = y - law((H0, W), *popt)
    err = np.sqrt(np.clip(np.diag(pcov), 0.0, None))
    return TwoLengthFit(float(popt[0]), float(err[0]), float(popt[1]), float(err[1]),
                        float(popt[2]), float(err[2]), int(len(y)), float(np.sqrt(np.mean(res ** 2))),
                        float(math.exp(np.mean(r_h))), float(np.std(r_h)),
                        float(math.exp(np.mean(r_w))), float(np.std(r_w)))


# -- the study -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class EventScale(Record):
    """One event of one scene: its boxes, the power laws over all / the wide / the tall boxes,
    the cuts at fixed m (against H0) and at fixed n (against W) with at least 4 boxes, the
    two-length law, and eps / eps_rows over the wide boxes (mean, std)."""

    NESTED = {"points": ("tuple", BoxPoint), "power_all": PowerFit, "power_wide": PowerFit,
              "power_tall": PowerFit, "cuts_height": ("dict", PowerFit),
              "cuts_width": ("dict", PowerFit), "two_length": TwoLengthFit}
    KEYED = {"cuts_height": int, "cuts_width": int}

    base: str
    key: str
    points: tuple
    power_all: PowerFit | None
    power_wide: PowerFit | None
    power_tall: PowerFit | None
    cuts_height: dict
    cuts_width: dict
    two_length: TwoLengthFit | None
    wide_ratio_mean: float | None
    wide_ratio_std: float | None


def _power(points):
    if len(points) <= 3:
        return None
    return power_fit([[p.H0 for p in points], [p.W for p in points]], [p.eps for p in points],
                     ("H0", "W"))


def event_scale(points, min_cut=4) -> EventScale:
    """The :class:`EventScale` of one event's boxes (all of one base and key)."""
    pts = tuple(points)
    if not pts:
        raise ValueError("points: no box holds this event")
    wide = [p for p in pts if p.aspect >= WIDE]
    tall = [p for p in pts if p.aspect <= TALL]
    cuts_h, cuts_w = {}, {}
    for m in sorted({p.m for p in pts}):
        cut = [p for p in pts if p.m == m]
        if len(cut) >= min_cut:
            cuts_h[m] = power_fit([[p.H0 for p in cut]], [p.eps for p in cut], ("H0",))
    for n in sorted({p.n for p in pts}):
        cut = [p for p in pts if p.n == n]
        if len(cut) >= min_cut:
            cuts_w[n] = power_fit([[p.W for p in cut]], [p.eps for p in cut], ("W",))
    two = two_length_fit([p.H0 for p in pts], [p.W for p in pts], [p.eps for p in pts]) \
        if len(pts) >= 4 else None
    ratios = [p.eps / p.eps_rows for p in wide]
    return EventScale(pts[0].base, "", pts, _power(pts), _power(wide), _power(tall), cuts_h,
                      cuts_w, two, float(np.mean(ratios)) if ratios else None,
                      float(np.std(ratios)) if ratios else None)


#: the events of each scene (the perfect lattice has no split: its "split" is its row drop)
SCENE_EVENTS = (("one-point", BOX_EVENT_KEYS), ("perfect", ("eps_vanish", "eps_symmetry_break")))


def box_scale(rows, scene_events=SCENE_EVENTS) -> tuple:
    """An :class:`EventScale` per scene and event of ``scene_events`` ((base, events) pairs) seen
    in the scan ``rows`` at 4 boxes or more."""
    out = []
    for base, events in scene_events:
        for key in events:
            pts = box_points(rows, key, base)
            if len(pts) >= 4:
                es = event_scale(pts)
                out.append(EventScale(base, key, *[getattr(es, f) for f in
                                                   ("points", "power_all", "power_wide", "power_tall",
                                                    "cuts_height", "cuts_width", "two_length",
                                                    "wide_ratio_mean", "wide_ratio_std")]))
    return tuple(out)


RESULT_FILE = "box-scale.json"


def write_box_scale(folder, source=None) -> tuple:
    """``folder/box-scale.json`` from the scan tables in ``source`` (default ``folder``; atomic
    write)."""
    scales = box_scale(table_rows(folder if source is None else source))
    write_json(Path(folder) / RESULT_FILE, list(scales))
    return scales
