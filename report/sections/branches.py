"""The report's branch section as Markdown: the located special points beside the bisected brackets,
every classified point of each diagram, the size series, the square-root fits at the folds and
whether each diagram closes. Pure functions of validation.branches records (Branches,
BracketCheck), text only here."""
from __future__ import annotations

from validation.branches.checks import index_changes, unexplained

from ..format import pct, table, value_err

POINT_TITLES = {"fold_stable": "fold (stable path)", "pitchfork": "pitchfork",
                "fold_symmetric": "fold (symmetric branch)"}


def distinct(record):
    """The located points of ``record`` that differ (kind, strain to 1e-9, index change), with
    the number of branches each lies on: [(point, count)] in order."""
    seen = {}
    for p in record.branch_points:
        key = p.identity
        if key in seen:
            seen[key][1] += 1
        else:
            seen[key] = [p, 1]
    return [tuple(v) for v in seen.values()]


def scaling_cell(sc) -> str:
    """The fitted slope of log lambda at a fold with its window, or why there is none."""
    if sc is None:
        return "—"
    if sc.slope is None:
        return (f"no smooth window (a contact at overlap {sc.nearest_overlap:.1g} R; "
                f"{sc.dropped} samples not smooth)")
    note = "" if sc.smooth else (f"; {sc.dropped} farther samples dropped (contact not smooth "
                                 f"beyond ε_c − ε = {sc.switch_distance:.1g}, nearest overlap "
                                 f"{sc.nearest_overlap:.1g} R)")
    blind = "" if sc.smooth or sc.slope_all is None else (
        f"; over all {sc.n_all} samples {value_err(sc.slope_all, sc.error_all)}")
    return f"{value_err(sc.slope, sc.error)} ({sc.n_points} points{note}{blind})"


def branch_points_table(checks) -> list[str]:
    """The named special points of every scene beside the bisected brackets
    (validation.paper.branch_claims BracketChecks): value (%, 7 digits), error and residual of the
    located point, the bracket and the verdict validation gave."""
    rows = []
    for c in checks:
        if c.value is None:
            if c.point == "fold_stable":
                rows.append([c.scene, POINT_TITLES[c.point], "none", "—", "—",
                             "—" if c.bracket is None else f"{c.event} [{100 * c.bracket[0]:.5f}, "
                             f"{100 * c.bracket[1]:.5f}] %", c.note])
            continue
        inside = {True: "inside", False: f"outside: {c.note}", None: c.note}[c.inside]
        rows.append([c.scene, POINT_TITLES.get(c.point, c.point), f"{100 * c.value:.7f} %",
                     f"{100 * c.error:.1g} %", f"{c.residual:.1g}",
                     "—" if c.bracket is None else f"{c.event} [{100 * c.bracket[0]:.5f}, "
                     f"{100 * c.bracket[1]:.5f}] %", inside])
    return table(("scene", "point", "strain", "error", "residual (E R)", "bisected bracket",
                  "inside?"), rows)


def _contact(p) -> str:
    sw = p.contact_switch
    if sw is None:
        return "—"
    text = "switch" if sw.switched else "none"
    if p.corner:
        text += " (corner)"
    if sw.nearest is not None:
        text += f"; nearest {sw.nearest_gap:+.1g} R"
    return text


def diagram_table(record) -> list[str]:
    """Every distinct located point of one scene's diagram: strain, kind, the symmetries it
    breaks, criticality (with the normal form's check against the tines), Morse index before and
    after, the branches it lies on and the tines continued from it, contact switch, and where its
    null vector lives."""
    rows = []
    for p, n in sorted(distinct(record), key=lambda t: t[0].value):
        nf = p.normal_form
        crit = p.criticality or "—"
        if nf is not None and nf.agrees is not None:
            crit += " (tines agree)" if nf.agrees else " (tines disagree)"
        loc = p.localisation
        rows.append([f"{100 * p.value:.5f} %", p.kind, ", ".join(p.broken_symmetry) or "—", crit,
                     f"{p.morse_index[0]} → {p.morse_index[1]}", str(n), str(p.tines) if p.tines
                     else "—", _contact(p),
                     "—" if loc is None else f"{loc.participation_ratio:.2f}",
                     "—" if loc is None else f"{loc.mean_distance:.1f} / {loc.box_mean_distance:.1f}",
                     ("—" if p.error is None else f"{100 * p.error:.0e} %")
                     + ("" if p.converged else " (not converged)")])
    return table(("strain", "kind", "breaks", "criticality", "Morse index", "on branches",
                  "tines", "contacts", "participation", "mean distance / uniform (R)", "error"),
                 rows)


def closure_line(name, record) -> str:
    """Whether the diagram of ``record`` closes: every index change located, the protocol's
    minima on a tine."""
    changes = index_changes(record)
    missing = unexplained(record)
    text = (f"{name}: {len(changes)} changes of the Morse index along {len(record.branches)} "
            f"continued branches, {len(changes) - len(missing)} of them located special points")
    if missing:
        text += " (not located: " + ", ".join(f"branch {c.branch} in [{pct(min(c.lo, c.hi), 4)}, "
                                             f"{pct(max(c.lo, c.hi), 4)}]" for c in missing) + ")"
    win = record.closure_window
    if win is not None:
        where = (f"between the pitchfork ({pct(win[0], 4)}) and the path's next fold or the end of "
                 f"the tines' stable parts ({pct(win[1], 4)})")
        if record.closure is not None:
            text += f"; the protocol's minima {where} lie on a tine to {record.closure:.1g} R"
        elif not record.closure_missed:
            text += f"; no protocol minimum lies {where}"
    if record.closure_missed:
        text += f" ({record.closure_missed} of them on no continued tine)"
    return text + "."


def symmetric_points(record) -> str:
    """The located points of the fully symmetric branch in order: "P" a pitchfork, "F" a fold,
    "B" another branch point, with its strain (%) and, for a pitchfork, the symmetry it breaks
    (x, y, or xy when both mirrors)."""
    k = next((i for i, b in enumerate(record.branches) if b.symmetric), None)
    if k is None:
        return "—"
    short = {"x-mirror": "x", "y-mirror": "y", "half-turn": "r"}
    out = []
    for p in sorted((p for p in record.branch_points if p.branch == k), key=lambda p: p.value):
        tag = {"pitchfork": "P", "fold": "F"}.get(p.kind, "B")
        broken = "".join(short.get(b, "?") for b in p.broken_symmetry if b != "half-turn") or (
            "r" if p.broken_symmetry else "")
        out.append(f"{tag}{'(' + broken + ')' if broken else ''} {100 * p.value:.3f}")
    return ", ".join(out)


def size_branches_table(sizes) -> list[str]:
    """The size series' named points, symmetries, every located point of the symmetric branch and
    the fold fits: ``sizes`` = {m: Branches} in size order."""
    rows = []
    for m, r in sizes.items():
        pf = next((p for p in r.branch_points if p.kind == "pitchfork"
                   and r.pitchfork is not None and p.value == r.pitchfork.value), None)
        rows.append([f"m = {m}", f"{r.m} × {r.m - 1}", ", ".join(r.symmetry) or "none"]
                    + [pct(None if r.point(k) is None else r.point(k).value, 4) for k in POINT_TITLES]
                    + ["—" if pf is None else (pf.criticality or "—"), symmetric_points(r),
                       scaling_cell(r.fold_scaling)])
    return table(("size", "m × n", "symmetries", *POINT_TITLES.values(), "pitchfork is",
                  "the symmetric branch's points (%; P pitchfork breaking x, y or both, F fold)",
                  "slope of log λ at fold_stable (1/2 at a smooth fold)"), rows)
