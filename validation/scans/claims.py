"""Claims rows from a scan's table (validation.scans.table): the spread of an event's strain over the
points of each group (an orientation, a morphology, a layer, over its jitter seeds) and whether
the groups give the paper's value, in the columns of the comparison table (validation.paper.claims)."""
from __future__ import annotations

import json

from ..claim import complete
from ..vocabulary import ABOUT_RTOL, about
from .table import PointResult, ScanTable


def _group_label(row: PointResult, by: str):
    v = row.name if by == "name" else row.params.get(by)
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)


def _pct_range(vals):
    if not vals:
        return "event not seen"
    lo, hi = min(vals), max(vals)
    return f"{100 * lo:.3f} %" if lo == hi else f"{100 * lo:.3f} .. {100 * hi:.3f} %"


def scan_claims(table: ScanTable, claim: str, *, paper: float | None = None, key: str = "eps_split",
                also: str = "eps_vanish", by: str = "name") -> list[dict]:
    """Claims rows (``validation.vocabulary.CLAIM_COLUMNS``) from a scan's table: one per group of rows
    (``by``: the scene name or a params field, e.g. one orientation over its seeds) with the range
    and spread of ``key``, then one over all groups. With ``paper`` (a strain), a group agrees when
    every value lies within the claims' tolerance of it (``partly``: some do); the last row says
    which groups give the paper's value (agrees: all, partly: some, differs: none). Without
    ``paper`` the claim is that the event happens: a group agrees when every point shows it."""
    groups = {}
    for r in table.rows:
        groups.setdefault(_group_label(r, by), []).append(r)

    def values(rows, k):
        return [r.event(k).value for r in rows if r.event(k) is not None]

    def verdict(rows):
        vals = [None if r.event(key) is None else r.event(key).value for r in rows]
        ok = [v is not None and (paper is None or about(paper, v)) for v in vals]
        return "agrees" if all(ok) else ("partly" if any(ok) else "differs")

    def spread(vals):
        return f"spread {100 * (max(vals) - min(vals)):.3f} %" if vals else "no value"
    rule = ("agrees when " + (f"{key} lies within {int(100 * ABOUT_RTOL)} % of the paper's value"
                              if paper is not None else f"{key} is seen (the dislocations leave "
                                                        f"the vacancy)")
            + " for every point, partly for some")
    paper_text = None if paper is None else f"~{100 * paper:g} %"
    out, verdicts = [], {}
    for label, rows in groups.items():
        vals = values(rows, key)
        verdicts[label] = verdict(rows)
        seeds = ""  # which seeds, where the sweep sets them
        if any("seed" in r.params for r in rows):
            seeds = f" (seeds {[r.params.get('seed', '?') for r in rows]})"
        out.append(dict(claim=f"{claim}: {label}", paper=paper_text or "happens", theory=None,
                        suite=_pct_range(vals),
                        bracket_or_error=f"{spread(vals)} over {len(rows)} points{seeds}",
                        verdict=verdicts[label],
                        reason=f"{rule}; {len(vals)} of {len(rows)} show {key}; {also} "
                               f"{_pct_range(values(rows, also))}"))
    all_vals = values(table.rows, key)
    good = [g for g, v in verdicts.items() if v == "agrees"]
    some = [g for g, v in verdicts.items() if v == "partly"]
    overall = ("agrees" if len(good) == len(groups) else
               "partly" if good or some else "differs")
    gives = "gives the paper's value" if paper is not None else "shows the event"
    reason = (f"{len(good)} of {len(groups)} {gives} for every seed"
              + (f" ({', '.join(good)})" if good and len(good) < len(groups) else "")
              + (f"; for some seeds: {', '.join(some)}" if some else "")
              + f"; {also} over all: {_pct_range(values(table.rows, also))}")
    out.append(dict(claim=f"{claim}: all {len(groups)}", paper=paper_text or "happens", theory=None,
                    suite=_pct_range(all_vals),
                    bracket_or_error=f"{spread(all_vals)} over {len(table.rows)} points",
                    verdict=overall, reason=reason))
    return [complete(r) for r in out]
