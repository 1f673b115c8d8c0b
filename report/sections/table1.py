"""Section 6 of the report: the rerun of the paper's Table 1 and what its numbers correspond to,
rendered from :class:`validation.paper.table1.Table1Run` and :class:`validation.paper.table1.Table1Comparison`."""
from __future__ import annotations

from validation.paper.table1 import TABLE1_EVENTS

from ..format import EVENT_TITLES, event_cell, pct, table


def table1_markdown(grid, references) -> list[str]:
    """The rerun of the paper's Table 1: ``grid`` the steepest-descent runs (tol_rel = tau, step
    size s, the paper's pushes), ``references`` the converged default (newton, tol_abs 1e-9), which
    depends on neither tau nor s."""
    rows = []
    for r in grid:
        head = [f"{r.tau:g}", f"{r.s:g}", pct(r.paper, 0) if r.paper is not None else "—"]
        if not r.ok:
            rows.append(head + [r.error] + ["—"] * 5)
            continue
        rows.append(head + [f"{pct(r.push, 1)}",
                            "not within the run" if r.first_push_gone is None else pct(r.first_push_gone, 0)]
                    + [event_cell(r.event(e)) for e in TABLE1_EVENTS]
                    + [f"{r.capped} of {r.n_steps}"])
    out = table(("τ (tol_rel)", "s (R)", "paper ε_c", "push", "first push without the vacancy",
                 "sd: split", "sd: vanish", "sd: instability", "relaxations at the iteration cap"), rows)
    out += ["", "Converged default beside it (newton, tol_abs = 1e-9 E R; it depends on neither τ nor s):", ""]
    ref_rows = []
    for r in references:
        if not r.ok:
            ref_rows.append([r.label, "—", r.error, "—", "—", "—"])
            continue
        ref_rows.append([r.label, pct(r.push, 1),
                         "not within the run" if r.first_push_gone is None else pct(r.first_push_gone, 1)]
                        + [event_cell(r.event(e)) for e in TABLE1_EVENTS])
    out += table(("newton run", "push", "first push without the vacancy", "split", "vanish", "instability"),
                 ref_rows)
    return out


def table1_explanation(c) -> list[str]:
    """One paragraph from the :class:`validation.paper.table1.Table1Comparison` ``c``."""
    lines = []
    if not c.n_points:
        lines.append("No steepest-descent run of the grid finished, so the paper's Table 1 cannot be "
                     "matched yet." + (f" First failure (τ = {c.failed[0][0]:g}, s = {c.failed[0][1]:g}): "
                                       f"`{c.failed[0][2]}`." if c.failed else ""))
    else:
        lines.append(f"The paper's observable is read as the first push (of {pct(c.push, 0)}) after which the "
                     f"vacancy is gone: it equals the paper's value at {c.n_same_push} of {c.n_points} grid points.")
        if c.closest:
            lines.append(f"Of the bisected events, the paper's ε_c lies closest to the steepest-descent "
                         f"**{EVENT_TITLES[c.closest]}** (mean |Δ| = {100 * c.deviations[c.closest]:.2f} percentage "
                         "points; " + ", ".join(f"{EVENT_TITLES[e]}: {100 * v:.2f}" for e, v in c.deviations.items()
                                                if e != c.closest) + ").")
        for sp in c.spans:
            lines.append(f"The steepest-descent {sp.event} strain spans {pct(sp.low, 3)} to {pct(sp.high, 3)} over "
                         f"the grid (spread {100 * sp.spread:.3f} percentage points, brackets {100 * sp.width:.3f} "
                         f"wide): it {'moves' if sp.moves else 'does not move'} with τ and s"
                         + ("." if sp.moves else ", unlike the paper's 7 % to 10 %."))
        if c.failed:
            lines.append(f"{len(c.failed)} grid point(s) failed and are listed as such above.")
    for ref in c.references:
        text = (f"Newton ({ref.label}) splits the vacancy at {event_cell(ref.split)} and the dislocations "
                f"vanish at {event_cell(ref.vanish)}")
        if ref.closer_to_six:
            text += f"; of the two, the {ref.closer_to_six} is closer to the text's \"about 6 %\""
        lines.append(text + ".")
        for e, (lo, hi) in ref.differences.items():
            lines.append(f"Steepest descent minus this newton run, {e}: {100 * lo:+.3f} to "
                         f"{100 * hi:+.3f} percentage points.")
    lines.append("The paper's table lists its s column with five rows for three values (0.001 and 0.005 "
                 "appear twice, with 9 %/9 % and 8 %/9 %); the rerun uses the three distinct values and "
                 "the first eps_c of each.")
    return [" ".join(lines)]
