"""At which box does the suite's event equal the paper's number? A hypothesis row per case.

The paper states its box (m = 20, n = 19) only for Fig. 2 and Table 1; its other numbers (two- and
three-point vacancies about 4.8 %, two one-point vacancies about 4 %, alpha = 7/2 about 10 %) may
come from other boxes. The suite's events fall with the box (roughly as 1/m, n = m - 1), so for
each case the size series (committed scans: scans/sizes.toml for the one-point vacancy,
scans/sizes-cases.toml for the others) gives the m at which the event crosses the paper's value:
interpolated between the two sizes that bracket it, with eps = a + b / m through them (exact for
the 1/m law, and within the bracket whatever the law). The seeds' lowest and highest events give
two crossings: the hypothesis is the range between them. It is a hypothesis about the paper's
box, not evidence of agreement.
"""
from __future__ import annotations

from dataclasses import dataclass

#: case -> (the paper's value, the event it names, the paper's words)
PAPER_CASES = {
    "one-point": (0.06, "eps_split", "fission at about 6 % (Fig. 2)"),
    "two-point": (0.048, "eps_split", "two- and three-point vacancies: about 4.8 %"),
    "three-point": (0.048, "eps_split", "two- and three-point vacancies: about 4.8 %"),
    "two-vacancies": (0.04, "eps_split", "two one-point vacancies: about 4 %"),
    "stiff-one-point": (0.10, "eps_split", "alpha = 7/2: about 10 %"),
}


def series(rows, case: str, event: str) -> list[tuple[int, list[float]]]:
    """[(m, [event over the seeds]), ...] by m of the scan rows (dicts of a scan record) whose
    params name ``base`` = ``case`` (rows without the event are left out)."""
    by_m = {}
    for r in rows:
        p = r["params"]
        if p.get("base", r.get("name")) != case or "m" not in p or r.get(event) is None:
            continue
        by_m.setdefault(int(p["m"]), []).append(float(r[event]["value"]))
    return sorted(by_m.items())


def crossings(points, value: float) -> list[float]:
    """The m at which eps(m) = ``value`` between consecutive sizes of ``points`` [(m, eps), ...]
    (sorted by m) whose events bracket it, with eps = a + b/m through the two (an exact hit
    counts once).

    >>> [round(m, 6) for m in crossings([(10, 0.10), (20, 0.06), (40, 0.04)], 0.05)]
    [26.666667]
    """
    out = []
    for (m1, e1), (m2, e2) in zip(points, points[1:]):
        if e1 == value:
            out.append(float(m1))
            continue
        if (e1 - value) * (e2 - value) < 0:
            b = (e1 - e2) / (1.0 / m1 - 1.0 / m2)
            a = e1 - b / m1
            out.append(b / (value - a))
    if points and points[-1][1] == value:
        out.append(float(points[-1][0]))
    return out


@dataclass(frozen=True)
class BoxHypothesis:
    """For one case: the paper's value and event, the sizes run (m and the event's lowest and
    highest value over the seeds), and the m at which the lowest and the highest cross the value
    (``m_low``, ``m_high``: lists, empty when that series never crosses it in the sizes run)."""

    case: str
    paper: float
    event: str
    words: str
    sizes: tuple
    m_low: tuple
    m_high: tuple

    def text(self) -> str:
        rng = ", ".join(f"m = {m}: {100 * lo:.2f}" + ("" if hi == lo else f"-{100 * hi:.2f}") + " %"
                        for m, lo, hi in self.sizes)
        hits = sorted(self.m_low + self.m_high)
        if not hits:
            where = (f"never in m = {self.sizes[0][0]}..{self.sizes[-1][0]}" if self.sizes
                     else "no sizes run")
        else:
            where = (f"m = {hits[0]:.1f}" if len(hits) == 1 or hits[-1] - hits[0] < 0.05
                     else f"m = {hits[0]:.1f} to {hits[-1]:.1f}")
        return (f"{self.case}: {self.event} = {100 * self.paper:g} % ({self.words}) at {where} "
                f"({rng})")


def box_hypothesis(rows, case: str, paper: float | None = None, event: str | None = None
                   ) -> BoxHypothesis:
    """The :class:`BoxHypothesis` of ``case`` from scan rows (dicts of scan records), with the
    paper's value and event of PAPER_CASES unless given."""
    p_val, p_event, words = PAPER_CASES.get(case, (paper, event, ""))
    paper = p_val if paper is None else paper
    event = p_event if event is None else event
    ser = series(rows, case, event)
    lo = [(m, min(v)) for m, v in ser]
    hi = [(m, max(v)) for m, v in ser]
    return BoxHypothesis(case, paper, event, words,
                         tuple((m, min(v), max(v)) for m, v in ser),
                         tuple(crossings(lo, paper)), tuple(crossings(hi, paper)))
