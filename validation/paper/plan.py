"""What the report computes: the plan of scenes (computed by :mod:`validation.paper.scenes`).

Plan (``report_plan``): the paper's cases at the main size (m = 20, n = 19; quick: m = 8), the
size series of the one-point vacancy (n = m - 1), and the Table-1 grid of the paper's steepest
descent (tol_rel = tau, step s).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from sim.scene import named_scene

from .table1 import paper_protocol_scene, table1_scenes

CASES = ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point")
FULL_SIZES = (10, 12, 14, 16, 18, 20, 24, 28, 32, 36, 40)
#: Extra jitter seeds of each paper case (seed 0 is the case itself): the spread of its critical
#: strains over the symmetry-breaking noise (validation.paper.claims reports it beside each claim).
FULL_SEEDS = tuple(range(1, 8))
QUICK_SEEDS = (1,)
QUICK_SIZES = (6, 8, 10)
#: sizes of the same series relaxed by the paper's own protocol (validation.paper.table1.paper_protocol_scene)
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
    seeds: tuple = ()         # the extra jitter seeds of every case

    def size_label(self, m: int) -> str:
        return "one-point" if m == self.main_m else f"size-m{m}"

    @property
    def stress_m(self) -> int:
        return STRESS_M_QUICK if self.quick else self.main_m


def report_plan(quick: bool = False) -> Plan:
    """The scenes of the full report (m = 20, n = 19; sizes m = 10..40) or of the quick one
    (m = 8, n = 7; two one-point vacancies need m = 10 to fit 4 sites apart; sizes m in
    {6, 8, 10}), each paper case again with the jitter seeds FULL_SEEDS / QUICK_SEEDS (the spread
    of its critical strains), and part of that series relaxed by the paper's steepest descent (m in
    FULL_PAPER_SIZES / QUICK_PAPER_SIZES); the Table-1 grid is :func:`validation.paper.table1.table1_scenes`
    at the main size (the paper's 1 % pushes, steepest descent at each tau and s, and newton at the
    same pushes)."""
    main_m = 8 if quick else 20
    seeds = QUICK_SEEDS if quick else FULL_SEEDS
    scenes = {}
    for name in CASES:
        m = main_m + 2 if (quick and name == "two-vacancies") else main_m
        scenes[name] = named_scene(name, m=m)
    for name in CASES:
        m = main_m + 2 if (quick and name == "two-vacancies") else main_m
        for seed in seeds:
            scenes[f"{name}-seed{seed}"] = named_scene(name, m=m, seed=seed)
    sizes = QUICK_SIZES if quick else FULL_SIZES
    for m in sizes:
        if m != main_m:
            scenes[f"size-m{m}"] = named_scene("one-point", m=m)
    for m in (QUICK_PAPER_SIZES if quick else FULL_PAPER_SIZES):
        scenes[f"paper-sd-m{m}"] = paper_protocol_scene(m)
    t1 = table1_scenes(m=main_m)
    scenes.update(t1)
    glabels = [(sc.tol_rel, sc.step_size, lab) for lab, sc in t1.items() if sc.minimizer == "sd"]
    refs = tuple(lab for lab, sc in t1.items() if sc.minimizer != "sd") + ("one-point",)
    return Plan(quick=quick, main_m=main_m, scenes=scenes, sizes=tuple(sizes), grid=tuple(glabels),
                table1_refs=refs, seeds=tuple(seeds))
