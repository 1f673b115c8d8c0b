"""The paper's numbers under every reading of its relaxation that was run, rendered from
:class:`validation.paper.evidence.Evidence`: Table 1 by reading (one row per reading, one column
per printed value) and each paper case by reading, the jitter seeds as the error bar."""
from __future__ import annotations

from validation.paper.evidence import table1_by_reading
from validation.paper.readings import PAPER_TABLE1

from ..format import table


def strains_cell(m) -> str:
    """A reading's events over its seeds (validation.paper.readings.Match): "7 %" when every
    seed gives one strain, "7-8 %" for a spread, "not seen" / "k not seen" for seeds without the
    event, and the count of seeds within the paper's value, e.g. "7 % (8/8)"."""
    seen = [e for e in m.events if e is not None]
    n = len(m.events)
    if not seen:
        rng = "not seen"
    elif min(seen) == max(seen):
        rng = f"{100 * seen[0]:.4g} %"
    else:
        rng = f"{100 * min(seen):.4g}-{100 * max(seen):.4g} %"
    if seen and len(seen) < n:
        rng += f", {n - len(seen)} not seen"
    mark = " ✓" if m.verdict == "reproduced" else ""
    return f"{rng} ({m.n_within}/{n}){mark}"


def table1_readings_markdown(items) -> list[str]:
    """Table 1 by reading: rows = the readings run (the most rows reproduced first), columns =
    Table 1's ten printed values (tau, s: eps_c +- its resolution); a cell is the reading's
    fission strain over its seeds, "(k/n)" seeds within the value, ✓ when all are."""
    t1 = [e for e in items if e.number.tau is not None]
    if not t1:
        return ["No Table 1 scan is committed."]
    head = ["reading (seeds)"] + [f"τ {tau:g}, s {s:g}: {100 * v:g} %" for tau, s, v in PAPER_TABLE1]
    rows = []
    for rd, cells in table1_by_reading(items):
        n_rep = sum(1 for c in cells.values() if c.match.verdict == "reproduced")
        seeds = sorted({len(c.match.events) for c in cells.values()})
        rows.append([f"{rd.label()} ({'/'.join(map(str, seeds))})"]
                    + [strains_cell(cells[i].match) if i in cells else "—" for i in range(len(t1))]
                    + [f"{n_rep} of {len(cells)}"])
    u, why = t1[0].u, t1[0].why
    return ([f"Each value read as ± {100 * u:g} % ({why}); the fission strain (first push at "
             "which a dislocation has left the vacancy), over the jitter seeds of each reading.", ""]
            + table(head + ["printed values reproduced"], rows))


def cases_readings_markdown(items) -> list[str]:
    """Each of the paper's case numbers (not Table 1) by reading: its resolution, then one row
    per reading and case run: sources, the strain over the seeds, the verdict."""
    out = []
    for ev in items:
        if ev.number.tau is not None:
            continue
        out += [f"**{ev.number.label}**: paper {ev.resolution_text()}; verdict **{ev.verdict}**.", ""]
        if not ev.readings:
            out += ["No run of this case.", ""]
            continue
        shown = [e for e in ev.readings if _paper_setting(e.reading)]
        rows = [[e.reading.label(), e.case, ", ".join(e.sources), strains_cell(e.match),
                 e.match.verdict] for e in shown]
        out += table(("reading", "case (scene)", "runs", "fission strain (seeds within)",
                      "verdict"), rows) + [""]
        rest = [e for e in ev.readings if not _paper_setting(e.reading)]
        if rest:
            n_rep = sum(1 for e in rest if e.match.verdict == "reproduced")
            out += [f"And {len(rest)} steepest-descent readings at Table 1's other (τ, s) "
                    f"({n_rep} of them reproduce it): see Table 1 by reading.", ""]
    return out


def _paper_setting(rd) -> bool:
    """Whether a reading is not steepest descent or runs at the paper's stated tau = s = 0.001."""
    return rd.tau is None or (abs(rd.tau - 0.001) < 1e-12 and abs(rd.s - 0.001) < 1e-12)
