"""The picture the report opens with: what sets eps_c in this box, how it scales with H0 and W,
what the vacancy changes against the perfect lattice and what the passing estimate does and does
not predict, as the numbers of one :class:`Picture` read off the studies
(validation.layering.evidence.Evidence). Each number is a study record's, or a ratio of two;
nothing is typed in. Strains are fractions; lengths in R.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sim.lattice import SQRT3, stress_free_height

from ..record import Record

#: the sizes of the size series (n = m - 1) the picture quotes
SIZES = (20, 40)


@dataclass(frozen=True)
class Exponents(Record):
    """The power law eps ~ H0^-p_H W^-p_W over a set of boxes: the exponents with their standard
    errors, the number of boxes and the rms misfit in ln eps."""

    p_H0: float
    p_H0_err: float
    p_W: float
    p_W_err: float
    n_boxes: int
    rms: float


@dataclass(frozen=True)
class Loop(Record):
    """One size's layering loop: the vacancy's up (eps_vanish) and down with their bisected
    brackets, the Maxwell strain and its error, the width, the Maxwell strain over eps_rows, and
    the perfect lattice's width and Maxwell strain."""

    TUPLES = ("up_bracket", "down_bracket")

    m: int
    up: float
    up_bracket: tuple
    down: float | None
    down_bracket: tuple | None
    maxwell: float | None
    maxwell_error: float | None
    width: float | None
    maxwell_over_rows: float | None
    perfect_width: float | None
    perfect_maxwell: float | None
    perfect_maxwell_error: float | None = None

    @property
    def width_error(self) -> float | None:
        """Half the two ends' brackets added: the width's error bound."""
        if self.down_bracket is None:
            return None
        return 0.5 * (self.up_bracket[1] - self.up_bracket[0] + self.down_bracket[1] - self.down_bracket[0])


@dataclass(frozen=True)
class Failure(Record):
    """The first rearrangement of one box: kind (fold, branch point), strain bracket, the region
    holding most of its mode, its participation ratio and the rows before and after."""

    TUPLES = ("bracket", "rows")

    name: str
    m: int
    n: int
    kind: str
    bracket: tuple
    region: str
    participation: float
    rows: tuple


@dataclass(frozen=True)
class Picture(Record):
    """The numbers of the report's first paragraph (module docstring); None where a study is
    missing."""

    NESTED = {"wide": Exponents, "tall": Exponents, "perfect_wide": Exponents,
              "loops": ("tuple", Loop), "failures": ("tuple", Failure)}
    TUPLES = ("wide_ratio", "two_length", "passing_range", "placement_span", "two_point_ratio",
              "three_point_ratio", "splits")

    wide: Exponents | None
    tall: Exponents | None
    perfect_wide: Exponents | None
    wide_ratio: tuple | None
    two_length: tuple | None
    series_aspect: float
    loops: tuple
    failures: tuple
    passing_range: tuple | None
    vanish_ratio: float | None
    placement_span: tuple | None
    placement_perfect: float | None
    two_point_ratio: tuple | None
    three_point_ratio: tuple | None
    splits: tuple = ()

    def loop(self, m) -> Loop | None:
        return next((lp for lp in self.loops if lp.m == m), None)


def _exponents(fit) -> Exponents | None:
    if fit is None:
        return None
    return Exponents(fit.p[0], fit.p_err[0], fit.p[1], fit.p_err[1], fit.n_points, fit.rms)


def _loop(ev, m) -> Loop | None:
    lp, pf = ev.loop("one-point", m), ev.loop("perfect", m)
    if lp is None:
        return None
    rows = SQRT3 / stress_free_height(lp.n)
    return Loop(m, lp.up.best, tuple(lp.up.bracket), None if lp.down is None else lp.down.best,
                None if lp.down is None else tuple(lp.down.bracket), lp.maxwell, lp.maxwell_error,
                lp.width,
                None if lp.maxwell is None else lp.maxwell / rows,
                None if pf is None else pf.width, None if pf is None else pf.maxwell,
                None if pf is None else pf.maxwell_error)


def _failure(site) -> Failure:
    f = site.mode or site.jump
    return Failure(site.name, site.m, site.n, site.end_kind or "jump", tuple(site.bracket),
                   f.dominant, f.participation, tuple(site.rows))


def _ratio_span(passing, base, m=20):
    one = next((x for x in passing.measured if x.base == "one-point" and x.m == m), None)
    c = next((x for x in passing.measured if x.base == base and x.m == m), None)
    if one is None or c is None or not (one.split and c.split):
        return None
    return (c.split[0] / one.split[0], c.split[1] / one.split[0])


def picture(ev, sizes=SIZES, main=(20, 19)) -> Picture:
    """The :class:`Picture` of the evidence ``ev``."""
    vac = ev.scale("one-point", "eps_vanish")
    per = ev.scale("perfect", "eps_vanish")
    t = None if per is None else per.two_length
    loops = tuple(x for x in (_loop(ev, m) for m in sizes) if x is not None)
    failures = tuple(_failure(s) for b in ("perfect", "one-point")
                     for s in [ev.site(b, *main)] if s is not None)
    pl = ev.placement
    span = None if pl is None else pl.vanish_span(*main)
    a, b = (ev.loop("one-point", m) for m in sizes[:2]) if len(sizes) >= 2 else (None, None)
    p = ev.passing
    return Picture(
        wide=None if vac is None else _exponents(vac.power_wide),
        tall=None if vac is None else _exponents(vac.power_tall),
        perfect_wide=None if per is None else _exponents(per.power_wide),
        wide_ratio=None if vac is None or per is None or vac.wide_ratio_mean is None else
        (vac.wide_ratio_mean, vac.wide_ratio_std, per.wide_ratio_mean, per.wide_ratio_std),
        two_length=None if t is None else (t.a, t.a_err, t.c, t.c_err, t.s, t.s_err, t.rms,
                                           t.n_points, t.height_only_rms, t.width_only_rms),
        series_aspect=2.0 / math.sqrt(3.0), loops=loops, failures=failures,
        passing_range=None if p is None or p.ranges.get(1) is None else tuple(p.ranges[1]),
        vanish_ratio=None if a is None or b is None else a.up.best / b.up.best,
        placement_span=span,
        placement_perfect=None if pl is None else pl.perfect_vanish(*main),
        two_point_ratio=None if p is None else _ratio_span(p, "two-point"),
        three_point_ratio=None if p is None else _ratio_span(p, "three-point"),
        splits=() if p is None else tuple((x.m, x.split[0], x.split[1]) for x in p.measured
                                          if x.base == "one-point" and x.split))
