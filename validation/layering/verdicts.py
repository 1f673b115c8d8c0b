"""The claims the studies of issue 27 decide, each a :class:`Verdict`: the numbers it rests on
(read from the study records of :class:`validation.layering.evidence.Evidence`) and the verdict
its rule gives. The rows' words are the report's (report/sections/study_claims.py); the rules
and the numbers are here.

Rules (strains are fractions; ``ABOUT_RTOL`` = 10 %, validation.vocabulary):

- ``rigidity``: the paper's +70 % against dP/deps after / before the jump (the n-row branch's
  slope with the fold's square root fitted out, validation.layering.rigidity): agrees when the
  ratio at the main size lies within 10 % (+ 2 errors) of 1.7;
- ``passing-range``: the box-independent estimate (its range over the readings) against the
  measured split at each size: agrees at every size within the range widened by 10 %, partly at
  some, differs at none;
- ``passing-nv``: the estimate's 1 / n_v against split(n_v) / split(one-point) at the same
  size: agrees when every ratio lies within 10 % of 1 / n_v;
- ``modulus``: "a higher Young's modulus raises eps_c": agrees only when some event moves with
  E by more than its bisection bracket;
- ``gap``: "the gap grows with size": the energy released at the spinodal at fixed strain
  (Hysteresis.gap_up) is flat from the first size from which every gap (three sizes at least)
  lies within FLAT_RTOL of their mean: agrees when there is no such size and the gap rises,
  partly when it rises up to that size, differs when flat (or falling) from the smallest;
- ``split``: "the vacancy fissions at eps_c": an event has one strain; the split read at 1..4
  spacings moves by more than the brackets along a steady glide (no push moves a particle by
  more than the jump distance): differs;
- ``glide``: each traced path within GLIDE_TOL_DEG of 60 deg: agrees;
- ``sectors``: on sectors centred on the glide directions (0/30/60/90 deg), the theory with the
  smallest |sigma_rr| deviation in the 60-degree sector: new (the paper compares none).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..record import Record
from ..vocabulary import ABOUT_RTOL
from .split_glide import glide_is_steady

PAPER_RIGIDITY = 1.7
FLAT_RTOL = 0.1
GLIDE_TOL_DEG = 10.0
MAIN_M = 20


@dataclass(frozen=True)
class Verdict(Record):
    """One claim decided by the studies: its ``key`` (the report's row), the verdict and the
    numbers (name -> a number, a list or a mapping, plain JSON) it rests on."""

    key: str
    verdict: str
    numbers: dict


def _slope(s):
    return None if s is None else [s.value, s.error]


def rigidity_verdict(study, main_m=MAIN_M) -> Verdict | None:
    """``rigidity``, from a RigidityStudy."""
    if study is None:
        return None
    num = {}
    for r in study.results:
        num[f"{r.name} m={r.m}"] = dict(
            jump=r.eps_jump, after=_slope(r.after), before=_slope(r.before_regular),
            before_naive=_slope(r.before_naive), ratio=r.ratio_regular, ratio_err=r.ratio_regular_error,
            maxwell=r.maxwell, equal_n=_slope(r.equal_n), equal_n1=_slope(r.equal_n1),
            ratio_equal=r.ratio_equal, ratio_equal_err=r.ratio_equal_error)
    main = num.get(f"one-point m={main_m}")
    if main is None or main["ratio"] is None:
        return Verdict("rigidity", "not computed", num)
    ok = abs(main["ratio"] - PAPER_RIGIDITY) <= ABOUT_RTOL * PAPER_RIGIDITY + 2 * main["ratio_err"]
    return Verdict("rigidity", "agrees" if ok else "differs", num)


def _measured(passing, base, m):
    return next((x for x in passing.measured if x.base == base and x.m == m), None)


def passing_range_verdict(passing) -> Verdict | None:
    """``passing-range``, from a PassingRange (the measured one-point splits at each size)."""
    if passing is None or passing.ranges.get(1) is None:
        return None
    lo, hi = passing.ranges[1]
    one = [x for x in passing.measured if x.base == "one-point" and x.split]
    inside = {x.m: (lo * (1 - ABOUT_RTOL) <= x.split[0] and x.split[1] <= hi * (1 + ABOUT_RTOL))
              for x in one}
    ests = {f"{e.height}": e.values for e in passing.estimates if e.n_v == 1}
    num = dict(range=[lo, hi], estimates=ests, m=passing.m,
               split={str(x.m): list(x.split) for x in one},
               vanish={str(x.m): list(x.vanish) for x in one if x.vanish},
               inside={str(m): v for m, v in inside.items()})
    verdict = ("not computed" if not inside else "agrees" if all(inside.values())
               else "partly" if any(inside.values()) else "differs")
    return Verdict("passing-range", verdict, num)


def passing_nv_verdict(passing) -> Verdict | None:
    """``passing-nv``, from a PassingRange: split(case) / split(one-point) at each size beside
    1 / n_v (two one-point vacancies: n_v = 1 each)."""
    if passing is None:
        return None
    ratios = []
    for x in passing.measured:
        one = _measured(passing, "one-point", x.m)
        if x.base == "one-point" or one is None or not (x.split and one.split):
            continue
        ratios.append(dict(base=x.base, n_v=x.n_v, m=x.m, predicted=1.0 / x.n_v,
                           measured=[x.split[0] / one.split[0], x.split[1] / one.split[0]],
                           range={str(k): list(v) for k, v in passing.ranges.items()
                                  if k == x.n_v and v is not None}))
    if not ratios:
        return Verdict("passing-nv", "not computed", dict(ratios=[]))
    ok = all(r["measured"][0] <= r["predicted"] * (1 + ABOUT_RTOL)
             and r["measured"][1] >= r["predicted"] * (1 - ABOUT_RTOL) for r in ratios)
    return Verdict("passing-nv", "agrees" if ok else "differs", dict(ratios=ratios))


def _event(row, key):
    """[value, lo, hi] of event ``key`` of a scan row (JSON), or None."""
    ev = row.get(key)
    return None if ev is None else [ev["value"], ev["bracket"][0], ev["bracket"][1]]


def modulus_verdict(stiff) -> Verdict | None:
    """``modulus``, from the stiff scan table's rows (JSON): the events of each contact exponent at E = 0.01,
    1, 100 (rows named BASE, BASE-E0.01, BASE-E100 at m = 20) and alpha = 7/2 against 5/2."""
    if stiff is None:
        return None
    by = {}
    for r in stiff:
        p = r["params"]
        if p.get("m", MAIN_M) != MAIN_M or p.get("seed", 0) != 0 or p.get("base") == "perfect":
            continue
        base = p.get("base", r["name"])
        by.setdefault(base, {})[f"{p.get('E', 1.0):g}"] = {
            k: _event(r, k) for k in ("eps_symmetry_break", "eps_split", "eps_vanish")}
    moves = []
    for base, es in by.items():
        ref = es.get("1")
        for e, evs in es.items():
            for k, v in evs.items():
                if ref is None or v is None or ref.get(k) is None:
                    continue
                moves.append(abs(v[0] - ref[k][0]) > (ref[k][2] - ref[k][1]))
    if not moves:
        return Verdict("modulus", "not computed", dict(events=by))
    return Verdict("modulus", "agrees" if any(moves) else "differs", dict(events=by))


def flat_from(ms, gaps, rtol=FLAT_RTOL, min_sizes=3):
    """The smallest size from which every gap lies within ``rtol`` of their mean (at least
    ``min_sizes`` sizes: two neighbours of a steady rise always lie close), or None.

    >>> flat_from([10, 20, 40, 80], [0.07, 0.11, 0.115, 0.112])
    20
    """
    for i in range(len(gaps) - min_sizes + 1):
        tail = np.asarray(gaps[i:], float)
        if np.all(np.abs(tail / tail.mean() - 1.0) <= rtol):
            return ms[i]
    return None


def gap_verdict(loops, base="one-point", rtol=FLAT_RTOL) -> Verdict | None:
    """``gap``, from the hysteresis loops of ``base`` (n = m - 1)."""
    pts = sorted((lp.m, lp.gap_up) for lp in loops or () if lp.name == base)
    if len(pts) < 2:
        return None
    ms, g = [m for m, _ in pts], [x for _, x in pts]
    m0 = flat_from(ms, g, rtol)
    rises = g[-1] > g[0] * (1 + rtol)
    if m0 is None:
        verdict = "agrees" if rises and all(b >= a * (1 - rtol) for a, b in zip(g, g[1:])) else "differs"
    else:
        verdict = "partly" if m0 != ms[0] and rises else "differs"
    tail = g[ms.index(m0):] if m0 is not None else []
    return Verdict("gap", verdict, dict(m=ms, gap=g, flat_from=m0, rtol=rtol,
                                        flat_span=[min(tail), max(tail)] if tail else None))


def split_verdict(split_study, pushes=None) -> Verdict | None:
    """``split``, from a SplitGlideStudy and the pushes scan table's rows (JSON: eps_split and
    eps_vanish per push size and m)."""
    if split_study is None:
        return None
    sizes = {}
    for sg in split_study.results:
        matches = sg.matches
        sizes[str(sg.m)] = dict(
            thresholds={f"{k:g}": list(v) if v else None for k, v in sg.thresholds.items()},
            at_vanish=list(sg.at_vanish), vanish=list(sg.vanish), steady=glide_is_steady(sg),
            onset=sg.onset, n_matches=len(matches),
            match_span=[min(x.strain for x in matches), max(x.strain for x in matches)] if matches else None,
            match_distance=max((x.max_distance for x in matches), default=None),
            match_energy=max((abs(x.energy_difference) for x in matches), default=None),
            match_minima=all(x.both_minima for x in matches))
    push = {}
    for r in pushes or ():
        p = r["params"]
        push.setdefault(str(p.get("m", MAIN_M)), {})[f"{p['strain_step']:g}"] = dict(
            split=_event(r, "eps_split"), vanish=_event(r, "eps_vanish"))
    moves = []
    for s in sizes.values():
        br = [v for v in s["thresholds"].values() if v]
        if len(br) >= 2:
            moves.append(max(b[0] for b in br) - min(b[1] for b in br) > 0 and s["steady"])
    verdict = "differs" if moves and all(moves) else ("agrees" if moves else "not computed")
    return Verdict("split", verdict, dict(sizes=sizes, pushes=push))


def glide_verdict(glide) -> Verdict | None:
    """``glide``, from GlideAngles: every track's path angle within GLIDE_TOL_DEG of 60 deg."""
    if glide is None or not glide.tracks:
        return None
    num = {str(m): [t.to_json() for t in ts] for m, ts in sorted(glide.tracks.items())}
    ok = all(abs(t.path_angle - 60.0) <= GLIDE_TOL_DEG for ts in glide.tracks.values() for t in ts)
    return Verdict("glide", "agrees" if ok else "differs", dict(tracks=num, tol=GLIDE_TOL_DEG))


def sectors_verdict(sectors) -> Verdict | None:
    """``sectors``, from SectorResiduals: per theory and sector set the mean deviations of
    sigma_rr and sigma_thth (/ P2) per sector and the long-range rms."""
    if sectors is None:
        return None
    comps = [dict(theory=c.theory, centres=list(c.centres), a=c.a, rms=c.long_range_rms,
                  rr=[d[0] for d in c.deviations["mean"]], thth=[d[1] for d in c.deviations["mean"]])
             for c in sectors.comparisons]
    on = [c for c in comps if 60.0 in c["centres"]]
    best = min(on, key=lambda c: abs(c["rr"][c["centres"].index(60.0)]))["theory"] if on else None
    return Verdict("sectors", "new", dict(comparisons=comps, best_at_60=best))


def study_verdicts(ev) -> tuple:
    """Every :class:`Verdict` the evidence holds the numbers of, in the report's order."""
    out = (rigidity_verdict(ev.rigidity), passing_range_verdict(ev.passing),
           passing_nv_verdict(ev.passing), modulus_verdict(ev.stiff), gap_verdict(ev.loops),
           split_verdict(ev.split, ev.pushes), glide_verdict(ev.glide), sectors_verdict(ev.sectors))
    return tuple(v for v in out if v is not None)
