"""Build the report: the scenes it needs, computed once each (cached, in parallel processes), then
REPORT.md, index.html, figures/*.png and the run-time note TIMING.md in the output folder.

Plan (``report_plan``): the paper's cases at the main size (m = 20, n = 19; ``--quick``: m = 8),
the size series of the one-point vacancy (n = m - 1), and the Table-1 grid of the paper's steepest
descent (tol_rel = tau, step s). Every scene goes through :func:`validation.analysis.analyse_scene`,
which caches its result by scene key and code version; a scene that fails is recorded as
``{"error": ...}`` (and remembered in the cache folder for that code version, so a warm build does
not retry it; ``--force`` does), and the report shows the failure where its numbers would be.

REPORT.md holds no time stamp and no run time, so rebuilding with an unchanged code version gives
the same file; run times and the machine go to TIMING.md / timing.json.
"""
from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from validation import table1 as T1

from . import figures as F
from . import markdown as M
from .html import markdown_to_html

REPORT_DIR = Path(__file__).resolve().parent
REPO_ROOT = REPORT_DIR.parent
DEFAULT_CACHE = Path(os.environ.get("VACFRAC_CACHE", REPO_ROOT / ".cache" / "vacfrac"))
BENCH_DIR = REPORT_DIR / "bench"
CASES = ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point")
FULL_SIZES = (10, 12, 14, 16, 18, 20, 24, 28, 32, 36, 40)
#: Extra jitter seeds of each paper case (seed 0 is the case itself): the spread of its critical
#: strains over the symmetry-breaking noise (validation.claims reports it beside each claim).
FULL_SEEDS = tuple(range(1, 8))
QUICK_SEEDS = (1,)
QUICK_SIZES = (6, 8, 10)
#: sizes of the same series relaxed by the paper's own protocol (validation.table1.paper_protocol_scene)
FULL_PAPER_SIZES = (10, 20, 30, 40)
QUICK_PAPER_SIZES = (6, 8)
#: Size of the linear-regime stress analysis in the quick report (m = 8 leaves no far field).
STRESS_M_QUICK = 14


@dataclass(frozen=True)
class Plan:
    """What one report computes. ``scenes``: label -> Scene; the rest says which labels play
    which part."""

    quick: bool
    main_m: int
    scenes: dict = field(default_factory=dict)
    sizes: tuple = ()
    grid: tuple = ()          # ((tau, s, label), ...): the Table-1 steepest-descent scenes
    table1_refs: tuple = ()   # labels of the converged newton runs shown beside them

    def size_label(self, m: int) -> str:
        return "one-point" if m == self.main_m else f"size-m{m}"


def report_plan(quick: bool = False) -> Plan:
    """The scenes of the full report (m = 20, n = 19; sizes m = 10..40) or of the quick one
    (m = 8, n = 7; two one-point vacancies need m = 10 to fit 4 sites apart; sizes m in
    {6, 8, 10}), each paper case again with the jitter seeds FULL_SEEDS / QUICK_SEEDS (the spread
    of its critical strains), and part of that series relaxed by the paper's steepest descent (m in
    FULL_PAPER_SIZES / QUICK_PAPER_SIZES); the Table-1 grid is :func:`validation.table1.table1_scenes` at the main size (the
    paper's 1 % pushes, steepest descent at each tau and s, and newton at the same pushes)."""
    from sim.scene import named_scene
    main_m = 8 if quick else 20
    scenes = {}
    for name in CASES:
        m = main_m + 2 if (quick and name == "two-vacancies") else main_m
        scenes[name] = named_scene(name, m=m)
    for name in CASES:
        m = main_m + 2 if (quick and name == "two-vacancies") else main_m
        for seed in (QUICK_SEEDS if quick else FULL_SEEDS):
            scenes[f"{name}-seed{seed}"] = named_scene(name, m=m, seed=seed)
    sizes = QUICK_SIZES if quick else FULL_SIZES
    for m in sizes:
        if m != main_m:
            scenes[f"size-m{m}"] = named_scene("one-point", m=m)
    from validation.table1 import paper_protocol_scene, table1_scenes
    for m in (QUICK_PAPER_SIZES if quick else FULL_PAPER_SIZES):
        scenes[f"paper-sd-m{m}"] = paper_protocol_scene(m)
    t1 = table1_scenes(m=main_m)
    scenes.update(t1)
    glabels = [(sc.tol_rel, sc.step_size, lab) for lab, sc in t1.items() if sc.minimizer == "sd"]
    refs = tuple(lab for lab, sc in t1.items() if sc.minimizer != "sd") + ("one-point",)
    return Plan(quick=quick, main_m=main_m, scenes=scenes, sizes=tuple(sizes), grid=tuple(glabels),
                table1_refs=refs)


# -- computing the scenes ------------------------------------------------------------------------
class ProgressBar:
    """One progress line for the whole report on ``stream``: scenes done / total and elapsed time
    (redrawn in place on a terminal, one line per finished scene otherwise)."""

    def __init__(self, total: int, stream=None, width: int = 28):
        self.total, self.done, self.width = total, 0, width
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.last = ""

    def line(self, note: str = "") -> str:
        frac = self.done / self.total if self.total else 1.0
        n = int(round(frac * self.width))
        el = time.perf_counter() - self.t0
        return (f"report [{'#' * n}{'.' * (self.width - n)}] {self.done}/{self.total} scenes  "
                f"{int(el // 60)}:{int(el % 60):02d} elapsed" + (f"  {note}" if note else ""))

    def update(self, done: int | None = None, note: str = "") -> None:
        if done is not None:
            self.done = done
        text = self.line(note)
        if self.tty:
            self.stream.write("\r" + text.ljust(len(self.last)))
            self.stream.flush()
        elif done is not None:
            self.stream.write(text + "\n")
            self.stream.flush()
        self.last = text

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _failure_path(cache_dir, scene):
    from sim.version import code_version
    return Path(cache_dir) / f"{scene.name}-{scene.key()}-{code_version()}-failed.json"


def analyse_one(scene, cache_dir, force: bool):
    """Worker: ``analyse_scene`` of one scene. Returns (result or {"error": text}, computed),
    computed = the sweep ran in this call (analyse_scene's progress hook fired), i.e. not a
    cache hit. A failure is stored beside the cache for this code version."""
    from validation.analysis import analyse_scene
    fail = _failure_path(cache_dir, scene)
    if fail.exists() and not force:
        return json.loads(fail.read_text()), False
    ran = [0]

    def tick(_state):
        ran[0] += 1
    try:
        res = analyse_scene(scene, cache_dir=cache_dir, force=force, progress=tick)
    except Exception as exc:  # noqa: BLE001 -- shown in the report, not swallowed
        err = {"error": f"{type(exc).__name__}: {exc}", "scene": scene.to_dict(),
               "scene_key": scene.key()}
        fail.parent.mkdir(parents=True, exist_ok=True)
        fail.write_text(json.dumps(err))
        return err, True
    if fail.exists():
        fail.unlink()
    return res, ran[0] > 0


def _cost(scene) -> float:
    """Rough relative cost for scheduling the longest scenes first."""
    return scene.n_particles ** 1.4 * (3.0 if scene.minimizer == "sd" else 1.0) * (
        1.5 if scene.alpha > 3 else 1.0)


def compute_scenes(scenes: dict, cache_dir, force=False, jobs=None, stream=None):
    """Every scene of ``scenes`` (label -> Scene) through :func:`analyse_one`, each distinct scene
    once (labels sharing a scene key share the result), in ``jobs`` processes (default
    os.cpu_count(); 1 = in this process). Returns (results: label -> dict, computed: label ->
    bool)."""
    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs}")
    from sim.version import code_version
    code_version()   # fixed once per process: forked workers inherit it, so one build = one version
    by_key = {}
    for label, sc in scenes.items():
        by_key.setdefault(sc.key(), []).append(label)
    order = sorted(by_key, key=lambda k: -_cost(scenes[by_key[k][0]]))
    bar = ProgressBar(len(order), stream)
    bar.update(0)
    out, computed = {}, {}

    def store(key, res, comp):
        for lab in by_key[key]:
            out[lab], computed[lab] = res, comp
    if jobs == 1 or len(order) == 1:
        for i, key in enumerate(order):
            res, comp = analyse_one(scenes[by_key[key][0]], cache_dir, force)
            store(key, res, comp)
            bar.update(i + 1, by_key[key][0])
    else:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
        with cf.ProcessPoolExecutor(max_workers=min(jobs, len(order)), mp_context=ctx) as pool:
            futs = {pool.submit(analyse_one, scenes[by_key[k][0]], cache_dir, force): k for k in order}
            pending = set(futs)
            while pending:
                done, pending = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
                for fu in done:
                    key = futs[fu]
                    res, comp = fu.result()
                    store(key, res, comp)
                    bar.update(len(futs) - len(pending), by_key[key][0])
                if not done:
                    bar.update()
    bar.close()
    return {lab: out[lab] for lab in scenes}, {lab: computed[lab] for lab in scenes}


# -- optional sections from other modules --------------------------------------------------------
def theory_text(nu: float = 1.0 / 3.0) -> str:
    """report.theory_section.theory_markdown, or a short note when it is not there yet."""
    try:
        from .theory_section import theory_markdown
    except ImportError as exc:
        return f"The theory section is not available yet ({exc})."
    return theory_markdown(nu=nu)


def stress_part(main_result, stress_m: int, cache_dir, force: bool):
    """(markdown, {figure name: Figure}) of the linear-regime section from report.stress_section
    (``stress_markdown(result)`` and its ``fig_*(result)`` functions, or ``stress_figures(result)``
    -> {name: Figure}) on ``validation.stress.stress_analysis`` at m = ``stress_m``, n = m - 1;
    None when that module is missing. The analysis is cached beside the scenes by code version;
    ``main_result`` (an analyse_scene result of the same size) adds the critical load."""
    try:
        from . import stress_section
    except ImportError:
        return None
    from sim.version import code_version
    from validation.stress import stress_analysis
    crit = main_result if (main_result and "error" not in main_result
                           and main_result["scene"]["m"] == stress_m) else None
    path = Path(cache_dir) / f"stress-m{stress_m}-{code_version()}-{(crit or {}).get('scene_key', 'none')}.json"
    if path.exists() and not force:
        res = json.loads(path.read_text())
    else:
        try:
            res = stress_analysis(m=stress_m, n=stress_m - 1, critical=crit)
        except ValueError as exc:
            return f"The stress analysis failed: `{exc}`.", {}
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(res))
    text = stress_section.stress_markdown(res)
    if hasattr(stress_section, "stress_figures"):
        figs = {k: (f, f"Linear regime: {k}.") for k, f in dict(stress_section.stress_figures(res)).items()}
    else:
        figs = {}
        for name in sorted(dir(stress_section)):
            fn = getattr(stress_section, name)
            if name.startswith("fig_") and callable(fn):
                doc = " ".join((fn.__doc__ or name).split())
                figs[name] = (fn(res), "Linear regime: " + doc.split(". ")[0].rstrip(".") + ".")
    return text, figs


def bench_data(bench_dir=BENCH_DIR) -> dict:
    """{file stem: parsed JSON} of ``bench_dir/*.json`` (an unreadable file maps to {"error": ...},
    shown as such)."""
    out = {}
    d = Path(bench_dir)
    for p in sorted(d.glob("*.json")) if d.is_dir() else []:
        try:
            out[p.stem] = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            out[p.stem] = {"error": f"unreadable: {exc}"}
    return out


def machine_info() -> dict:
    import matplotlib
    import numba
    import numpy
    import scipy
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__, "matplotlib": matplotlib.__version__}


# -- the document ----------------------------------------------------------------------------------
def _ok(r):
    return r is not None and "error" not in r


def claims_rows(results: dict, main_m: int, exclude=()):
    """(rows, note) of the headline table: validation.claims.claims_table, or the local fallback
    (with a note saying so) when it cannot be imported. ``exclude``: labels not passed on (the
    newton runs at the paper's 1 % pushes: claims_table would read them as size-series points)."""
    ok = {k: v for k, v in results.items() if _ok(v) and k not in exclude}
    try:
        from validation.claims import claims_table
    except ImportError as exc:
        return M.fallback_claims_table(ok, main_m), (
            f"validation.claims is not available ({exc}); the table is report.markdown's fallback.")
    return claims_table(ok, main_m=main_m), None


def headline_rows(results: dict, plan: Plan):
    """(rows, note) of the headline table: the claims table plus the rows read from the steps."""
    rows, note = claims_rows(results, plan.main_m,
                             exclude=[lab for lab in plan.table1_refs if lab != "one-point"])
    have = {r.get("claim") for r in rows}
    return rows + [r for r in extra_claim_rows(results, plan) if r["claim"] not in have], note


def extra_claim_rows(results: dict, plan: Plan) -> list[dict]:
    """Rows this report reads itself from the per-step data (the glide direction; whether both of
    two vacancies are gone at the end); rows whose claim validation.claims already has are dropped."""
    rows = []
    main = results.get("one-point")
    if _ok(main):
        va = main.get("eps_vanish")
        g = M.glide_summary(M.glide_tracks(main["steps"], upto_strain=va["bracket"][1] if va else None))
        if g:
            ok = abs(g["move_mean"] - 60.0) <= max(2 * g["move_std"], 10.0)
            rows.append(dict(claim="dislocations glide along ±60° (one-point)", paper="±60°", theory="60° (b at π/3)",
                             suite=f"{g['move_mean']:.1f}° (path), {g['burgers_mean']:.1f}° (b)",
                             bracket_or_error=f"± {g['move_std']:.1f}° / ± {g['burgers_std']:.1f}° (std over "
                                              f"{g['n_tracks']} tracks)",
                             verdict="agrees" if ok else "differs",
                             reason="line angle of each traced dislocation path (first to last point) and "
                                    "of its Burgers vector; agrees within max(2 std, 10°)"))
        else:
            rows.append(dict(claim="dislocations glide along ±60° (one-point)", paper="±60°",
                             theory="60° (b at π/3)", suite=None, bracket_or_error="no traced glide",
                             verdict="differs", reason="no dislocation with b ≠ 0 moved ≥ 1 R"))
    return rows


def _ref_name(label, r):
    """'1 % pushes' / '0.1 % pushes' for a newton reference run."""
    if r is None or "scene" not in r:
        return label
    return f"{100 * r['scene']['strain_step']:g} % pushes"


def _fig(name):
    return f"figures/{name}.png"


def compose(plan: Plan, results: dict, figs: dict, theory_md: str, stress, bench: dict,
            machine: dict) -> str:
    """REPORT.md (pure: every input passed in). ``figs``: figure name -> caption of the figures
    that were written."""
    main = results.get("one-point")
    code = next((r["code_version"] for r in results.values() if _ok(r)), "unknown")
    L = ["# Stress-driven fractionalization of vacancies: the paper's claims, rerun", "",
         f"Generated by `vacfrac report{' --quick' if plan.quick else ''}` from code version `{code}`. "
         f"{'QUICK build: small scenes (m = 8, n = 7), for tests; numbers are not the paper case. ' if plan.quick else ''}"
         "Strains in percent of H0 with the bisection bracket [lo, hi] (the event has not happened at lo "
         "and has at hi); fitted numbers ± one standard error; lengths in R, energies in E R².", ""]

    def img(name):
        if name in figs:
            L.extend(M.image(_fig(name), figs[name]))

    # 1
    rows, note = headline_rows(results, plan)
    L += ["## 1. Headline: the paper's claims against this suite", ""]
    L += M.headline_markdown(rows, note) + [""]
    L += ["Events are separated (validation.critical): *symmetry lost* (the mirror x → W − x breaks), "
          "*split* (a dislocation with b ≠ 0 more than 3 lattice spacings from every vacancy site), *vanish* (rows drop: the "
          "dislocations left at the walls), *instability* (a push makes some particle jump > 0.2 R: the "
          "branch of minima ends).", ""]
    # 2
    L += ["## 2. The scene (Fig. 1)", ""]
    if _ok(main):
        s = main["scene"]
        L += [f"Box [0, W] × [0, H], W = 2Rm = {2 * s['R'] * s['m']:g} R, piston at H = H0 (1 − ε_y); "
              f"{s['n']} rows alternating {s['m']} / {s['m'] - 1} particles; Hertz contacts (alpha = "
              f"{s['alpha']:g}, E = {s['E']:g}, ν = {s['nu']:.4g}), walls with D' = D/2; vacancy at "
              f"(k, j) = {', '.join(map(str, map(tuple, s['vacancies'])))}.", ""]
    img("fig1_scene")
    # 3
    L += ["## 3. Fractionalization of a one-point vacancy (Fig. 2)", ""]
    if _ok(main):
        va = main.get("eps_vanish")
        g = M.glide_summary(M.glide_tracks(main["steps"], upto_strain=va["bracket"][1] if va else None))
        story = main.get("story") or {}
        dup = [k for k in story if any(story[j]["step"] == story[k]["step"] for j in list(story)[:list(story).index(k)])]
        L += [f"Story steps: " + ", ".join(f"{k} (ε = {M.pct(v['strain'], 1)})" for k, v in story.items())
              + (f". Panels with the same step as an earlier one are drawn once ({', '.join(dup)})." if dup else ".")
              + " Dislocations are 5-7 pairs of the Delaunay triangulation; 5-7 pairs with zero Burgers vector "
                "(the open hole of the unrelaxed vacancy, the square belt after the vanishing) are drawn like the "
                "others. Glide paths: dislocations with b ≠ 0 traced from push to push.", ""]
        if g:
            L += [f"Traced glide: {g['n_tracks']} paths, line angle {g['move_mean']:.1f}° ± {g['move_std']:.1f}° "
                  f"(Burgers vectors {g['burgers_mean']:.1f}° ± {g['burgers_std']:.1f}°), longest "
                  f"{g['max_length']:.1f} R before the vanishing.", ""]
        sq = [s.get("n_square", 0) for s in main["steps"]]
        L += [f"Square-lattice belt: at most {max(sq)} particles with a square cell (exact count); "
              f"{sq[-1]} at the last step ({M.pct(main['steps'][-1]['strain'], 1)}). Rows "
              f"{main.get('rows_before')} → {main.get('rows_after')}.", ""]
    img("fig2_one_point")
    # 4
    L += ["## 4. Energy against strain (Fig. 3)", ""]
    if _ok(main):
        L += M.fits_table(main) + [""]
    img("fig3a_energy")
    img("fig3b_gap_vs_size")
    # 5
    L += ["## 5. Other vacancies, sizes and the stiffer contact (Figs. 4-6)", ""]
    items = [(n, results.get(n)) for n in CASES]
    L += M.events_table(items) + [""]
    seeds = (QUICK_SEEDS if plan.quick else FULL_SEEDS)
    L += ["The same cases with other seeds of the symmetry-breaking jitter (1e-6 R; seed 0 is the "
          "case above). A case with more than one value per event has more than one branch from the "
          "flat start; the claims table gives the spread:", ""]
    L += M.seed_table([(n, {0: results.get(n)} | {sd: results.get(f"{n}-seed{sd}") for sd in seeds})
                       for n in CASES]) + [""]
    img("fig4_two_three_point")
    img("fig5_two_vacancies")
    L += ["### Critical strains against size (n = m − 1)", ""]
    L += M.events_table([(f"m = {m}", results.get(plan.size_label(m))) for m in plan.sizes]) + [""]
    img("fig6_critical_vs_size")
    L += ["Scaling with size: the piston displacement at the vanishing and the strain ε_rows at which n − 1 "
          "stress-free rows fit the box (the layering transition's geometry):", ""]
    L += M.size_scaling_table([(f"m = {m}", results.get(plan.size_label(m))) for m in plan.sizes]) + [""]
    L += ["### Stiffer contact, alpha = 7/2", ""]
    L += M.events_table([("stiff-one-point", results.get("stiff-one-point"))]) + [""]
    img("fig_stiff_one_point")
    # 6
    L += ["## 6. The paper's Table 1 rerun", ""]
    grid = [(t, s, results.get(lab)) for t, s, lab in plan.grid]
    refs = [(_ref_name(lab, results.get(lab)), results.get(lab)) for lab in plan.table1_refs]
    push = next((r["scene"]["strain_step"] for _, _, r in grid if _ok(r)), None)
    L += [f"Steepest descent as in the paper (minimizer `sd`, tol_abs = None, tol_rel = τ, step s), one-point "
          f"vacancy, m = {plan.main_m}, n = {plan.main_m - 1}, pushes of {M.pct(push, 1)} (the paper keeps each "
          "push within 1 % of the height), built by `validation.table1.table1_scenes`.", ""]
    L += M.table1_markdown(grid, refs, T1.PAPER_TABLE1_TAU, T1.PAPER_TABLE1_S) + [""]
    L += M.table1_explanation(grid, refs, T1.PAPER_TABLE1_TAU, T1.PAPER_TABLE1_S) + [""]
    img("fig_table1")
    # 7
    head7 = "## 7. Theory against simulation in the linear regime"
    if stress is None:
        L += [head7, "", "Simulated stresses against the theory: not computed yet (report.stress_section "
                         "is not there yet).", ""]
    else:
        text = stress[0].strip()
        first = text.splitlines()[0] if text else ""
        if first.startswith("## ") and not first.startswith("### "):
            L += [head7, ""] + ["\n".join(text.splitlines()[1:]).strip(), ""]
        else:
            L += [head7, "", M.demote_headings(text), ""]
        for name in stress[1]:
            img(f"stress_{name}")
    L += [M.demote_headings(theory_md).strip(), ""]
    # 8
    L += ["## 8. Lowest Hessian eigenvalue against strain", ""]
    L += [f"Up to each scene's instability; near a saddle-node λ ∝ √(ε_c − ε), so λ² is linear and its zero "
          f"extrapolates ε_c (fit over the last 6 points; the bracketed instability is drawn as a band).", ""]
    lam_rows = []
    for n in CASES:
        r = results.get(n)
        if _ok(r):
            ex = (r.get("events") or {}).get("instability_lambda2")
            lam_rows.append([n, M.event_cell(r.get("eps_instability")),
                             "—" if not ex else f"{100 * ex['value']:.3f} ± {100 * ex['error']:.3f} %"])
    L += M.table(("case", "instability (bisected)", "λ² → 0 extrapolation"), lam_rows) + [""]
    img("fig8_eigenvalues")
    # 9
    L += ["## 9. Run time against error", ""]
    if not bench:
        L += ["Not measured yet (no report/bench/*.json).", ""]
    else:
        L += ["From `vacfrac bench` (validation.benchmarks), as recorded in report/bench/ on the machine named in "
              "each file; not rerun by the report.", ""]
        L += M.bench_markdown(bench)
        img("fig9_bench")
    # 10
    L += ["## 10. How it was computed", ""]
    L += [f"Code version `{code}` (package version + hash of theory/, sim/, validation/). Each scene is run by "
          "`validation.analysis.analyse_scene`: quasi-static pushes of the strain step, each relaxed by the "
          "scene's minimizer to its force tolerance and checked to be a minimum (positive-definite Hessian; "
          "saddles are left along their unstable mode), positions and the lowest eigenvalue recorded, "
          "stopping 10 pushes after the energy drop; every event bisected in strain to the resolution. "
          "Results are cached by scene key and code version.", ""]
    labels = list(plan.scenes)
    L += M.parameters_table([(lab, results.get(lab)) for lab in labels]) + [""]
    L += ["Libraries: " + ", ".join(f"{k} {machine[k]}" for k in ("python", "numpy", "scipy", "numba", "matplotlib"))
          + ". Run times and the machine: [TIMING.md](TIMING.md) (kept apart so this file does not change "
          "between builds).", ""]
    L += ["Regenerate:", "",
          "- `make report` (= `vacfrac report`): the full report into report/",
          "- `vacfrac report --quick --out DIR`: the same report on small scenes",
          "- `vacfrac report --force`: recompute every scene; `--jobs N`: N processes; "
          "`--cache-dir DIR`: where results are cached (default .cache/vacfrac)", ""]
    return "\n".join(L).rstrip() + "\n"


def make_figures(plan: Plan, results: dict, stress, bench: dict) -> dict:
    """{name: (Figure, caption)} of every figure the data allow."""
    from sim.scene import named_scene
    from theory.summary import theory_numbers
    ps = theory_numbers(1.0 / 3.0)["passing_strain"]
    main = results.get("one-point")
    out = {}
    out["fig1_scene"] = (F.fig_scene(plan.scenes.get("one-point") or named_scene("one-point", m=plan.main_m)),
                         "Fig. 1. The scene: box, piston, the lattice as circles of radius R, the vacancy dashed.")
    if _ok(main):
        out["fig2_one_point"] = (F.fig_fractionalization(main),
                                 "Fig. 2. One-point vacancy: Delaunay triangulation (5-fold red, 7-fold blue, "
                                 "4-fold wall vertices green; glide paths as arrows) and particle energies "
                                 "(brighter = more energy) at the story strains.")
        out["fig3a_energy"] = (F.fig_energy_vs_strain(main),
                               "Fig. 3a. Energy against strain with the quadratic fits before and after the "
                               "vanishing; bands: split and vanish brackets.")
    size_res = [results.get(plan.size_label(m)) for m in plan.sizes]
    if any(_ok(r) for r in size_res):
        out["fig3b_gap_vs_size"] = (F.fig_gap_vs_size(size_res),
                                    "Fig. 3b. Energy gap at the vanishing against size (n = m − 1), ± one "
                                    "standard error of the fits.")
        out["fig6_critical_vs_size"] = (F.fig_critical_vs_size(size_res, ps, (20, 0.06)),
                                        "Fig. 6. Critical strains of the one-point vacancy against size "
                                        "(n = m − 1); error bars are the bisection brackets; the λ² "
                                        "extrapolation with its fit error; theory and paper for reference.")
    multi = {n: results.get(n) for n in ("two-point", "three-point") if _ok(results.get(n))}
    if multi:
        out["fig4_two_three_point"] = (F.fig_delaunay_grid(multi, "Two- and three-point vacancies"),
                                       "Fig. 4. Two-point (top) and three-point (bottom) vacancies: Delaunay "
                                       "triangulations at the story strains.")
    if _ok(results.get("two-vacancies")):
        out["fig5_two_vacancies"] = (F.fig_fractionalization(results["two-vacancies"]),
                                     "Fig. 5. Two one-point vacancies: triangulations and energies.")
    if _ok(results.get("stiff-one-point")):
        out["fig_stiff_one_point"] = (F.fig_fractionalization(results["stiff-one-point"]),
                                      "Stiffer contact (alpha = 7/2): triangulations and energies.")
    grid = [(t, s, results.get(lab)) for t, s, lab in plan.grid]
    refs = [(_ref_name(lab, results.get(lab)), results.get(lab)) for lab in plan.table1_refs]
    out["fig_table1"] = (F.fig_table1(grid, refs, T1.PAPER_TABLE1_TAU, T1.PAPER_TABLE1_S),
                         "Table 1 rerun: steepest-descent events against τ and s (brackets as error bars), "
                         "the first push without the vacancy (diamonds), the paper's values (stars) and the "
                         "converged newton events (bands: dashed at the paper's pushes, dotted at 0.1 % steps).")
    eig = {n: results.get(n) for n in CASES if _ok(results.get(n))}
    if eig:
        out["fig8_eigenvalues"] = (F.fig_eigenvalues(eig),
                                   "Lowest Hessian eigenvalue against strain up to the instability, and the "
                                   "λ² fit extrapolated to zero.")
    if stress is not None:
        for name, (fig, caption) in stress[1].items():
            out[f"stress_{name}"] = (fig, caption)
    acc = bench.get("accuracy")
    if isinstance(acc, dict) and acc.get("entries"):
        out["fig9_bench"] = (F.fig_bench(acc),
                             "Run time against error of the minimizer settings (report/bench/accuracy.json); "
                             "the Pareto front joined.")
    return out


def build_report(out_dir=REPORT_DIR, *, quick=False, force=False, jobs=None, cache_dir=None,
                 stream=None) -> dict:
    """Compute (or read) every scene, draw the figures, write REPORT.md, index.html, TIMING.md,
    timing.json and figures/*.png into ``out_dir``. Returns a summary dict: out, n_scenes,
    computed (labels computed in this build), failed (label -> error), figures, wall_s."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    cache = Path(cache_dir) if cache_dir else DEFAULT_CACHE
    plan = report_plan(quick)
    results, computed = compute_scenes(plan.scenes, cache, force=force, jobs=jobs, stream=stream)
    stress = stress_part(results.get("one-point"), STRESS_M_QUICK if quick else plan.main_m, cache, force)
    bench = bench_data()
    machine = machine_info()
    figs = make_figures(plan, results, stress, bench)
    fdir = out / "figures"
    fdir.mkdir(parents=True, exist_ok=True)
    for p in fdir.glob("*.png"):
        if p.stem not in figs:
            p.unlink()
    for name, (fig, _) in figs.items():
        F.save(fig, fdir / f"{name}.png")
    md = compose(plan, results, {k: c for k, (_, c) in figs.items()}, theory_text(), stress, bench, machine)
    (out / "REPORT.md").write_text(md)
    (out / "index.html").write_text(markdown_to_html(md, title="vacfrac report"))
    from validation.claims import claims_csv, claims_json
    rows, _ = headline_rows(results, plan)
    (out / "claims.csv").write_text(claims_csv(rows))
    (out / "claims.json").write_text(claims_json(rows))
    wall = time.perf_counter() - t0
    n_comp = sum(computed.values())
    items = [(lab, results.get(lab)) for lab in plan.scenes]
    (out / "TIMING.md").write_text(M.timing_markdown(items, machine, wall, n_comp))
    info = dict(out=str(out), quick=quick, n_scenes=len(plan.scenes),
                computed=sorted(k for k, v in computed.items() if v),
                failed={k: v["error"] for k, v in results.items() if v is not None and "error" in v},
                figures=sorted(figs), wall_s=wall, machine=machine,
                scene_s={lab: (r or {}).get("timing", {}).get("total_s") for lab, r in items})
    (out / "timing.json").write_text(json.dumps(info, indent=1, sort_keys=True))
    return info
