"""The report's figures, listed explicitly: for each, its file name, its caption and what it draws
from the :class:`validation.paper.findings.Findings` (one pure function of :mod:`report.figures.paper` or
:mod:`report.sections.stress` each). A figure whose data are missing is left out."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from validation.bench.peers.costs import with_peers
from validation.bench.records import AccuracyResult, CostsResult, SlideResult
from validation.failure import ok
from validation.paper.plan import CASES
from validation.paper.table1 import PAPER_TABLE1_S, PAPER_TABLE1_TAU

from validation.paper.branch_study import DIAGRAM_SCENES

from . import paper as F
from ..sections import stress as S
from .bench import fig_bench, fig_costs, fig_slide
from .branches import fig_bifurcation, fig_null_modes
from .picture import fig_picture
from .size_law import fig_size_law
from .table1 import fig_table1
from .box_scale import fig_box_scale
from .failure_site import fig_failure_sites
from .hysteresis import fig_hysteresis


@dataclass(frozen=True)
class FigureSpec:
    """``draw(findings, bench)`` returns the Figure, or None when its data are missing."""

    name: str
    caption: str
    draw: Callable


def _story(case):
    return lambda f, bench: (F.fig_fractionalization(f.stories[case]) if case in f.stories else None)


def _sizes(f):
    return [f.results.get(f.plan.size_label(m)) for m in f.plan.sizes]


def _if_sizes(draw):
    return lambda f, bench: draw(f, _sizes(f)) if any(ok(r) for r in _sizes(f)) else None


def _multi(f, bench):
    rows = {n: f.stories[n] for n in ("two-point", "three-point") if n in f.stories}
    return F.fig_delaunay_grid(rows, "Two- and three-point vacancies") if rows else None


def _eigenvalues(f, bench):
    eig = {n: f.results[n] for n in CASES if ok(f.results.get(n))}
    sc = {} if f.branches is None else {n: f.branches.scaling(n) for n in CASES}
    return F.fig_eigenvalues(eig, sc) if eig else None


def _size_folds(f):
    if f.branches is None:
        return None
    value = lambda p: None if p is None else p.value  # noqa: E731
    return [(m, value(r.fold_stable), value(r.fold_symmetric)) for m, r in f.branches.sizes.items()]


def _bifurcation(name):
    def draw(f, bench):
        b = f.branches
        if b is None or name not in b.records:
            return None
        return fig_bifurcation(b.records[name], b.marks.get(name),
                               f"{name}, m = {b.main_m}: branches of equilibria")
    return draw


def _evidence(attr, draw, pick=lambda x: x):
    """A figure of one study of ``f.evidence`` (validation.layering.evidence), None without it."""
    def fig(f, bench):
        ev = getattr(f, "evidence", None)
        data = None if ev is None else getattr(ev, attr)
        return draw(pick(data)) if data else None
    return fig


#: the hysteresis loops drawn: both lattices at m = 20 and 40
LOOPS_DRAWN = (("one-point", 20), ("perfect", 20), ("one-point", 40), ("perfect", 40))


def _loops_drawn(loops):
    return [lp for key in LOOPS_DRAWN for lp in loops if (lp.name, lp.m) == key]


def _modes(name):
    def draw(f, bench):
        b = f.branches
        if b is None or name not in b.records:
            return None
        return fig_null_modes(b.records[name], f"{name}, m = {b.main_m}: null vectors of the "
                                               "special points")
    return draw


def _picture(f, bench):
    b = f.branches
    if b is None or "one-point" not in b.records or "one-point" not in f.stories:
        return None
    return fig_picture(b.records["one-point"], f.stories["one-point"])


def _bench(f, bench):
    acc = bench.get("accuracy")
    return fig_bench(acc) if isinstance(acc, AccuracyResult) and acc.entries else None


def _costs(f, bench):
    costs = bench.get("costs")
    if not (isinstance(costs, CostsResult) and costs.rows):
        return None
    return fig_costs(with_peers(costs, bench))


def _slide(f, bench):
    slide = bench.get("slide")
    return fig_slide(slide) if isinstance(slide, SlideResult) and slide.rows else None


def _stress(fn):
    return lambda f, bench: None if f.stress is None else fn(f.stress)


def _doc_caption(fn) -> str:
    doc = " ".join((fn.__doc__ or fn.__name__).split())
    return "Linear regime: " + doc.split(". ")[0].rstrip(".") + "."


FIGURES = (
    FigureSpec("fig0_picture", "The physical picture. (a) Branches of equilibria of the one-point vacancy "
               "(piston force against strain; minima solid, saddles dashed; blue the stable path, red "
               "the mirror-symmetric state): the symmetric vacancy turns into a saddle at the pitchfork, "
               "the stable path ends at its fold, where the vacancy vanishes. (b)-(f) The packing at "
               "the marked strains: 5-7 pairs of the Delaunay triangulation are the dislocations, "
               "arrows their glide paths.", _picture),
    FigureSpec("fig1_scene", "Fig. 1. The scene: box, piston, the lattice as circles of radius R, the vacancy dashed.",
               lambda f, bench: F.fig_scene(f.layout)),
    FigureSpec("fig2_one_point", "Fig. 2. One-point vacancy: Delaunay triangulation (5-fold red, 7-fold blue, "
               "4-fold wall vertices green; glide paths as arrows) and particle energies "
               "(brighter = more energy) at the story strains.", _story("one-point")),
    FigureSpec("fig3a_energy", "Fig. 3a. Energy against strain with the quadratic fits before and after the "
               "vanishing; bands: split and vanish brackets.",
               lambda f, bench: F.fig_energy_vs_strain(f.main) if f.main else None),
    FigureSpec("fig3b_gap_vs_size", "Fig. 3b. Energy gap at the vanishing against size (n = m − 1), ± one "
               "standard error of the fits.", _if_sizes(lambda f, rs: F.fig_gap_vs_size(rs))),
    FigureSpec("fig6_critical_vs_size", "Fig. 6. Critical strains of the one-point vacancy against size "
               "(n = m − 1); error bars are the bisection brackets; crosses: the folds located by "
               "continuation; theory and paper for reference.",
               _if_sizes(lambda f, rs: F.fig_critical_vs_size(rs, f.passing_strain, (20, 0.06),
                                                              _size_folds(f)))),
    FigureSpec("fig_size_law", "The size law (scans/results, make sizes): critical strains against 1/m with the laws chosen by their residuals, and against the row-squeezing strain eps_rows = sqrt(3) R / H0.",
               lambda f, bench: fig_size_law(f.size_law) if f.size_law is not None else None),
    FigureSpec("fig_box_scale", "What sets eps_c, height and width apart (scans/heights, widths, "
               "aspect; `vacfrac studies box-scale`): (a) the collapse, eps / eps_rows against W / H0 "
               "for every box with each lattice's two-length law; (b) eps against H0 at fixed widths; "
               "(c) eps against W at fixed heights (log-log).", _evidence("box_scale", fig_box_scale)),
    FigureSpec("fig_hysteresis", "The layering transition loaded and unloaded (`vacfrac studies "
               "hysteresis`), both lattices at m = 20 and 40: top, the energy of both branches "
               "against strain (as U - c eps^(5/2), c fitted to the n-row states), loading (circles: "
               "filled n rows, open n - 1) and unloading (crosses) paths, the loop's ends and the "
               "Maxwell strain; bottom, the piston force.",
               _evidence("loops", fig_hysteresis, _loops_drawn)),
    FigureSpec("fig_failure_sites", "Where each lattice first gives way (`vacfrac studies "
               "failure-sites`): the state just before the first rearrangement, particles coloured "
               "by their share of the failing mode, the jump's displacements as arrows, the vacancy "
               "ringed, the mode's peak starred; perfect and one-point side by side.",
               _evidence("sites", fig_failure_sites, lambda s: s.sites)),
    FigureSpec("fig4_two_three_point", "Fig. 4. Two-point (top) and three-point (bottom) vacancies: Delaunay "
               "triangulations at the story strains.", _multi),
    FigureSpec("fig5_two_vacancies", "Fig. 5. Two one-point vacancies: triangulations and energies.",
               _story("two-vacancies")),
    FigureSpec("fig_stiff_one_point", "Stiffer contact (alpha = 7/2): triangulations and energies.",
               _story("stiff-one-point")),
    FigureSpec("fig_table1", "Table 1 rerun: steepest-descent events against τ and s (brackets as error bars), "
               "the first push without the vacancy (diamonds), the paper's values (stars) and the "
               "converged newton events (bands: dashed at the paper's pushes, dotted at 0.1 % steps).",
               lambda f, bench: fig_table1(f.table1_grid, f.table1_refs, PAPER_TABLE1_TAU, PAPER_TABLE1_S)),
    *(FigureSpec(f"fig_branches_{n.replace('-', '_')}",
                 f"Bifurcation diagram, {n}: (a) the order parameter (amplitude along the primary "
                 "pitchfork's null vector) of every continued branch, the Morse index as line style "
                 "(0 solid, 1 dashed, 2 dotted, 3+ dash-dot; red the symmetric branch, one colour "
                 "per pitchfork's pair of tines, the protocol's stable path a pale band beneath the "
                 "tine it follows), each located point marked by kind and numbered as in the legend "
                 "(a cross: a contact opens or closes near it); (b) the piston force along them, the paper's value (dotted) and "
                 "the bisected brackets (bands); (c) the lowest eigenvalue of each isotypic block of "
                 "the Hessian along the symmetric branch (thin: the tines' lowest); (d) λ_min below "
                 "the stable fold against the distance to it where the branch is smooth, slope 1/2 "
                 "for a fold; (e), (f) panel (a) zoomed on the crowded clusters of located points "
                 "(shaded in (a)): the primary pitchfork's, then the stable fold's.", _bifurcation(n))
      for n in DIAGRAM_SCENES),
    *(FigureSpec(f"fig_modes_{n.replace('-', '_')}",
                 f"Null vectors, {n}: the null vector of each distinct special point (numbered as in "
                 "the bifurcation diagram) as arrows on the particles, coloured by |v_a|; the cross "
                 "marks the vacancy; participation ratio and the weighted mean distance from the "
                 "vacancy beside that of a uniform mode.", _modes(n))
      for n in DIAGRAM_SCENES),
    FigureSpec("fig8_eigenvalues", "Lowest Hessian eigenvalue against strain up to the instability, and "
               "the continuation's check of each located fold: log λ_min against log(ε_c − ε), slope "
               "1/2 with its fit error.", _eigenvalues),
    *(FigureSpec(f"stress_{fn.__name__}", _doc_caption(fn), _stress(fn))
      for fn in (S.fig_anisotropic_passing, S.fig_far_field, S.fig_ring_profiles, S.fig_stress_maps)),
    FigureSpec("fig9_bench", "Run time against error of the minimizer settings (report/out/bench/accuracy.json); "
               "the Pareto front joined.", _bench),
    FigureSpec("fig_costs", "Where the suite's verified sweep spends its time (report/out/bench/costs.json): "
               "(a) share of the wall time per event at m = 20, 100, 317; (b) seconds per call "
               "against N, beside the fastest converging peer's seconds per force evaluation.", _costs),
    FigureSpec("fig_slide", "Each push of the peers' sweeps timed with Newton alone and with "
               "fire_through (report/out/bench/slide.json; FIRE slides through each rearrangement, "
               "Newton finishes, every minimum certified), beside each push of the fastest converging "
               "peer timed in the same run (grey); rings: pushes that ended in another minimum.",
               _slide),
)


def make_figures(findings, bench: dict) -> dict:
    """{name: (Figure, caption)} of every figure of FIGURES whose data are there, in that order."""
    out = {}
    for spec in FIGURES:
        fig = spec.draw(findings, bench)
        if fig is not None:
            out[spec.name] = (fig, spec.caption)
    return out
