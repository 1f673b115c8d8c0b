"""The report's Markdown pages from the :class:`validation.paper.findings.Findings` (pure: every
input passed in): REPORT.md (the physics), BENCHMARKS.md (run time against error, the peers) and
APPENDIX.md (the scenes' parameters and keys, the theory's derivations). The prose is the templates
``templates/<page>.j2``; tables come from :mod:`report.sections.tables`, :mod:`report.sections.table1`
and :mod:`report.sections.bench`; every number from the findings or the benchmark files."""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import jinja2

from validation.failure import ok
from validation.paper.plan import CASES
from validation.scans.size_law import limit_of

from .sections import branches as B
from .sections import tables as T
from .sections.bench import bench_markdown
from .sections.headline import headline_markdown, summary_facts
from .format import demote_headings, event_cell, image, pct
from .figures.size_law import size_law_table
from .sections.layering import layering_markdown, picture_markdown
from .sections.table1 import table1_explanation, table1_markdown
from .sections.readings import cases_readings_markdown, table1_readings_markdown


#: the Markdown pages :func:`compose` writes, each from ``templates/<page>.j2``
PAGE_NAMES = ("REPORT.md", "BENCHMARKS.md", "APPENDIX.md")


@lru_cache(maxsize=None)
def _template(name: str = "REPORT.md") -> jinja2.Template:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
                             trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
                             undefined=jinja2.StrictUndefined, autoescape=False)
    return env.get_template(f"{name}.j2")


def _tidy(text: str) -> str:
    return re.sub(r"\n{3,}", "\n\n", text).rstrip() + "\n"


def promote_headings(text: str) -> str:
    """Every Markdown heading of ``text`` one level up (a section made a page of its own).

    >>> promote_headings("### Peers\\ntext\\n#### a")
    '## Peers\\ntext\\n### a'
    """
    return re.sub(r"^#(#+ )", r"\1", text, flags=re.M)


def _md(lines) -> str:
    return "\n".join(lines).strip("\n")


def _stress_block(f, stress_md) -> str:
    """Section 7's stress part: the section's text under the report's heading (its own top heading
    dropped, deeper ones demoted), or the failure."""
    if f.stress_error is not None:
        return f"The stress analysis failed: `{f.stress_error}`."
    text = stress_md.strip()
    first = text.splitlines()[0] if text else ""
    if first.startswith("## ") and not first.startswith("### "):
        return "\n".join(text.splitlines()[1:]).strip()
    return demote_headings(text)


def _law(law) -> str:
    """The vanishing's layering limit k = lim ε_vanish/ε_rows with its error, or "" without it."""
    fit = None if law is None else law.vanish.fit()
    if fit is None or fit.form != "layering":
        return ""
    name, value, error = limit_of(fit)
    return f"{value:.2f} ± {error:.2f}"


def _law_sizes(law) -> str:
    ms = [] if law is None else [p.m for p in law.vanish.points]
    return f"{min(ms)}-{max(ms)}" if ms else ""


def _without_title(text: str) -> str:
    """A section's text without its first heading line (the page gives it its own)."""
    lines = text.strip().splitlines()
    return "\n".join(lines[1:] if lines and lines[0].startswith("#") else lines).strip()


def compose(f, figs: dict, theory_md: str, stress_md: str, bench: dict, machine: dict) -> dict[str, str]:
    """{page name: Markdown} of :data:`PAGE_NAMES`. ``figs``: figure name -> caption of the
    figures that were written; ``stress_md``: section 7's text; ``theory_md``: the theory's
    derivations (the appendix); ``bench``: {file stem: record} (report.build.bench_data)."""
    plan, results, main = f.plan, f.results, f.main

    def img(name):
        return "\n".join(image(f"figures/{name}.png", figs[name])) if name in figs else ""
    s = main.scene if main else None
    story = f.stories.get("one-point")
    br = f.branches
    lam_rows = []
    for n in CASES:
        r = results.get(n)
        if ok(r):
            rec = None if br is None else br.records.get(n)
            fs = None if rec is None else rec.fold_stable
            sc = None if rec is None else rec.fold_scaling
            lam_rows.append([n, event_cell(r.eps_instability), event_cell(r.eps_vanish),
                             "—" if fs is None else pct(fs.value, 7),
                             B.scaling_cell(sc)])
    sizes = [(f"m = {m}", results.get(plan.size_label(m))) for m in plan.sizes]
    ctx = dict(
        f=f, plan=plan, main=main, s=s, g=f.glide, belt=f.belt, story=story, pct=pct, img=img,
        vacancies=", ".join(map(str, map(tuple, s["vacancies"]))) if s else "",
        story_steps=", ".join(f"{lab} (ε = {pct(strain, 1)})" for lab, _, strain in story.entries) if story else "",
        headline=_md(headline_markdown(list(f.claims))), **summary_facts(list(f.claims)),
        law=_law(f.size_law), law_sizes=_law_sizes(f.size_law),
        fits=_md(T.fits_table(main)) if main else "",
        events_cases=_md(T.events_table([(n, results.get(n)) for n in CASES])),
        seeds=_md(T.seed_table([(n, {0: results.get(n)} | {sd: results.get(f"{n}-seed{sd}") for sd in plan.seeds})
                                for n in CASES])),
        events_sizes=_md(T.events_table(sizes)),
        size_scaling=_md(T.size_scaling_table([(lab, r, f.layering.get(plan.size_label(m)))
                                               for (lab, r), m in zip(sizes, plan.sizes)])),
        size_law=_md(size_law_table(f.size_law)) if f.size_law is not None else "",
        picture=picture_markdown(f.picture), layering=layering_markdown(f.evidence, img),
        events_stiff=_md(T.events_table([("stiff-one-point", results.get("stiff-one-point"))])),
        push=next((r.push for r in f.table1_grid if r.ok), None),
        table1=_md(table1_markdown(f.table1_grid, f.table1_refs)),
        table1_explanation=_md(table1_explanation(f.table1)),
        table1_readings=_md(table1_readings_markdown(f.paper_evidence)),
        cases_readings=_md(cases_readings_markdown(f.paper_evidence)),
        stress=re.sub(r"^### 7\.(\d)", r"### D.\1", _stress_block(f, stress_md), flags=re.M),
        stress_figures=[k for k in figs if k.startswith("stress_")],
        theory=_without_title(theory_md),
        eigen=_md(T.table(("case", "instability (bisected)", "vanish (bisected)",
                           "fold_stable (continuation)", "slope of log λ_min against log(ε_c − ε)"),
                          lam_rows)),
        br=br, branch_figures=[k for k in figs if k.startswith(("fig_branches_", "fig_modes_"))],
        branch_points=_md(B.branch_points_table(br.checks)) if br else "",
        branch_diagrams={n: _md(B.diagram_table(r)) for n, r in br.records.items()
                         if r.branch_points} if br else {},
        branch_closure=[B.closure_line(n, r) for n, r in br.records.items()] if br else [],
        branch_sizes=_md(B.size_branches_table(br.sizes)) if br and br.sizes else "",
        branch_errors=br.errors if br else {},
        bench=promote_headings(_md(bench_markdown(bench))) if bench else "",
        parameters=_md(T.parameters_table([(lab, results.get(lab)) for lab in plan.scenes])),
        libraries=", ".join(f"{k} {machine[k]}" for k in ("python", "numpy", "scipy", "numba", "matplotlib")))
    return {name: _tidy(_template(name).render(**ctx)) for name in PAGE_NAMES}
