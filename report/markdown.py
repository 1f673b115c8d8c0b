"""The report's text: pure builders that turn analysis results into Markdown (no file I/O, no
plotting), and the few small readouts of the per-step data that the text and the figures share.

Inputs are :func:`validation.analysis.analyse_scene` dicts ("results"), keyed by a report label
(``"one-point"``, ``"size-m24"``, ``"table1-tau0.001-s0.001"``, ...). Strains are fractions in the
data and printed in percent; every printed strain carries its bisection bracket, every fitted
number its one-standard-error, every count the word "exact". Energies are in E R^2 (sim units).
"""
from __future__ import annotations

import math
import re

import numpy as np

#: Order and names of the bracketed events (validation.critical).
EVENTS = ("symmetry_break", "split", "vanish", "instability")
EVENT_TITLES = {"symmetry_break": "mirror symmetry lost", "split": "split (fission)",
                "vanish": "vanish (rows drop)", "instability": "instability (jump)"}
#: Headline-table columns (validation.claims.COLUMNS).
COLUMNS = ("claim", "paper", "theory", "suite", "bracket_or_error", "verdict", "reason")
#: Largest jump (units of R) of a dislocation between two recorded steps that still counts as the
#: same dislocation when glide paths are traced: glide moves one per push by about one bond (2 R).
GLIDE_MAX_JUMP = 4.5
#: A traced dislocation counts as gliding when its end points are this far apart (R): half a bond.
MIN_GLIDE_LENGTH = 1.0
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


# -- formatting ---------------------------------------------------------------------------------
def pct(value, digits: int = 3) -> str:
    """A strain (fraction) in percent: ``pct(0.0588) -> '5.880 %'``; None -> '—'.

    >>> pct(0.05884375), pct(None)
    ('5.884 %', '—')
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{100.0 * value:.{digits}f} %"


def bracket(ev, digits: int = 3) -> str:
    """The bisection bracket of an event in percent, ``'[5.881, 5.888] %'``; None -> 'not seen'.

    >>> bracket({"value": 0.0588, "bracket": [0.05881, 0.05888]})
    '[5.881, 5.888] %'
    """
    if not ev:
        return "not seen"
    lo, hi = ev["bracket"]
    return f"[{100 * lo:.{digits}f}, {100 * hi:.{digits}f}] %"


def event_cell(ev, digits: int = 3) -> str:
    """Value and bracket of an event in one cell: ``'5.884 % [5.881, 5.888]'``."""
    if not ev:
        return "not seen"
    lo, hi = ev["bracket"]
    return f"{100 * ev['value']:.{digits}f} % [{100 * lo:.{digits}f}, {100 * hi:.{digits}f}]"


def value_err(value, err, unit: str = "", digits: int = 4) -> str:
    """``'1.4158 ± 0.0127'`` (with a unit when given); None -> '—'."""
    if value is None:
        return "—"
    u = f" {unit}" if unit else ""
    if err is None:
        return f"{value:.{digits}g}{u} (no error estimate)"
    return f"{value:.{digits}g} ± {err:.2g}{u}"


def cell(v) -> str:
    """A table cell: None -> '—', pipes escaped, newlines removed."""
    if v is None:
        return "—"
    return str(v).replace("|", "\\|").replace("\n", " ")


def numbers_in(text: str) -> list[float]:
    """Every decimal number in ``text`` (the headline-table check reads cells with it).

    >>> numbers_in("5.884 % [5.881, 5.888] %")
    [5.884, 5.881, 5.888]
    """
    return [float(t) for t in _NUMBER.findall(str(text))]


def table(header, rows) -> list[str]:
    """A Markdown pipe table (lines)."""
    out = ["| " + " | ".join(cell(h) for h in header) + " |",
           "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return out


def image(path: str, caption: str) -> list[str]:
    """An image line and its caption paragraph (caption starts with the figure's name)."""
    alt = caption.replace("*", "").replace("[", "(").replace("]", ")")
    return [f"![{alt}]({path})", "", f"*{caption}*", ""]


# -- readouts of the per-step data ---------------------------------------------------------------
def glide_tracks(steps, max_jump: float = GLIDE_MAX_JUMP, upto_strain: float | None = None,
                 min_length: float = MIN_GLIDE_LENGTH):
    """Paths of the dislocations with a non-zero Burgers vector, followed from step to step with
    :func:`validation.defects.track_dislocations` (same-sign Burgers vector, jumps <= ``max_jump``
    R), up to strain ``upto_strain``. Returns a list of tracks, each a list of dicts {step,
    strain, x, y, angle_deg} (positions in R, angle of b from +x in degrees); only tracks whose
    end points are at least ``min_length`` R apart (a glide, not a core breathing in place)."""
    from validation.defects import Dislocation, track_dislocations

    def objs(s):
        out = []
        for d in s.get("dislocations") or []:
            if not d.get("b"):
                continue
            b = np.asarray(d["burgers"], float)
            out.append(Dislocation(0, 0, np.asarray(d["position"], float), b, float(d["b"]),
                                   math.radians(d["angle_deg"] or 0.0), b / d["b"]))
        return out

    tracks, open_ = [], []          # open_: (track index, Dislocation) alive at the previous step
    prev = []
    for s in steps:
        if upto_strain is not None and s["strain"] > upto_strain + 1e-12:
            break
        cur = objs(s)
        pairs = dict(track_dislocations(prev, cur, max_jump, same_burgers=True)) if prev and cur else {}
        new_open = [None] * len(cur)
        for ip, ic in pairs.items():
            new_open[ic] = open_[ip]
        for ic, d in enumerate(cur):
            if new_open[ic] is None:
                tracks.append([])
                new_open[ic] = len(tracks) - 1
            tracks[new_open[ic]].append(dict(step=s["step"], strain=s["strain"],
                                             x=float(d.position_2[0]), y=float(d.position_2[1]),
                                             angle_deg=math.degrees(d.angle)))
        prev, open_ = cur, new_open
    return [t for t in tracks
            if len(t) >= 2 and math.hypot(t[-1]["x"] - t[0]["x"], t[-1]["y"] - t[0]["y"]) >= min_length]


def line_angle(dx: float, dy: float) -> float:
    """Angle of the line through (dx, dy) with the x axis, folded into [0, 90] degrees.

    >>> round(line_angle(-1.0, -3 ** 0.5), 6), round(line_angle(1.0, -3 ** 0.5), 6)
    (60.0, 60.0)
    """
    a = math.degrees(math.atan2(dy, dx)) % 180.0
    return min(a, 180.0 - a)


def glide_summary(tracks) -> dict | None:
    """Direction of the glide: the line angle (deg, [0, 90]) of each track's displacement from its
    first to its last point, and of each Burgers vector along the tracks; mean and standard
    deviation over tracks. None without tracks."""
    if not tracks:
        return None
    move = [line_angle(t[-1]["x"] - t[0]["x"], t[-1]["y"] - t[0]["y"]) for t in tracks]
    burg = [line_angle(math.cos(math.radians(p["angle_deg"])), math.sin(math.radians(p["angle_deg"])))
            for t in tracks for p in t]
    length = [math.hypot(t[-1]["x"] - t[0]["x"], t[-1]["y"] - t[0]["y"]) for t in tracks]
    return dict(n_tracks=len(tracks), move_mean=float(np.mean(move)),
                move_std=float(np.std(move)), burgers_mean=float(np.mean(burg)),
                burgers_std=float(np.std(burg)), max_length=float(max(length)))


def energy_drops(steps) -> list[tuple[float, float, float]]:
    """Where the energy falls between consecutive recorded steps while the piston goes down:
    (strain before, strain after, drop in E R^2) for each such pair of steps."""
    out = []
    for a, b in zip(steps, steps[1:]):
        if b["energy"] < a["energy"]:
            out.append((a["strain"], b["strain"], a["energy"] - b["energy"]))
    return out


# -- the headline table ------------------------------------------------------------------------
def fallback_claims_table(results: dict, main_m: int = 20) -> list[dict]:
    """FALLBACK for ``validation.claims.claims_table`` (used only if that module cannot be
    imported): the strain claims of the paper against the suite's split events, verdict
    "agrees" when within 10 % of the paper's value."""
    paper = (("one-point", 0.06), ("two-point", 0.048), ("three-point", 0.048),
             ("two-vacancies", 0.04), ("stiff-one-point", 0.10))
    rows = []
    for name, p in paper:
        r = next((x for x in results.values() if x and "scene" in x and x["scene"]["name"] == name
                  and x["scene"]["minimizer"] != "sd" and x["scene"]["m"] in (main_m, main_m + 2)
                  and x["scene"].get("seed", 0) == 0), None)
        ev = None if r is None else r.get("eps_split")
        verdict = ("not computed" if r is None else
                   "agrees" if ev and abs(ev["value"] - p) <= 0.1 * p else "differs")
        rows.append(dict(claim=f"eps_c, {name}", paper=f"~{100 * p:g} %", theory=None,
                         suite=None if not ev else pct(ev["value"]), bracket_or_error=bracket(ev),
                         verdict=verdict, reason="fallback table: split event within 10 % "
                                                 "of the paper's value"))
    return rows


def headline_markdown(rows, note: str | None = None) -> list[str]:
    """The headline table from claim rows (dicts with the keys of ``COLUMNS``); generic over rows."""
    header = ("claim", "paper", "theory", "this suite", "bracket or error", "verdict", "reason")
    body = [[r.get(k) for k in COLUMNS] for r in rows]
    out = table(header, body)
    counts = {}
    for r in rows:
        counts[r.get("verdict")] = counts.get(r.get("verdict"), 0) + 1
    summary = ", ".join(f"{v}: {n}" for v, n in sorted(counts.items(), key=lambda t: str(t[0])))
    out += ["", f"Verdicts ({len(rows)} rows) — {summary}."]
    if note:
        out += ["", note]
    return out


# -- tables of events -----------------------------------------------------------------------------
def scene_label(result) -> str:
    """``'one-point, m = 20, n = 19, alpha = 2.5'`` from a result's scene."""
    s = result["scene"]
    return f"{s['name']}, m = {s['m']}, n = {s['n']}, alpha = {s['alpha']:g}"


def events_row(label: str, r) -> list[str]:
    """One row of the events table (label, size, the four events, lambda^2 extrapolation, energy
    drop, rows before -> after, all minima)."""
    if r is None or "error" in r:
        err = "not computed" if r is None else f"failed: {r['error']}"
        return [label, "—"] + [err] + ["—"] * 7
    s = r["scene"]
    lam = (r.get("events") or {}).get("instability_lambda2")
    lam_s = "—" if not lam else f"{100 * lam['value']:.2f} ± {100 * lam['error']:.2f} %"
    drop = r.get("energy_drop")
    drop_s = "—" if drop is None else f"{drop:.5g} (exact difference)"
    return [label, f"{s['m']} × {s['n']}"] + [event_cell(r.get(f"eps_{e}")) for e in EVENTS] + [
        lam_s, drop_s, f"{r.get('rows_before')} → {r.get('rows_after')}",
        "yes" if r.get("all_minima") else "NO"]


EVENTS_HEADER = ("case", "m × n", "symmetry lost", "split", "vanish", "instability",
                 "λ² extrapolation", "energy drop (E R²)", "rows", "all minima")


def events_table(items) -> list[str]:
    """Events table of ``items`` = [(label, result or None), ...]."""
    return table(EVENTS_HEADER, [events_row(lab, r) for lab, r in items])


def seed_table(items) -> list[str]:
    """The critical strains of each case over its jitter seeds: ``items`` = [(case, {seed:
    result})]. Per case and event (split, vanish) the distinct values (to 0.001 %) with the
    seeds that gave them, so a case with two branches shows both."""
    rows = []
    for case, by_seed in items:
        ok = {sd: r for sd, r in sorted(by_seed.items()) if r is not None and "error" not in r}
        if not ok:
            continue
        cells = []
        for key in ("eps_split", "eps_vanish"):
            groups = {}
            for sd, r in ok.items():
                ev = r.get(key)
                groups.setdefault("not seen" if ev is None else pct(ev["value"]), []).append(sd)
            cells.append("; ".join(f"{v} (seeds {', '.join(map(str, sds))})" if len(groups) > 1
                                   else f"{v} (all)" for v, sds in groups.items()))
        rows.append([case, str(len(ok))] + cells)
    return table(("case", "seeds", "split", "vanish"), rows)


def size_scaling_table(items) -> list[str]:
    """How the critical strains scale with size: per result (``items`` = [(label, result)]) the
    split and vanish strains, the piston displacement at the vanishing eps_vanish H0 (R), and
    eps_rows = sqrt(3) R / H0, the strain at which n - 1 stress-free rows fit the box
    (H0 - H_{n-1} = sqrt(3) R), with their ratio. A size-independent critical strain keeps the
    first columns constant; a geometric (layering) one keeps the ratio constant."""
    rows = []
    for label, r in items:
        if r is None or "error" in r:
            continue
        s = r["scene"]
        H0 = 2.0 * s["R"] + (s["n"] - 1) * math.sqrt(3.0) * s["R"]
        e_rows = math.sqrt(3.0) * s["R"] / H0
        sp, va = r.get("eps_split"), r.get("eps_vanish")
        rows.append([label, f"{s['m']} × {s['n']}", event_cell(sp), event_cell(va),
                     "—" if not va else f"{va['value'] * H0:.3f} ± {0.5 * (va['bracket'][1] - va['bracket'][0]) * H0:.3f}",
                     pct(e_rows, 3) + " (exact)",
                     "—" if not va else f"{va['value'] / e_rows:.3f} ± {0.5 * (va['bracket'][1] - va['bracket'][0]) / e_rows:.3f}"])
    return table(("case", "m × n", "split", "vanish", "ε_vanish H0 (R)", "ε_rows = √3 R / H0",
                  "ε_vanish / ε_rows"), rows)


def fits_table(r) -> list[str]:
    """The two quadratic fits E = a eps^2 + b eps + c of a result, with errors."""
    f = r.get("fits") if r else None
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


# -- Table 1 -------------------------------------------------------------------------------------
def paper_table1_value(tau, s, paper_tau: dict, paper_s: dict):
    """The paper's eps_c for a (tau, s) point of its Table 1 (tau varied at s = 0.001, s varied at
    tau = 0.001), or None."""
    if abs(s - 0.001) < 1e-12 and tau in paper_tau:
        return paper_tau[tau]
    if abs(tau - 0.001) < 1e-12 and s in paper_s:
        return paper_s[s]
    return None


def _first_push(r):
    from validation.table1 import first_push_gone
    return first_push_gone(r)


def _capped(r):
    return sum(1 for x in r["steps"] if x.get("n_iter", 0) >= r["scene"]["max_iter"])


def table1_markdown(grid, references, paper_tau: dict, paper_s: dict) -> list[str]:
    """The rerun of the paper's Table 1. ``grid``: [(tau, s, result or None), ...] (steepest
    descent, tol_rel = tau, step size s, the paper's pushes); ``references``: [(label, result)]
    of the converged default (newton, tol_abs 1e-9), which depends on neither tau nor s."""
    rows = []
    for tau, s, r in grid:
        paper = paper_table1_value(tau, s, paper_tau, paper_s)
        head = [f"{tau:g}", f"{s:g}", pct(paper, 0) if paper is not None else "—"]
        if r is None or "error" in r:
            rows.append(head + ["not computed" if r is None else f"failed: {r['error']}"] + ["—"] * 5)
            continue
        fp = _first_push(r)
        rows.append(head + [f"{pct(r['scene']['strain_step'], 1)}",
                            "not within the run" if fp is None else pct(fp, 0)]
                    + [event_cell(r.get(f"eps_{e}")) for e in ("split", "vanish", "instability")]
                    + [f"{_capped(r)} of {len(r['steps'])}"])
    out = table(("τ (tol_rel)", "s (R)", "paper ε_c", "push", "first push without the vacancy",
                 "sd: split", "sd: vanish", "sd: instability", "relaxations at the iteration cap"), rows)
    out += ["", "Converged default beside it (newton, tol_abs = 1e-9 E R; it depends on neither τ nor s):", ""]
    ref_rows = []
    for label, r in references:
        if r is None or "error" in r:
            ref_rows.append([label, "—", "not computed" if r is None else f"failed: {r['error']}", "—", "—", "—"])
            continue
        fp = _first_push(r)
        ref_rows.append([label, pct(r["scene"]["strain_step"], 1),
                         "not within the run" if fp is None else pct(fp, 1)]
                        + [event_cell(r.get(f"eps_{e}")) for e in ("split", "vanish", "instability")])
    out += table(("newton run", "push", "first push without the vacancy", "split", "vanish", "instability"),
                 ref_rows)
    return out


def table1_explanation(grid, references, paper_tau: dict, paper_s: dict) -> list[str]:
    """Which observable and event the paper's Table-1 numbers correspond to, read from the data:
    the first push without the vacancy against the paper's whole per cent, the mean |eps_sd -
    eps_paper| of every bisected event over the grid, and how far the events move with tau, s."""
    pairs = [(paper_table1_value(t, s, paper_tau, paper_s), r) for t, s, r in grid]
    pairs = [(p, r) for p, r in pairs if p is not None and r is not None and "error" not in r]
    failed = [(t, s, r["error"]) for t, s, r in grid if r is not None and "error" in r]
    lines = []
    if not pairs:
        lines.append("No steepest-descent run of the grid finished, so the paper's Table 1 cannot be "
                     "matched yet." + (f" First failure (τ = {failed[0][0]:g}, s = {failed[0][1]:g}): "
                                       f"`{failed[0][2]}`." if failed else ""))
    else:
        fp = [(_first_push(r), p, r["scene"]["strain_step"]) for p, r in pairs]
        same = sum(1 for f, p, push in fp if f is not None and abs(f - p) <= 0.5 * push + 1e-12)
        lines.append(f"The paper's observable is read as the first push (of {pct(fp[0][2], 0)}) after which the "
                     f"vacancy is gone: it equals the paper's value at {same} of {len(fp)} grid points.")
        dev = {}
        for e in EVENTS:
            d = [abs(r[f"eps_{e}"]["value"] - p) for p, r in pairs if r.get(f"eps_{e}")]
            if len(d) == len(pairs):
                dev[e] = float(np.mean(d))
        if dev:
            best = min(dev, key=dev.get)
            lines.append(f"Of the bisected events, the paper's ε_c lies closest to the steepest-descent "
                         f"**{EVENT_TITLES[best]}** (mean |Δ| = {100 * dev[best]:.2f} percentage points; "
                         + ", ".join(f"{EVENT_TITLES[e]}: {100 * v:.2f}" for e, v in dev.items() if e != best)
                         + ").")
        for e in ("split", "vanish"):
            got = [r[f"eps_{e}"] for _, r in pairs if r.get(f"eps_{e}")]
            if not got:
                continue
            vals = [g["value"] for g in got]
            spread = max(vals) - min(vals)
            width = max(g["bracket"][1] - g["bracket"][0] for g in got)
            moves = spread > 2 * width
            lines.append(f"The steepest-descent {e} strain spans {pct(min(vals), 3)} to {pct(max(vals), 3)} over "
                         f"the grid (spread {100 * spread:.3f} percentage points, brackets {100 * width:.3f} wide): "
                         f"it {'moves' if moves else 'does not move'} with τ and s"
                         + ("." if moves else ", unlike the paper's 7 % to 10 %."))
        if failed:
            lines.append(f"{len(failed)} grid point(s) failed and are listed as such above.")
    for label, ref in references:
        if ref is None or "error" in ref:
            continue
        sp, va = ref.get("eps_split"), ref.get("eps_vanish")
        text = f"Newton ({label}) splits the vacancy at {event_cell(sp)} and the dislocations vanish at {event_cell(va)}"
        near = [(abs(ev["value"] - 0.06), name) for name, ev in (("split", sp), ("vanish", va)) if ev]
        if near:
            text += f"; of the two, the {min(near)[1]} is closer to the text's \"about 6 %\""
        lines.append(text + ".")
        for e, ev in (("split", sp), ("vanish", va)):
            d = [r[f"eps_{e}"]["value"] - ev["value"] for _, r in pairs if ev and r.get(f"eps_{e}")]
            if d:
                lines.append(f"Steepest descent minus this newton run, {e}: {100 * min(d):+.3f} to "
                             f"{100 * max(d):+.3f} percentage points.")
    lines.append("The paper's table lists its s column with five rows for three values (0.001 and 0.005 "
                 "appear twice, with 9 %/9 % and 8 %/9 %); the rerun uses the three distinct values and "
                 "the first eps_c of each.")
    return [" ".join(lines)]


# -- how it was computed -------------------------------------------------------------------------
def parameters_table(items) -> list[str]:
    """Per scene: its parameters and tolerances. ``items`` = [(label, result or None), ...]."""
    rows = []
    for label, r in items:
        if r is None or "scene" not in r:
            rows.append([label] + ["—"] * 10)
            continue
        s = r["scene"]
        vac = ", ".join(f"({k},{j})" for k, j in s["vacancies"]) or "none"
        tol = (f"abs {s['tol_abs']:g}" if s["tol_abs"] is not None else "") + \
              (f" rel {s['tol_rel']:g}" if s["tol_rel"] is not None else "")
        rows.append([label, f"{s['m']} × {s['n']}", f"{s['alpha']:g}", vac,
                     s["minimizer"] + (f" (s = {s['step_size']:g})" if s["minimizer"] == "sd" else ""),
                     tol.strip(), f"{s['strain_step']:g}",
                     f"{s['stop']} ({s['stop_after']} steps), max {s['strain_max']:g}",
                     f"{s['jitter']:g} R, seed {s['seed']}", f"{r.get('resolution', 1e-4):g}",
                     f"`{r['scene_key']}`"])
    return table(("case", "m × n", "alpha", "vacancies (k, j)", "minimizer", "force tolerance (E R)",
                  "strain step", "stop rule", "jitter", "bisection resolution", "scene key"), rows)


def timing_markdown(items, machine: dict, wall_s: float, n_computed: int) -> str:
    """TIMING.md: per-scene compute time (from each result's own record), machine, build wall
    time. Kept out of REPORT.md so that the report itself does not change between builds."""
    rows = []
    total = 0.0
    for label, r in items:
        if r is None or "timing" not in r:
            rows.append([label, "—", "—", "—", "—", "—"])
            continue
        t = r["timing"]
        total += t["total_s"]
        rows.append([label, t["n_steps"], f"{t['run_s']:.1f}", f"{t['describe_s']:.1f}",
                     f"{t['critical_s']:.1f}", f"{t['total_s']:.1f}"])
    lines = ["# Run times of the report's scenes", "",
             f"Build wall time {wall_s:.1f} s; {n_computed} scene(s) computed in this build, the rest "
             f"read from the cache. Sum of the scenes' own compute times: {total:.1f} s (single core each).",
             ""]
    lines += table(("case", "steps", "sweep (s)", "topology (s)", "bisection (s)", "total (s)"), rows)
    lines += ["", "Machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()), ""]
    return "\n".join(lines)


def demote_headings(text: str, levels: int = 1) -> str:
    """Every Markdown heading of ``text`` moved ``levels`` deeper (to embed a section).

    >>> demote_headings("## Theory\\n### A\\ntext")
    '### Theory\\n#### A\\ntext'
    """
    out = []
    for line in text.splitlines():
        if line.startswith("#"):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


# -- benchmarks (report/bench/*.json, written by `vacfrac bench`) --------------------------------
def _g(v, digits=3):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def default_setting_paragraph(entries) -> list[str]:
    """Which setting the suite uses by default and why, from the accuracy entries: Newton with
    verified minima at tol_abs = 1e-9 E R (the Scene default) lies between the measured 1e-8 and
    1e-10 rows; the cheapest other method reaching the same energy error is named with its
    time ratio, and the unverified rows' saddle counts are quoted."""
    def find(label):
        return next((e for e in entries if e.get("label") == label), None)
    lo, hi = find("newton tol_abs=1e-08 verified"), find("newton tol_abs=1e-10 verified")
    if not (lo and hi):
        return []
    err = hi.get("energy_rel_error_max")
    others = [e for e in entries if not str(e.get("label", "")).startswith("newton")
              and e.get("energy_rel_error_max") is not None and err is not None
              and e["energy_rel_error_max"] <= max(err, 1e-300) * 10]
    best = min(others, key=lambda e: e.get("wall_s_median") or math.inf) if others else None
    unverified = [e for e in entries if "verified" not in str(e.get("label", ""))
                  and (e.get("n_not_minima") or 0) > 0]
    text = (f"**Default: Newton, tol_abs = 1e-9 E R, every minimum verified** (sim.scene defaults). It sits between "
            f"the rows `newton tol_abs=1e-08 verified` ({_g(lo.get('wall_s_median'))} s, energy error "
            f"{_g(lo.get('energy_rel_error_max'))}) and `newton tol_abs=1e-10 verified` ({_g(hi.get('wall_s_median'))} s, "
            f"{_g(err)}), both on the Pareto front: tightening the force tolerance from 1e-8 to 1e-10 costs "
            f"{100 * (hi['wall_s_median'] / lo['wall_s_median'] - 1):.0f} % more time and takes the energy "
            f"error to round-off"
            + (", and ε_vanish does not move." if lo.get("eps_vanish") == hi.get("eps_vanish") else "."))
    if best is not None:
        text += (f" The fastest other method within ten times that energy error is `{best['label']}` at "
                 f"{_g(best.get('wall_s_median'))} s, {best['wall_s_median'] / hi['wall_s_median']:.0f}x slower.")
    if unverified:
        worst = max(unverified, key=lambda e: e.get("n_not_minima") or 0)
        text += (f" Without verification every minimizer leaves some of the 100 recorded states on saddles "
                 f"({min(e['n_not_minima'] for e in unverified)} to {worst['n_not_minima']} of them, e.g. "
                 f"`{worst['label']}`), which is why the default verifies.")
    return [text, ""]


#: the main sweep's run-time target (issue #3), seconds on one core
SWEEP_TARGET_S = 0.09


def bench_markdown(bench: dict) -> list[str]:
    """Section 9 from the benchmark files: {file stem: parsed JSON}. Known files (accuracy,
    sweep, scaling, peers) get their tables; any other file a list of its scalar fields. Run
    times are as recorded by the benchmark (median of its repeats, wall seconds)."""
    out = []
    acc = bench.get("accuracy")
    if isinstance(acc, dict) and isinstance(acc.get("entries"), list):
        ax = acc.get("pareto_axes") or ["wall_s_median", "energy_rel_error_max"]
        sc = acc.get("scene") or {}
        out += [f"### Accuracy against run time (`accuracy.json`)", "",
                f"One sweep of {sc.get('name', '?')}, m = {sc.get('m', '?')}, n = {sc.get('n', '?')} per setting, "
                f"errors against the reference run; {acc.get('repeat', '?')} timed repeats (median). "
                f"Pareto axes: {', '.join(ax)}.", ""]
        rows = [[e.get("label"), _g(e.get("wall_s_median")), _g(e.get("energy_rel_error_max")),
                 _g(e.get("energy_rel_error_fixed_max")), _g(e.get("position_error_max_same_branch")),
                 ("—" if e.get("eps_vanish") is None else
                  f"{pct(e['eps_vanish'], 1)} ± {100 * (e.get('eps_vanish_error') or 0):.1f}"),
                 _g(e.get("n_unconverged")), _g(e.get("n_not_minima")),
                 "yes" if e.get("pareto") else ("reference" if e.get("is_reference") else "")]
                for e in acc["entries"]]
        out += table(("setting", "run time (s)", "max rel. energy error", "rel. energy error at fixed strains",
                      "max position error, same branch (R)", "ε_vanish", "unconverged", "not minima",
                      "Pareto front"), rows) + [""]
        out += default_setting_paragraph(acc["entries"])
    sw = bench.get("sweep")
    if isinstance(sw, dict) and sw and all(isinstance(v, dict) for v in sw.values()):
        out += ["### One full sweep (`sweep.json`)", ""]
        out += table(("configuration", "run time (s)", "steps", "iterations", "force evaluations", "ε_vanish",
                      "all minima", "bit-identical repeats"),
                     [[k, _g(v.get("wall_s_median")), _g(v.get("steps")), _g(v.get("iterations")),
                       _g(v.get("force_evaluations")), pct(v.get("eps_vanish"), 1), _g(v.get("all_minima")),
                       _g(v.get("bit_identical_repeats"))] for k, v in sw.items()]) + [""]
        ver = sw.get("verify_blas_1") or {}
        if ver.get("wall_s_median") is not None:
            t = ver["wall_s_median"]
            out += [f"Target (issue #3): the verified sweep of the main scene under {SWEEP_TARGET_S:g} s "
                    f"on one core, ten times faster than LAMMPS FIRE's ~0.9 s: {_g(t)} s, "
                    f"{'met' if t < SWEEP_TARGET_S and ver.get('all_minima') else 'not met'}.", ""]
    scl = bench.get("scaling")
    if isinstance(scl, dict) and isinstance(scl.get("rows"), list):
        out += ["### Scaling with the number of particles (`scaling.json`)", ""]
        rows = []
        for r in scl["rows"]:
            rel = r.get("relax") or {}
            rows.append([_g(r.get("N")), _g(r.get("force_eval_s")), _g(r.get("cell_list_s"))]
                        + [f"{_g((rel.get(k) or {}).get('wall_s'))} ({_g((rel.get(k) or {}).get('n_iter'))} it.)"
                           for k in ("fire", "newton")])
        out += table(("N", "force evaluation (s)", "cell list (s)", "relaxation, fire (s)", "relaxation, newton (s)"),
                     rows) + [""]
        fits = scl.get("fits") or {}
        if fits:
            out += table(("quantity", "exponent (time ∝ N^p)", "prefactor"),
                         [[k, _g(v.get("exponent")), _g(v.get("prefactor"))] for k, v in fits.items()]) + [""]
        big = scl.get("big_relaxation")
        if isinstance(big, dict):
            out += [f"Largest relaxation: N = {_g(big.get('N'))}, {big.get('minimizer')}, {_g(big.get('wall_s'))} s, "
                    f"converged: {_g(big.get('converged'))} ({big.get('reason')}), max force {_g(big.get('fmax'))} "
                    f"E R (target {_g(big.get('tol_abs'))}).", ""]
            fac = big.get("newton_one_factorization")
            if isinstance(fac, dict):
                out += [f"One Newton factorization at this N ({fac.get('factorization', fac.get('kind'))}), "
                        f"from scratch (Hessian assembly, ordering and symbolic analysis included): "
                        f"{_g(fac.get('wall_s'))} s; the Hessian of the start has "
                        f"{_g(fac.get('n_negative_eigenvalues'))} negative eigenvalues (counted by "
                        f"{fac.get('inertia_by', 'LDL^T')} in {_g(fac.get('inertia_wall_s'))} s).", ""]
        push = scl.get("big_push")
        if isinstance(push, dict):
            out += push_markdown(push)
    prs = bench.get("peers")
    if isinstance(prs, dict) and isinstance(prs.get("rows"), list):
        out += peers_markdown(prs)
    for stem, data in bench.items():
        if stem in ("accuracy", "sweep", "scaling") or (stem == "peers" and isinstance(prs, dict)
                                                         and isinstance(prs.get("rows"), list)):
            continue
        out += [f"### `{stem}.json`", ""]
        if isinstance(data, dict):
            items = []
            for k, v in data.items():
                if isinstance(v, dict) and "status" in v:
                    items.append(f"- {k}: {v['status']}")
                elif isinstance(v, (str, int, float, bool)) or v is None:
                    items.append(f"- {k}: {_g(v)}")
            out += (items or ["(no scalar fields)"]) + [""]
        else:
            out += ["(not a JSON object)", ""]
    return out


def push_markdown(p: dict) -> list[str]:
    """The protocol's own relaxation at 2 % of the N = 1e5 scene (``big_push`` of scaling.json,
    validation.benchmarks.quasi_static_push_record): the time of that push, beside the cost of the
    sweep that led to it."""
    pr = p.get("preparation") or {}
    walls = pr.get("wall_s") or []
    strains = pr.get("strain") or []
    slow = sorted(zip(walls, strains), reverse=True)[:3]
    out = [f"The relaxation at {pct(p.get('strain'), 1)} as the protocol performs it (N = {_g(p.get('N'))}, "
           f"m = {_g(p.get('m'))}): start {p.get('start')}; Newton to a max force of {_g(p.get('tol_abs'))} E R, "
           f"the minimum verified by Cholesky. Run time {_g(p.get('wall_s'))} s "
           f"(target {_g(p.get('target_s'))} s: {'met' if p.get('meets_target') else 'not met'}), "
           f"{_g(p.get('n_iter'))} iterations, {_g(p.get('force_evaluations'))} force evaluations, "
           f"converged: {_g(p.get('converged'))}, minimum: {_g(p.get('is_minimum'))}, saddle escapes: "
           f"{_g(p.get('saddle_escapes'))}. Its chord operator (the previous minimum's Hessian factor, which a "
           f"running sweep has from verifying that minimum) took {_g(p.get('chord_factor_s'))} s, not counted.", ""]
    re = p.get("rearrangement")
    if isinstance(re, dict):
        out += [f"What the push does: rows {_g(re.get('rows_before'))} → {_g(re.get('rows_after'))} "
                f"({_g(re.get('rows_at_start'))} in the built lattice); of the {_g(p.get('N'))} particles "
                f"{_g(re.get('moved_over_half_R'))} move more than R/2 and {_g(re.get('moved_over_tenth_R'))} "
                f"more than R/10 (at most {_g(re.get('max_move_R'))} R); the energy goes from "
                f"{_g(re.get('energy_before_push'))} at the previous minimum to {_g(p.get('energy'))} E R². A push "
                f"that squeezes a row out is a collective rearrangement of the whole box.", ""]
    if walls:
        out += [f"The sweep to it ({_g(pr.get('steps'))} pushes of {pct(p.get('strain_step'), 1)}, all verified minima: "
                f"{_g(pr.get('all_minima'))}): {_g(pr.get('wall_s_sum'))} s in all, median push "
                f"{_g(pr.get('wall_s_median'))} s; the slowest pushes, at the rearrangements: "
                + ", ".join(f"{pct(e, 1)} {_g(w)} s" for w, e in slow) + ".", ""]
    return out


def peers_markdown(d: dict) -> list[str]:
    """The peers table from ``peers.json`` (validation.peers.peers_benchmark): one row per peer
    run (or its status when missing), with the suite's own sweep in the first row."""
    su = d.get("suite") or {}
    tol = d.get("agree_rel", 1e-9)
    out = ["### Peers on the identical scene (`peers.json`)", "",
           f"The same scene, start coordinates, pushes and force tolerance ({_g((su.get('tolerances') or {}).get('tol_abs'))} "
           f"E R, max force per particle) for every code; run time = median of {_g(su.get('repeat'))} timed sweeps "
           f"(0 to 10 %) after a warm-up. Agreement: pushes whose relaxed energy is within {tol:g} (relative) of the "
           "suite's.", ""]
    rows = [[f"suite ({su.get('minimizer', '?')}, verified minima)", su.get("minimizer", "?"),
             _g(su.get("wall_s_median")), _g(su.get("force_evaluations")), "1", "—", "—", "—"]]
    for r in d["rows"]:
        if r.get("status") != "ok":
            rows.append([r.get("label"), _g(r.get("min_style")), r.get("status"), "—", "—",
                         _g(r.get("note")), "—", "—"])
            continue
        fd = r.get("first_disagreement_strain")
        rows.append([r.get("label"), r.get("min_style"), _g(r.get("wall_s_median")), _g(r.get("force_evaluations")),
                     _g(r.get("ratio_to_suite")), f"{r.get('n_agree')}/{r.get('n_steps')}",
                     _g(r.get("first_push_rel_diff"), 4),
                     "none" if fd is None else f"{pct(fd, 1)} ({_g(r.get('first_disagreement_rel_diff'), 4)})"])
    out += table(("code", "minimizer", "run time (s)", "force evaluations", "time / suite",
                  "pushes agreeing", "first push: rel. energy difference", "first disagreement (rel. difference)"),
                 rows) + [""]
    notes = []
    for peer, e in (d.get("peers") or {}).items():
        if e.get("version"):
            notes.append(f"- {peer}: " + ", ".join(f"{k} {v}" for k, v in e["version"].items()
                                                   if not isinstance(v, (list, dict))) + ".")
        tab = e.get("tabulation_error") or {}
        scan = tab.get("table_pair_write_scan") or {}
        if scan:
            st = e.get("settings") or {}
            notes.append(f"- {peer} tables: pair_style table spline {_g(st.get('pair_table_n'))} (RSQ, r from "
                         f"{_g(st.get('pair_rlo'))} to 2R), fix wall/table spline {_g(st.get('wall_table_n'))}: "
                         f"max pair force error {_g(scan.get('pair_force_abs_error_max'))} E R over "
                         f"{_g(scan.get('pair_n_scan'))} distances (pair_write), max wall force error "
                         f"{_g(scan.get('wall_force_abs_error_max'))} E R; below the tolerances: "
                         f"{_g(tab.get('below_tolerance'))}.")
        for style, v in tab.items():
            if isinstance(v, dict) and "energy_rel_error_max" in v:
                notes.append(f"- {peer} {style}: at the suite's minima the energy differs by at most "
                             f"{_g(v['energy_rel_error_max'])} (relative) and a force component by "
                             f"{_g(v['force_abs_error_max'])} E R.")
        for r in e.get("runs") or []:
            if r.get("status") != "ok":
                continue
            nu = r.get("n_unconverged") or 0
            notes.append(f"- {r.get('label')}: " + (
                "every push converged" if nu == 0 else
                f"{nu} of {r.get('steps')} pushes ended above the tolerance (largest max force "
                f"{_g(r.get('max_fmax'))} E R)") + f"; stop reasons: {', '.join(r.get('stop_reasons') or [])}; "
                f"ε_vanish {pct((r.get('agreement') or {}).get('eps_vanish_peer'), 1)} (suite {pct(su.get('eps_vanish'), 1)}).")
            for run in (r.get("agreement") or {}).get("disagreeing_runs") or []:
                lam = run.get("peer_lowest_eigenvalue_at_start")
                where = (f"push {run['from_step']} ({pct(run['from_strain'], 1)}) differs" if run["from_step"] == run["to_step"]
                         else f"pushes {run['from_step']}-{run['to_step']} ({pct(run['from_strain'], 1)}-"
                              f"{pct(run['to_strain'], 1)}) differ")
                notes.append(f"  - {where} by up to {_g(run['rel_diff_max'], 4)} (peer "
                             f"{'above' if run.get('peer_above_suite') else 'below'} the suite at its first push); "
                             f"lowest Hessian eigenvalue of the peer's state there {_g(lam)}"
                             f"{' (a saddle the suite left)' if lam is not None and lam < 0 else ''}.")
    if notes:
        out += notes + [""]
    return out
