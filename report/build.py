"""Build the report: compute (or read from the cache) the scenes of :func:`validation.paper.plan.report_plan`
and the branch study (:func:`validation.paper.branch_study.compute_branch_study`), read the findings off them (:func:`validation.paper.findings.findings`), draw the figures and write
REPORT.md, BENCHMARKS.md, APPENDIX.md (report.document.compose), figures/*.png, claims.csv/json
and the run-time note TIMING.md / timing.json, and one
HTML page for each Markdown page (:data:`PAGES`: index.html is REPORT.md's), into the output folder
(default :data:`report.paths.OUT_DIR`, report/out).

REPORT.md holds no time stamp and no run time, so rebuilding with an unchanged code version gives
the same file; run times and the machine go to TIMING.md / timing.json (:data:`TIMING_FILES`),
which git ignores: a build leaves the committed tree as it was unless the results changed. The
previous build's timing.json weights the next build's progress bar.

Progress: one phase after the other on stderr (:data:`PHASES`, report.progress).
"""
from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

from validation.bench.machine import machine_info, versions
from validation.bench.records import OtherBench, read_bench
from validation.paper.branch_claims import branch_findings
from validation.paper.branch_study import branch_tasks, compute_branch_study
from validation.claim import claims_csv, claims_json
from validation.paper.evidence import committed_runs
from validation.paper.findings import findings
from validation.scans.size_law import size_law_of
from validation.paper.plan import report_plan
from validation.paper.scenes import compute_scenes, expected_cost, stress_result, task_labels
from validation.failure import AnalysisError, ok
from validation.layering.evidence import read_evidence
from validation.layering.picture import picture
from validation.layering.verdicts import study_verdicts

from . import paths
from .figures import paper as F
from .document import compose
from .figures.catalogue import make_figures
from .html import Page, render_pages
from .progress import BuildProgress
from .sections.stress import stress_markdown
from .sections.study_claims import study_rows, supersede
from .sections.tables import timing_markdown
from .sections.theory import theory_markdown


#: the report's pages, in the order of the navigation bar
PAGES = (Page("REPORT.md", "index.html", "Report"), Page("BENCHMARKS.md", "benchmarks.html", "Benchmarks"),
         Page("APPENDIX.md", "appendix.html", "Appendices"))


def write_html(out) -> list[str]:
    """Write the HTML page of every :data:`PAGES` Markdown file present in ``out`` (and remove the
    HTML page of one absent); their names."""
    out = Path(out)
    texts = {p.md: (out / p.md).read_text() for p in PAGES if (out / p.md).is_file()}
    docs = render_pages(texts, PAGES)
    for p in PAGES:
        if p.html in docs:
            (out / p.html).write_text(docs[p.html])
        else:
            (out / p.html).unlink(missing_ok=True)
    return sorted(docs)


def bench_data(bench_dir=None) -> dict:
    """{file stem: record} of ``bench_dir/*.json`` (validation.bench.records.read_bench; an
    unreadable file maps to OtherBench({"error": ...}), shown as such)."""
    out = {}
    d = Path(paths.BENCH_DIR if bench_dir is None else bench_dir)
    for p in sorted(d.glob("*.json")) if d.is_dir() else []:
        try:
            out[p.stem] = read_bench(json.loads(p.read_text()))
        except (OSError, json.JSONDecodeError) as exc:
            out[p.stem] = OtherBench({"error": f"unreadable: {exc}"})
    return out


def machine() -> dict:
    """The machine and the library versions (validation.bench.machine), with matplotlib's."""
    import matplotlib

    return machine_info() | versions() | {"matplotlib": matplotlib.__version__}


#: the phases of a build, in order, as the progress display names them
PHASES = ("scenes", "stress", "branch study", "figures", "writing")
#: the run-time files a build writes beside the report, ignored by git (not committed)
TIMING_FILES = ("TIMING.md", "timing.json")


def scene_weights(scenes: dict, previous: dict | None) -> dict:
    """label -> the expected cost of each task of :func:`compute_scenes` (named by the first label
    of its scene key): the previous build's seconds (timing.json's ``scene_s``) when it timed
    every one, else :func:`validation.paper.scenes.expected_cost` (one unit for all, or the ratios
    would mean nothing)."""
    labels = [labs[0] for labs in task_labels(scenes).values()]
    seconds = (previous or {}).get("scene_s") or {}
    if all(isinstance(seconds.get(lab), (int, float)) and seconds[lab] > 0 for lab in labels):
        return {lab: float(seconds[lab]) for lab in labels}
    return {lab: expected_cost(scenes[lab]) for lab in labels}


def previous_timing(out: Path) -> dict | None:
    """The timing.json of the build before in ``out`` (None when absent or unreadable)."""
    try:
        got = json.loads((Path(out) / "timing.json").read_text())
    except (OSError, ValueError):
        return None
    return got if isinstance(got, dict) else None


def with_studies(found, evidence):
    """``found`` with the layering studies' evidence, its picture and its claims rows in place
    of the headline rows they recompute (report.sections.study_claims.supersede)."""
    rows = study_rows(study_verdicts(evidence))
    return replace(found, claims=tuple(supersede(list(found.claims), rows)), evidence=evidence,
                   picture=picture(evidence))


def build_report(out_dir=None, *, quick=False, force=False, jobs=None, cache_dir=None,
                 stream=None, client=None) -> dict:
    """Compute (or read) every scene, draw the figures, write the report's files into ``out_dir``.
    Returns a summary dict: out, n_scenes, computed (labels computed in this build), failed
    (label -> error), figures, wall_s."""
    t0 = time.perf_counter()
    out = Path(paths.OUT_DIR if out_dir is None else out_dir)
    cache = Path(cache_dir) if cache_dir else paths.DEFAULT_CACHE
    plan = report_plan(quick)
    show = BuildProgress(PHASES, stream)
    weights = scene_weights(plan.scenes, previous_timing(out))
    try:
        bar = show.tasks("scenes", len(weights), "scenes", weights)
        results, computed = compute_scenes(plan.scenes, cache, force=force, jobs=jobs, progress=bar,
                                           client=client)
        show.step("stress", f"the linear-regime stress analysis at m = {plan.stress_m}")
        stress = stress_result(results.get("one-point"), plan.stress_m, cache, force)
        t_study = time.perf_counter()
        study = compute_branch_study(plan, cache, force=force, jobs=jobs,
                                     progress=show.tasks("branch study", len(branch_tasks(plan)),
                                                         "tasks", pushes=False))
        t_study = time.perf_counter() - t_study
        show.step("figures")
        info = _render(out, plan, results, computed, stress, study, t0, t_study, quick, show)
    except BaseException:  # a Ctrl-C above all: the phase says it stopped, not that it is done
        show.close(finished=False)
        raise
    show.close()
    return info


def _render(out, plan, results, computed, stress, study, t0, t_study, quick, show) -> dict:
    """Findings, figures and the report's files (the figures and writing phases of a build)."""
    scan_runs, missing = committed_runs(paths.SCAN_RESULTS.parent)
    found = findings(plan, results, stress, branch_findings(plan, results, study),
                     size_law_of(paths.SCAN_RESULTS), scan_runs, missing)
    found = with_studies(found, read_evidence(paths.SCAN_RESULTS))
    bench = bench_data()
    mach = machine()
    figs = make_figures(found, bench)
    fdir = out / "figures"
    fdir.mkdir(parents=True, exist_ok=True)
    for p in fdir.glob("*.png"):
        if p.stem not in figs:
            p.unlink()
    for name, (fig, _) in figs.items():
        F.save(fig, fdir / f"{name}.png")
    show.step("writing", f"the report's pages, claims and timings in {out}")
    docs = compose(found, {k: c for k, (_, c) in figs.items()}, theory_markdown(),
                   "" if found.stress is None else stress_markdown(found.stress), bench, mach)
    for name, text in docs.items():
        (out / name).write_text(text)
    (out / "claims.csv").write_text(claims_csv(list(found.claims)))
    (out / "claims.json").write_text(claims_json(list(found.claims)))
    wall = time.perf_counter() - t0
    n_comp = sum(computed.values())
    items = [(lab, results.get(lab)) for lab in plan.scenes]
    (out / "TIMING.md").write_text(timing_markdown(items, mach, wall, n_comp))
    pages = write_html(out)
    info = dict(out=str(out), quick=quick, n_scenes=len(plan.scenes),
                computed=sorted(k for k, v in computed.items() if v),
                failed={k: v.error for k, v in results.items() if isinstance(v, AnalysisError)},
                figures=sorted(figs), pages=pages, wall_s=wall, machine=mach, branch_study_s=t_study,
                scene_s={lab: r.timing.total_s if ok(r) and r.timing else None for lab, r in items})
    (out / "timing.json").write_text(json.dumps(info, indent=1, sort_keys=True))
    return info
