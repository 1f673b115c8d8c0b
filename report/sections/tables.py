"""The report's tables (pure: analysis results and records in, Markdown lines out): the events
of each scene, the jitter seeds, the size series, the energy fits, the parameters of every scene
and the run times (the headline is report.sections.headline).

Results are validation.analysis.records.SceneAnalysis records keyed by a report label; a result that
failed is an AnalysisError and shows as such where its numbers would be.
"""
from __future__ import annotations

from validation.failure import ok

from validation.vocabulary import EVENTS

from ..format import event_cell, pct, table, value_err


# -- tables of events -----------------------------------------------------------------------------
def scene_label(result) -> str:
    """``'one-point, m = 20, n = 19, alpha = 2.5'`` from a result's scene."""
    s = result.scene
    return f"{s['name']}, m = {s['m']}, n = {s['n']}, alpha = {s['alpha']:g}"


def events_row(label: str, r) -> list[str]:
    """One row of the events table (label, size, the four events, energy drop, rows before ->
    after, all minima)."""
    if not ok(r):
        err = "not computed" if r is None else f"failed: {r.error}"
        return [label, "—"] + [err] + ["—"] * 6
    s = r.scene
    drop = r.energy_drop
    drop_s = "—" if drop is None else f"{drop:.5g} (exact difference)"
    return [label, f"{s['m']} × {s['n']}"] + [event_cell(r.event_value(e)) for e in EVENTS] + [
        drop_s, f"{r.rows_before} → {r.rows_after}",
        "yes" if r.all_minima else "NO"]


EVENTS_HEADER = ("case", "m × n", "symmetry lost", "split", "vanish", "instability",
                 "energy drop (E R²)", "rows", "all minima")


def events_table(items) -> list[str]:
    """Events table of ``items`` = [(label, result or None), ...]."""
    return table(EVENTS_HEADER, [events_row(lab, r) for lab, r in items])


def seed_table(items) -> list[str]:
    """The critical strains of each case over its jitter seeds: ``items`` = [(case, {seed:
    result})]. Per case and event (split, vanish) the distinct values (to 0.001 %) with the
    seeds that gave them, so a case with two branches shows both."""
    rows = []
    for case, by_seed in items:
        done = {sd: r for sd, r in sorted(by_seed.items()) if ok(r)}
        if not done:
            continue
        cells = []
        for key in ("split", "vanish"):
            groups = {}
            for sd, r in done.items():
                ev = r.event_value(key)
                groups.setdefault("not seen" if ev is None else pct(ev.value), []).append(sd)
            cells.append("; ".join(f"{v} (seeds {', '.join(map(str, sds))})" if len(groups) > 1
                                   else f"{v} (all)" for v, sds in groups.items()))
        rows.append([case, str(len(done))] + cells)
    return table(("case", "seeds", "split", "vanish"), rows)


def size_scaling_table(items) -> list[str]:
    """How the critical strains scale with size: ``items`` = [(label, result, Layering)] (see
    :mod:`validation.layering.geometry`): the split and vanish strains, the piston displacement at the
    vanishing eps_vanish H0 (R), eps_rows = sqrt(3) R / H0 and their ratio."""
    rows = []
    for label, r, lay in items:
        if not ok(r):
            continue
        s = r.scene
        rows.append([label, f"{s['m']} × {s['n']}", event_cell(r.eps_split),
                     event_cell(r.eps_vanish),
                     "—" if lay.displacement is None else f"{lay.displacement:.3f} ± {lay.displacement_err:.3f}",
                     pct(lay.eps_rows, 3) + " (exact)",
                     "—" if lay.ratio is None else f"{lay.ratio:.3f} ± {lay.ratio_err:.3f}"])
    return table(("case", "m × n", "split", "vanish", "ε_vanish H0 (R)", "ε_rows = √3 R / H0",
                  "ε_vanish / ε_rows"), rows)


def fits_table(r) -> list[str]:
    """The two quadratic fits E = a eps^2 + b eps + c of a result, with errors."""
    f = r.fits if r else None
    if not f:
        return ["No fits: a branch has fewer than 4 recorded points (or no vanishing)."]
    rows = []
    for k in ("before", "after"):
        b = f[k]
        rows.append([k, value_err(b["a"], b["a_err"]), value_err(b["b"], b["b_err"]),
                     value_err(b["c"], b["c_err"]), b["n"], f"{b['rms']:.2g}"])
    out = table(("branch", "a (E R²)", "b (E R²)", "c (E R²)", "points", "rms residual (E R²)"), rows)
    out += ["", f"Rigidity ratio a_after / a_before = {value_err(f['rigidity_ratio'], f['rigidity_ratio_err'])}; "
                f"gap of the two fits at eps = {pct(f['eps_event'])} = "
                f"{value_err(f['gap'], f['gap_err'], 'E R²')}."]
    return out



def parameters_table(items) -> list[str]:
    """Per scene: its parameters and tolerances. ``items`` = [(label, result or None), ...]."""
    rows = []
    for label, r in items:
        if r is None or r.scene is None:
            rows.append([label] + ["—"] * 10)
            continue
        s = r.scene
        vac = ", ".join(f"({k},{j})" for k, j in s["vacancies"]) or "none"
        tol = (f"abs {s['tol_abs']:g}" if s["tol_abs"] is not None else "") + \
              (f" rel {s['tol_rel']:g}" if s["tol_rel"] is not None else "")
        rows.append([label, f"{s['m']} × {s['n']}", f"{s['alpha']:g}", vac,
                     s["minimizer"] + (f" (s = {s['step_size']:g})" if s["minimizer"] == "sd" else ""),
                     tol.strip(), f"{s['strain_step']:g}",
                     f"{s['stop']} ({s['stop_after']} steps), max {s['strain_max']:g}",
                     f"{s['jitter']:g} R, seed {s['seed']}",
                     f"{r.resolution if ok(r) else 1e-4:g}", f"`{r.scene_key}`"])
    return table(("case", "m × n", "alpha", "vacancies (k, j)", "minimizer", "force tolerance (E R)",
                  "strain step", "stop rule", "jitter", "bisection resolution", "scene key"), rows)


def timing_markdown(items, machine: dict, wall_s: float, n_computed: int) -> str:
    """TIMING.md: per-scene compute time (from each result's own record), machine, build wall
    time. Kept out of REPORT.md so that the report itself does not change between builds."""
    rows = []
    total = 0.0
    for label, r in items:
        if not ok(r) or r.timing is None:
            rows.append([label, "—", "—", "—", "—", "—"])
            continue
        t = r.timing
        total += t.total_s
        rows.append([label, t.n_steps, f"{t.run_s:.1f}", f"{t.describe_s:.1f}",
                     f"{t.critical_s:.1f}", f"{t.total_s:.1f}"])
    lines = ["# Run times of the report's scenes", "",
             f"Build wall time {wall_s:.1f} s; {n_computed} scene(s) computed in this build, the rest "
             f"read from the cache. Sum of the scenes' own compute times: {total:.1f} s (single core each).",
             ""]
    lines += table(("case", "steps", "sweep (s)", "topology (s)", "bisection (s)", "total (s)"), rows)
    lines += ["", "Machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()), ""]
    return "\n".join(lines)
