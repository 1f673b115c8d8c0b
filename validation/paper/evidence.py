"""Each of the paper's numbers against every run of its case: reproduced by which reading, or
not reproduced by any of those run (issue 26: a paper value is explained only by a run that
reproduces it, never by a nearby special point).

A paper number (:class:`PaperNumber`) names its case by physics, not by a scene's label: the
box (m, n), the contact exponent and the vacancy set's shape (one site at the centre, two or
three adjacent sites in any orientation and morphology, two sites apart), and for Table 1 the
steepest descent's tau and s. Every run of that case counts: the rows of the committed scans
(``COMMITTED_SCANS``, ``scans/results/NAME.json``) and the report's own runs, gathered by
reading (:class:`validation.paper.readings.Reading`: minimizer, push, push size, order, jitter,
tau, s) with the jitter seeds as the error bar. The event is the fission (``eps_split``: a
dislocation has left the vacancy), the paper's "fractionalization"; a row's strain is the first
push it was seen at (the upper end of its bracket; bisected runs have brackets of 1e-4).

A value's resolution is :func:`validation.paper.readings.uncertainty`: the half-width of the
paper's own values for the same measurement (``stated``), or half its last digit, whichever is
larger. A reading reproduces a value when every one of its seeds lies within it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from sim import lattice

from ..claim import claim_row
from .readings import (PAPER_TABLE1, Match, Reading, full_scene, load_scan, match,
                       reading_of, uncertainty)

#: the committed scans whose rows are runs of the paper's cases (scans/NAME.toml, results/NAME.json)
COMMITTED_SCANS = ("table1-seeds", "table1-readings", "table1-orders", "cases-newton",
                   "cases-paper", "placements-newton", "placements-paper")
#: the fission event, the paper's eps_c
EVENT = "eps_split"


def _adjacent(sites, m, first_row_long) -> bool:
    """Whether the sites form one cluster of nearest neighbours (distance 2 R)."""
    xy = [lattice.site_position(k, j, m, 1.0, first_row_long) for k, j in sites]
    seen, todo = {0}, [0]
    while todo:
        a = todo.pop()
        for b in range(len(xy)):
            d = ((xy[a][0] - xy[b][0]) ** 2 + (xy[a][1] - xy[b][1]) ** 2) ** 0.5
            if b not in seen and d < 2.0 + 1e-9:
                seen.add(b)
                todo.append(b)
    return len(seen) == len(xy)


def vacancy_shape(scene: dict) -> str:
    """"one-point" (one site, at the box's centre), "off-centre", "two-point" / "three-point"
    (adjacent sites), "two-vacancies" (two sites apart), or "other" for a scene dict."""
    sites = [tuple(v) for v in scene["vacancies"]]
    frl = scene.get("first_row_long", True)
    if len(sites) == 1:
        centre = lattice.centre_site(scene["m"], scene["n"], frl)
        return "one-point" if sites[0] == tuple(centre) else "off-centre"
    if len(sites) in (2, 3) and _adjacent(sites, scene["m"], frl):
        return "two-point" if len(sites) == 2 else "three-point"
    if len(sites) == 2:
        return "two-vacancies"
    return "other"


@dataclass(frozen=True)
class PaperNumber:
    """One number of the paper: ``label``, ``value`` (strain), ``decimals`` (as printed, of the
    fraction: 6 % -> 2, 4.8 % -> 3), the paper's own values for the same measurement
    (``stated``), and its case: ``shapes`` (of :func:`vacancy_shape`), ``alpha``, the box (m, n)
    and, for a Table 1 row, tau and s of the steepest descent."""

    label: str
    value: float
    decimals: int
    stated: tuple
    shapes: tuple
    alpha: float = 2.5
    m: int = 20
    n: int = 19
    tau: float | None = None
    s: float | None = None
    stated_words: str = ""

    def resolution(self) -> tuple[float, str]:
        """(u, why): :func:`validation.paper.readings.uncertainty`, ``why`` naming the paper's
        own values (``stated_words``) when their spread is the larger."""
        u, why = uncertainty(self.value, self.decimals, self.stated)
        if self.stated_words and why != "half its last digit":
            why = f"the paper's own spread: {self.stated_words}"
        return u, why

    def is_case(self, scene: dict) -> bool:
        if (scene["m"], scene["n"]) != (self.m, self.n) or abs(scene["alpha"] - self.alpha) > 1e-12:
            return False
        if vacancy_shape(scene) not in self.shapes:
            return False
        if self.tau is None:
            return True
        return (scene["minimizer"] == "sd" and abs(scene["tol_rel"] - self.tau) < 1e-12
                and abs(scene["step_size"] - self.s) < 1e-12)


#: the one-point box's eps_c in the paper's own words and table, all at tau = s = 0.001, m = 20:
#: "about 6 %" (text, Fig. 2), 7 % and 9 % (Table 1)
ONE_POINT_STATED = (0.06, 0.07, 0.09)
ONE_POINT_WORDS = "6 % (text), 7 and 9 % (Table 1 at tau = s = 0.001) for this box"
#: Table 1's own repeat: 7 % and 9 % at one setting (tau = s = 0.001), the reproducibility of
#: the table's method, so the spread of every one of its values (validation.paper.readings)
TABLE1_STATED = (0.07, 0.09)
TABLE1_WORDS = "the table gives 7 and 9 % at one setting (tau = s = 0.001)"

def paper_numbers(m: int = 20, n: int | None = None) -> tuple:
    """The paper's numbers (:class:`PaperNumber`) with their case in the box (m, n; n = m - 1
    unless given): the paper's own box is m = 20, n = 19 (its Fig. 2 and Table 1; the other
    cases follow SCENE.md); another m reads a smaller report (the quick one) the same way."""
    n = m - 1 if n is None else n
    box = dict(m=m, n=n)
    return (
        PaperNumber("eps_c, one-point vacancy (alpha = 5/2)", 0.06, 2, ONE_POINT_STATED,
                    ("one-point",), stated_words=ONE_POINT_WORDS, **box),
        PaperNumber("eps_c, two-point vacancy", 0.048, 3, (), ("two-point",), **box),
        PaperNumber("eps_c, three-point vacancy", 0.048, 3, (), ("three-point",), **box),
        PaperNumber("eps_c, two one-point vacancies", 0.04, 2, (), ("two-vacancies",), **box),
        PaperNumber("eps_c, stiffer contact alpha = 7/2", 0.10, 2, (), ("one-point",), alpha=3.5,
                    **box),
    ) + tuple(
        PaperNumber(f"Table 1 row {i + 1}: eps_c at tau = {tau:g}, s = {s:g}", v, 2,
                    TABLE1_STATED, ("one-point",), tau=tau, s=s, stated_words=TABLE1_WORDS, **box)
        for i, (tau, s, v) in enumerate(PAPER_TABLE1))


#: the paper's numbers in its own box
PAPER_NUMBERS = paper_numbers()


@dataclass(frozen=True)
class Run:
    """One run of a case: where it comes from (``source``: a committed scan's name or the
    report), its scene (``Scene.to_dict()``), reading and case label (the scene's name), and its
    event strain (None: not seen)."""

    source: str
    key: str
    scene: dict
    reading: Reading
    case: str
    strain: float | None


def runs_of_record(source: str, record: dict, scenes: list) -> list[Run]:
    """The :class:`Run` of every row of a scan record (``scenes``: the rows' scene dicts)."""
    out = []
    for row, sc in zip(record["rows"], scenes):
        ev = row.get(EVENT)
        out.append(Run(source, row["scene_key"], sc, reading_of(row, sc), sc["name"],
                       None if ev is None else float(ev["bracket"][1])))
    return out


def runs_of_results(results: dict, source: str = "this report") -> list[Run]:
    """The :class:`Run` of every analysis result (validation.analysis.records.SceneAnalysis, any
    keys) that finished."""
    out = []
    for r in results.values():
        if getattr(r, "error", None) is not None or r.scene is None:
            continue
        ev = getattr(r, EVENT)
        sc = full_scene(r.scene)
        out.append(Run(source, r.scene_key, sc, reading_of({}, sc), sc["name"],
                       None if ev is None else float(ev.bracket[1])))
    return out


def committed_runs(scans_dir, names=COMMITTED_SCANS) -> tuple[list, list]:
    """(runs, missing): the runs of the committed scans in ``scans_dir`` and the names of those
    not there (no results file yet) or not readable (the reason in brackets: e.g. a record that
    is not its SWEEP.toml's)."""
    runs, missing = [], []
    for name in names:
        try:
            record, scenes = load_scan(name, scans_dir)
        except FileNotFoundError:
            missing.append(name)
            continue
        except ValueError as exc:
            missing.append(f"{name} ({exc})")
            continue
        runs += runs_of_record(f"scans/{name}", record, scenes)
    return runs, missing


@dataclass(frozen=True)
class ReadingEvidence:
    """One reading's runs of one case against one paper number: the reading, the case (scene
    name), the sources, and the :class:`validation.paper.readings.Match` over its seeds."""

    reading: Reading
    case: str
    sources: tuple
    match: Match

    def text(self) -> str:
        return f"{self.reading.label()} [{self.case}; {', '.join(self.sources)}]: {self.match.text()}"


@dataclass(frozen=True)
class Evidence:
    """A paper number against every reading of its case that was run: its resolution (``u`` and
    ``why``), each reading's :class:`ReadingEvidence`, and the verdict: "agrees" (some reading
    reproduces it at every seed), "partly" (some seeds of some reading), "differs" (none), or
    "not computed" (no run of the case)."""

    number: PaperNumber
    u: float
    why: str
    readings: tuple

    @property
    def reproduced(self) -> tuple:
        return tuple(e for e in self.readings if e.match.verdict == "reproduced")

    @property
    def verdict(self) -> str:
        if not self.readings:
            return "not computed"
        if self.reproduced:
            return "agrees"
        return "partly" if any(e.match.n_within for e in self.readings) else "differs"

    def resolution_text(self) -> str:
        return f"{100 * self.number.value:g} +- {100 * self.u:g} % ({self.why})"

    def text(self, most: int = 3) -> str:
        """The claims table's column: "reproduced by: ..." (the ``most`` readings with the most
        seeds, and how many more) or "not reproduced by any of: ..." (every reading run)."""
        if not self.readings:
            return "not reproduced by any of: (no run of this case)"
        if self.reproduced:
            best = sorted(self.reproduced, key=lambda e: -len(e.match.events))
            more = len(best) - most
            return ("reproduced by: " + "; ".join(e.text() for e in best[:most])
                    + (f"; and {more} more" if more > 0 else "")
                    + f" ({len(best)} of {len(self.readings)} readings run reproduce it)")
        return "not reproduced by any of: " + "; ".join(e.text() for e in self.readings)



def evidence(number: PaperNumber, runs) -> Evidence:
    """The :class:`Evidence` of ``number`` from ``runs`` (:class:`Run`); a scene run twice
    (the same scene key in two scans: a scan's seed 0 is often another's point) counts once."""
    u, why = number.resolution()
    groups, seen = {}, set()
    for run in runs:
        if number.is_case(run.scene) and run.key not in seen:
            seen.add(run.key)
            key = (run.reading, run.case)
            groups.setdefault(key, ([], []))
            groups[key][0].append(run.strain)
            if run.source not in groups[key][1]:
                groups[key][1].append(run.source)
    out = tuple(ReadingEvidence(rd, case, tuple(src), match(number.value, u, strains))
                for (rd, case), (strains, src) in groups.items())
    return Evidence(number, u, why, tuple(sorted(out, key=lambda e: e.text())))


def paper_evidence(runs, numbers=PAPER_NUMBERS) -> tuple:
    """The :class:`Evidence` of every number of ``numbers`` (:func:`paper_numbers`) from
    ``runs``."""
    return tuple(evidence(n, runs) for n in numbers)


def table1_by_reading(items) -> list[tuple[Reading, dict]]:
    """Table 1 by reading: [(reading with tau and s unset, {row index of PAPER_TABLE1:
    ReadingEvidence})], from the Evidence ``items`` of :func:`paper_evidence`, the readings
    that reproduce most rows first (then by label). A reading's runs of several cases (scene
    names) at one setting are kept apart only by the case of the first."""
    table1 = [e for e in items if e.number.tau is not None]
    by = {}
    for i, ev in enumerate(table1):
        for re_ in ev.readings:
            key = dataclasses.replace(re_.reading, tau=None, s=None)
            by.setdefault(key, {}).setdefault(i, re_)
    score = {k: sum(1 for r in v.values() if r.match.verdict == "reproduced") for k, v in by.items()}
    return sorted(by.items(), key=lambda kv: (-score[kv[0]], kv[0].label()))


TABLE1_WHOLE = "Table 1 as a whole: all ten values by one reading of the relaxation"


def table1_whole_claim(items) -> dict | None:
    """The claims row of Table 1 as one measurement: a single reading of the paper's relaxation
    must give all ten printed values (and so the trend with tau and s); each value's own row may
    be reproduced by a different reading. Agrees when one reading reproduces every value at
    every seed; else the readings run, the most values first (None without a Table 1 run)."""
    by = table1_by_reading(items)
    if not by:
        return None
    n_rows = len(PAPER_TABLE1)

    def count(cells):
        return [i + 1 for i, c in sorted(cells.items()) if c.match.verdict == "reproduced"]
    full = [(rd, cells) for rd, cells in by if len(count(cells)) == n_rows]
    best_rd, best = by[0]
    words = "; ".join(f"{rd.label()}: {len(count(c))} of {len(c)} run (rows "
                      f"{', '.join(map(str, count(c))) or 'none'})" for rd, c in by)
    return claim_row(
        TABLE1_WHOLE, "7, 8, 9, 9, 10 % (tau); 8, 9, 8, 9, 9 % (s)", None,
        f"best: {best_rd.label()}, {len(count(best))} of {n_rows} values", "seeds as error bar",
        "agrees" if full else "differs",
        "one reading must reproduce every printed value (each +- its resolution) at every seed",
        ("reproduced by: " + full[0][0].label()) if full else f"not reproduced by any of: {words}")
