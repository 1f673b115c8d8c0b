"""The size law's claims rows (``validation.vocabulary.CLAIM_COLUMNS``): the limits of eps_vanish,
eps_split and the perfect lattice's first instability for m -> infinity and the size at which the
vacancy and the perfect lattice give the same event; and the files the size scans' folder holds
(``size-law.json``, ``size-law-claims.csv/.json``, written by :func:`write_size_law`)."""
from __future__ import annotations

import math
from pathlib import Path

from sim.store.files import atomic_write_text

from ..claim import claims_csv, claims_json, complete
from ..record import write_json
from ..vocabulary import ABOUT_RTOL
from .size_law import EventLaw, SizeLaw, size_law_of


#: The paper's fractionalization strain ("about 6 %"), at its one size.
PAPER_SPLIT = 0.06


def _pm(v, e):
    return f"{100 * v:.3f} +- {100 * e:.3f} %"


def _law_text(ev: EventLaw) -> str:
    fit = ev.fit()
    par = ", ".join(f"{k} = {v:.4g} +- {fit.errors[k]:.2g}" for k, v in fit.params.items())
    others = "; ".join(f"{f.form} {f.score:.3g}" for f in ev.fits if f.score is not None)
    return (f"{fit.form} ({par}), fitted at m = {fit.m[0]}..{fit.m[-1]}; chosen by the weighted "
            f"residual per degree of freedom ({others}); rms residual {100 * fit.rms_residual:.3f} %")


def _limit_text(ev: EventLaw) -> str:
    fit = ev.fit()
    vals = [v for _, v, _ in ev.window]
    sys_ = (0.5 * (max(vals) - min(vals))) if len(vals) > 1 else None
    win = ("" if sys_ is None else f" (fit) +- {sys_:.3f} (window: "
           + ", ".join(f"{v:.3f} at m >= {m0}" for m0, v, _ in ev.window) + ")")
    if fit.form == "power0":
        return f"-> 0 as c m^-p, p = {fit.params['p']:.3f} +- {fit.errors['p']:.3f}"
    if fit.form == "layering":
        return (f"-> 0 as eps_rows does: eps / eps_rows -> k = {fit.params['k']:.3f} +- "
                f"{fit.errors['k']:.3f}" + win)
    return _pm(fit.eps_inf, fit.eps_inf_error) + (win and win.replace(" (window", " (window, fraction"))


def size_law_claims(law: SizeLaw) -> list[dict]:
    """Claims rows (``validation.vocabulary.CLAIM_COLUMNS``) of the size law: the limits of eps_vanish,
    eps_split and the perfect lattice's first instability for m -> infinity, and the crossover."""
    out = []
    for ev, what in ((law.vanish, "eps_vanish of the one-point vacancy"),
                     (law.split, "eps_split of the one-point vacancy"),
                     (law.perfect, "the perfect lattice's first instability (its rows drop)")):
        fit = ev.fit()
        if fit is None:
            continue
        ms = [p.m for p in ev.points]
        seeds = sorted({len(p.seeds) for p in ev.points})
        row = dict(claim=f"{what} for m -> infinity (size law, m = {ms[0]}..{ms[-1]})",
                   paper="not discussed (one size)", theory=None,
                   suite=_limit_text(ev),
                   bracket_or_error=(f"{len(ms)} sizes, "
                                     + (f"{seeds[0]}" if len(seeds) == 1 else f"{seeds[0]}-{seeds[-1]}")
                                     + " seeds each"),
                   verdict="new", reason=_law_text(ev))
        if ev is law.split:  # the paper's fission strain is a property of the vacancy, ~6 %
            good = abs(fit.eps_inf - PAPER_SPLIT) <= ABOUT_RTOL * PAPER_SPLIT + 2 * fit.eps_inf_error
            row.update(paper=f"~{100 * PAPER_SPLIT:g} % (size-independent)",
                       verdict="agrees" if good else "differs",
                       reason=f"agrees when the limit lies within {int(100 * ABOUT_RTOL)} % (+ 2 "
                              f"errors) of the paper's value; " + _law_text(ev))
        out.append(row)
    c = law.crossover
    fv, fp = law.vanish.fit(), law.perfect.fit()
    limit = ""
    if fv is not None and fp is not None and fv.form == fp.form == "layering":
        q = fv.params["k"] / fp.params["k"]
        limit = (f"; for m -> infinity eps_vanish / (perfect) -> {q:.3f} +- "
                 f"{q * math.hypot(fv.errors['k'] / fv.params['k'], fp.errors['k'] / fp.params['k']):.3f}"
                 f" (the two layering laws' k)")
    gaps = ", ".join(f"m = {m}: {100 * g:+.3f} %" for m, g, _ in c.gaps)
    suite = (f"laws equal at m* = {c.m_star:.1f}" if c.m_star is not None
             else "the laws do not cross")
    if c.m_star is not None and c.m_star < law.vanish.m_min:
        suite += f" (below the fitted sizes m >= {law.vanish.m_min}: an extrapolation)"
    out.append(dict(claim="the size from which the vacancy and the perfect lattice give the same "
                          "event (eps_vanish of the one-point vacancy = the perfect lattice's "
                          "first instability)",
                    paper="not discussed", theory=None, suite=suite,
                    bracket_or_error=("measured sign change between m = "
                                      + ", ".join(f"{a} and {b}" for a, b in c.sign_change)
                                      if c.sign_change else "no sign change measured")
                    + ("; measured within errors from m = " + str(c.agree_from)
                       if c.agree_from is not None else "; never within errors") + limit,
                    verdict="new",
                    reason=f"vacancy - perfect per size: {gaps}; vacancy / perfect: "
                           + ", ".join(f"{r:.3f}" for _, r in c.ratios)
                           + f"; m* from the chosen laws ({law.vanish.chosen}, "
                             f"{law.perfect.chosen})"))
    return [complete(r) for r in out]


def write_size_law(folder) -> SizeLaw | None:
    """``folder/size-law.json`` (the record) and ``size-law-claims.csv/.json`` from the size
    tables in ``folder``; the law, or None when no table is there."""
    law = size_law_of(folder)
    if law is not None:
        folder = Path(folder)
        write_json(folder / "size-law.json", law)
        rows = size_law_claims(law)
        atomic_write_text(folder / "size-law-claims.csv", claims_csv(rows))
        atomic_write_text(folder / "size-law-claims.json", claims_json(rows))
    return law
