"""Everything the report states, read off the computed scenes once: the headline claims, the
glide, the stories the figures draw, the square belt, the layering geometry of the size series,
the Table-1 rerun and its comparison, the linear-regime stress analysis and the theory's passing
strain. :func:`findings` returns one frozen :class:`Findings`; report/ only renders it.
"""
from __future__ import annotations

from dataclasses import dataclass

from theory.summary import theory_numbers

from .branch_claims import BranchFindings, unchecked_row
from .claims import headline_rows, passing_claim
from .evidence import paper_evidence, paper_numbers, runs_of_results
from ..analysis.glide import GlideSummary, glide_summary, tracks_before_vanishing
from ..layering.geometry import layering
from .plan import Plan
from ..failure import AnalysisError, ok
from ..scans.size_claims import size_law_claims
from ..scans.size_law import SizeLaw
from ..stress.records import StressAnalysis
from .stories import Belt, Layout, belt, scene_layout, scene_story
from .table1 import Table1Comparison, Table1Run, compare_table1, table1_run

#: the cases drawn as stories (Figs. 2, 4, 5 and the stiffer contact)
STORY_CASES = ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point")


@dataclass(frozen=True, eq=False)
class Findings:
    """``layout``: the main scene as built (Fig. 1); ``results``: label -> SceneAnalysis (or
    AnalysisError); ``claims``: the headline rows
    (validation.paper.claims); ``glide``: the main scene's glide (None without traced glide); ``stories``:
    case -> Story of the cases that finished; ``belt``: the main scene's square belt; ``layering``:
    size label -> Layering of the size series; ``table1_grid`` / ``table1_refs``: the Table-1 runs and
    the newton references, ``table1`` their comparison; ``stress``: the stress analysis (or None
    when it failed, with ``stress_error``); ``passing_strain``: the theory's at nu = 1/3, h = b;
    ``branches``: the branch study (validation.paper.branch_claims), None when not computed;
    ``paper_evidence``: each paper number against every reading of its case run (the committed
    scans' and these results'; validation.paper.evidence.Evidence); ``missing_scans``: the
    committed scans not there."""

    plan: Plan
    layout: Layout
    results: dict
    claims: tuple
    glide: GlideSummary | None
    stories: dict
    belt: Belt | None
    layering: dict
    table1_grid: tuple[Table1Run, ...]
    table1_refs: tuple[Table1Run, ...]
    table1: Table1Comparison
    stress: StressAnalysis | None
    stress_error: str | None
    passing_strain: float
    code_version: str
    branches: BranchFindings | None = None
    size_law: SizeLaw | None = None
    #: the layering studies (validation.layering.evidence.Evidence) and the picture read off them
    #: (validation.layering.picture.Picture), None when not read
    evidence: object = None
    picture: object = None
    paper_evidence: tuple = ()
    missing_scans: tuple = ()

    @property
    def main(self):
        """The main one-point result (None if it failed)."""
        r = self.results.get("one-point")
        return r if ok(r) else None


def _reference_label(label, result):
    """'1 % pushes' / '0.1 % pushes' for a newton reference run."""
    if result is None or result.scene is None:
        return label
    return f"{100 * result.scene['strain_step']:g} % pushes"


def findings(plan: Plan, results: dict, stress, branches: BranchFindings | None = None,
             law: SizeLaw | None = None, scan_runs=(), missing_scans=()) -> Findings:
    """The :class:`Findings` of a plan's results, its stress analysis (an AnalysisError when
    that failed), its branch study (validation.paper.branch_claims.branch_findings, or None), the
    size law of the size scans (validation.scans.size_law.size_law_of, or None) and the runs of
    the committed scans of the paper's cases (validation.paper.evidence.committed_runs: runs
    and the names of the scans missing)."""
    main = results.get("one-point")
    grid = tuple(table1_run(lab, results.get(lab), tau=t, s=s) for t, s, lab in plan.grid)
    refs = tuple(table1_run(_reference_label(lab, results.get(lab)), results.get(lab))
                 for lab in plan.table1_refs)
    sizes = {plan.size_label(m): results.get(plan.size_label(m)) for m in plan.sizes}
    code = next((r.code_version for r in results.values() if ok(r)), "unknown")
    stress_error = stress.error if isinstance(stress, AnalysisError) else None
    done = {k: v for k, v in results.items() if ok(v)}
    evidence = paper_evidence(list(scan_runs) + runs_of_results(done), paper_numbers(plan.main_m))
    return Findings(
        plan=plan, layout=scene_layout(plan.scenes["one-point"]), results=results,
        claims=tuple(headline_rows(
            results, plan.main_m, exclude=[lab for lab in plan.table1_refs if lab != "one-point"],
            evidence=evidence,
            extra=(None if branches is None else
                   unchecked_row(branches.unchecked, branches.records.get("one-point")),
                   passing_claim(None if stress_error or stress is None else stress.passing,
                                 main if ok(main) else None))))
        + tuple(size_law_claims(law) if law is not None else ()),
        glide=glide_summary(tracks_before_vanishing(main)) if ok(main) else None,
        stories={n: scene_story(results[n]) for n in STORY_CASES if ok(results.get(n))},
        belt=belt(main) if ok(main) else None,
        layering={lab: layering(r) for lab, r in sizes.items() if ok(r)},
        table1_grid=grid, table1_refs=refs, table1=compare_table1(grid, refs),
        stress=None if stress_error else stress, stress_error=stress_error,
        passing_strain=theory_numbers(1.0 / 3.0)["passing_strain"], code_version=code,
        branches=branches, size_law=law, paper_evidence=evidence,
        missing_scans=tuple(missing_scans))
