"""What the branch study decides (records of :mod:`validation.paper.branch_study` in, verdicts out):
whether each located special point lies inside the bisected bracket of its event, which special
point (or first push after one) produces each of the paper's strains (the claims table's
mechanism column), where the suite's minimizers leave the symmetric branch without the minimum
check, and the size series' special points. :func:`branch_findings` returns one frozen record;
report/ only renders it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..failure import ok as _ok
from ..vocabulary import ABOUT_RTOL
from ..record import Record
from ..branches.records import Branches, FoldScaling, Mechanism, UncheckedRun
from .branch_study import DIAGRAM_SCENES, UNCHECKED_MINIMIZERS

POINTS = ("fold_stable", "pitchfork", "fold_symmetric")
#: the bisected event each special point is checked against (None: no bisected counterpart)
BISECTED = {"fold_stable": "eps_vanish", "pitchfork": "eps_symmetry_break", "fold_symmetric": None}
#: the paper's strain resolution: its pushes (Table 1; the paper keeps each push within 1 %)
PAPER_PUSH = 0.01
#: the paper's values drawn on the diagrams
PAPER_VALUES = {"one-point": 0.06, "stiff-one-point": 0.10}


@dataclass(frozen=True)
class BracketCheck(Record):
    """One special point of one scene beside its bisected event: ``inside`` is None when there is
    no bracket to compare; ``offset`` the distance outside it (strain, 0 inside); ``note`` why."""

    TUPLES = ("bracket",)

    scene: str
    point: str
    value: float | None
    error: float | None
    residual: float | None
    event: str | None
    bracket: tuple | None
    inside: bool | None
    offset: float
    note: str


def bracket_check(scene: str, point: str, record: Branches | None, analysis) -> BracketCheck:
    """``record.point(point)`` against the bisected ``BISECTED[point]`` of ``analysis``. Outside above
    the vanishing bracket: the rows, counted by a geometric threshold (validation.analysis.order), dropped
    on the stable branch just before it ends."""
    sp = None if record is None else record.point(point)
    event = BISECTED[point]
    ev = getattr(analysis, event) if (event and _ok(analysis)) else None
    val = None if sp is None else sp.value
    err = None if sp is None else sp.error
    res = None if sp is None else sp.residual
    if sp is None or ev is None:
        why = ("no fold: the rows drop continuously along a stable branch"
               if sp is None and point == "fold_stable" and record is not None
               and record.vanish_pushes
               else "no such point" if sp is None else
               "no bisected counterpart" if event is None else f"{event} not bisected")
        return BracketCheck(scene, point, val, err, res, event,
                            None if ev is None else tuple(ev.bracket), None, 0.0, why)
    lo, hi = ev.bracket
    if lo <= val <= hi:
        return BracketCheck(scene, point, val, err, res, event, (lo, hi), True, 0.0, "inside")
    off = val - hi if val > hi else val - lo
    note = (f"{off:.2g} above the bracket: the bisection's event is read off a geometric "
            "threshold (rows counted by clustering y), which the stable branch crosses just "
            "before it ends" if val > hi else
            f"{-off:.2g} below the bracket: at the bracket's lower end the packing is already past "
            "this fold, on the branch it jumped to, and still has all its rows; they drop later")
    return BracketCheck(scene, point, val, err, res, event, (lo, hi), False, off, note)


def mechanism(paper_value, record: Branches, push=None, rel_tol=None) -> Mechanism:
    """Which special point of ``record`` produces the paper's ``paper_value``
    (a strain): every fold of the path, fold_stable, the pitchfork, fold_symmetric and, with the
    paper's ``push`` (its strain resolution, e.g. 0.01), the first push after each of them (a
    protocol of pushes records an event at the first push beyond it). Returns the nearest as a
    :class:`Mechanism` (``explains``: within rel_tol, default the claims' 10 %)."""
    rel_tol = ABOUT_RTOL if rel_tol is None else rel_tol
    cands = {}
    for key in ("fold_stable", "pitchfork", "fold_symmetric"):
        if record.point(key) is not None:
            cands[key] = record.point(key).value
    for k, f in enumerate(record.folds):
        cands.setdefault(f"fold {k + 1} of the path", f.value)
    if push:
        for key, v in list(cands.items()):
            cands[f"first {100 * push:g} % push after {key}"] = push * math.floor(v / push + 1.0)
    if not cands:
        return Mechanism(None, None, None, False, {})
    best = min(cands, key=lambda k: abs(cands[k] - paper_value))
    dist = abs(cands[best] - paper_value) / abs(paper_value)
    return Mechanism(best, cands[best], dist, bool(dist <= rel_tol), cands)


def mechanism_text(paper_value: float, record, push=PAPER_PUSH) -> str | None:
    """The mechanism column of a claim of strain ``paper_value``: the nearest special point of the
    branch ``record`` (or the first ``push`` after one) and whether it explains the value (within
    the claims' 10 %), with the numbers."""
    if not _ok(record):
        return None
    m = mechanism(paper_value, record, push)
    if m.candidate is None:
        return "no special point located"
    folds = ", ".join(f"{100 * f.value:.3f}" for f in record.folds)
    pts = ", ".join([f"{k} {100 * record.point(k).value:.3f} %" for k in POINTS
                     if record.point(k) is not None]
                    or [f"folds of the path {folds} %"])
    where = (f"{m.candidate} = {100 * m.value:.3f} %; the paper's value lies "
             f"{100 * m.relative_distance:.1f} % from it")
    if m.explains:
        return f"{where} (special points: {pts})"
    return f"no branch explains it: nearest {where} (special points: {pts})"


@dataclass(frozen=True)
class Mechanisms:
    """The mechanism of a strain claim, from the branch records at the main size (scene name ->
    :class:`Branches`) and the size series ({m: Branches}); called by validation.paper.claims."""

    records: dict
    sizes: dict = field(default_factory=dict)

    def __call__(self, scene: str, paper_value: float, push=PAPER_PUSH) -> str | None:
        return mechanism_text(paper_value, self.records.get(scene), push)

    def size_text(self) -> str | None:
        vals = {m: r.fold_stable.value for m, r in sorted(self.sizes.items())
                if _ok(r) and r.fold_stable is not None}
        if len(vals) < 2:
            return None
        v = list(vals.values())
        return (f"the branch of minima itself ends (fold_stable, continuation) at "
                f"{100 * min(v):.2f} .. {100 * max(v):.2f} % over m = {min(vals)}..{max(vals)}: the "
                "size dependence is the stable branch's, not the protocol's")


def unchecked_row(records: dict, main: Branches | None) -> dict | None:
    """The claims row of the saddle-branch demonstration: for each minimizer (``records``:
    minimizer -> :class:`UncheckedRun`) the pushes between which it leaves the symmetric
    branch and where the energy first drops, against the pitchfork and fold_symmetric of ``main``
    (the one-point branch record). Verdict "new"; the reason says whether the expectation (the
    unchecked minimizers ride the saddle branch to fold_symmetric) holds."""
    runs = {mz: r for mz, r in records.items() if _ok(r)}
    if not runs or not _ok(main) or main.pitchfork is None:
        return None
    pf = main.pitchfork.value
    fs = None if main.fold_symmetric is None else main.fold_symmetric.value
    fst = None if main.fold_stable is None else main.fold_stable.value
    parts, reached, after = [], [], []
    for mz, r in runs.items():
        left, drop = r.left_symmetry, r.first_drop
        txt = f"{mz}: leaves the symmetric branch in " + (
            "never" if left is None else f"[{100 * left[0]:.1f}, {100 * left[1]:.1f}] %")
        txt += ", energy drops in " + ("none" if drop is None else
                                       f"[{100 * drop[0]:.1f}, {100 * drop[1]:.1f}] %")
        parts.append(txt)
        if left is not None:
            after.append(left[1] - pf)
        reached.append(fs is not None and drop is not None and drop[0] <= fs <= drop[1] + 1e-12)
    step = next(iter(runs.values())).scene["strain_step"]
    m = next(iter(runs.values())).scene["m"]
    exp = ("expected: without the check they ride the saddle branch to fold_symmetric"
           + ("" if fs is None else f" = {100 * fs:.3f} %"))
    if all(reached):
        found = "measured: they do, the expectation holds"
    else:
        found = ("measured: they leave the saddle branch "
                 + (f"{100 * min(after):.1f}-{100 * max(after):.1f} % after the pitchfork" if after
                    else "never")
                 + (" and vanish in the push across the stable path's fold_stable = "
                    f"{100 * fst:.3f} %" if fst is not None and all(
                        r.first_drop and r.first_drop[0] <= fst <= r.first_drop[1]
                        for r in runs.values()) else "")
                 + "; none reaches fold_symmetric: the expectation is contradicted (jitter 0: "
                 "only round-off breaks the symmetry, and it suffices)")
    return dict(claim=f"the suite's minimizers without the minimum check, from the exactly "
                f"symmetric start (one-point, m = {m}, {100 * step:g} % pushes)",
                paper="not discussed", theory=None, suite="; ".join(parts),
                bracket_or_error=f"pitchfork {100 * pf:.4f} %" + (
                    "" if fs is None else f", fold_symmetric {100 * fs:.4f} %"),
                verdict="new", reason=f"{exp}; {found}; the branch: the mirror-symmetric saddle "
                                      "branch from the pitchfork")


@dataclass(frozen=True)
class BranchFindings(Record):
    """``records``: scene name -> :class:`Branches` at the main size; ``checks``: every scene's
    BracketChecks; ``sizes``: m -> Branches of the size series (in size order); ``marks``:
    diagram scene -> {label: strain or (lo, hi)}; ``unchecked``: minimizer ->
    :class:`UncheckedRun`; ``errors``: label -> text."""

    NESTED = {"records": ("dict", Branches), "checks": ("tuple", BracketCheck),
              "sizes": ("dict", Branches), "unchecked": ("dict", UncheckedRun)}
    KEYED = {"sizes": int}
    TUPLES = ("marks",)

    main_m: int
    records: dict
    checks: tuple
    sizes: dict
    marks: dict
    unchecked: dict
    errors: dict

    @property
    def mechanisms(self) -> Mechanisms:
        return Mechanisms(self.records, dict(self.sizes))

    def scaling(self, scene: str) -> FoldScaling | None:
        r = self.records.get(scene)
        return None if r is None else r.fold_scaling


def diagram_marks(scene: str, analysis) -> dict:
    """What a bifurcation diagram draws besides the branches: the paper's value and the bisected
    symmetry loss, split and vanishing brackets."""
    out = {}
    if scene in PAPER_VALUES:
        out[f"paper ~{100 * PAPER_VALUES[scene]:g} %"] = PAPER_VALUES[scene]
    if _ok(analysis):
        for key, label in (("eps_symmetry_break", "bisected: symmetry lost"),
                           ("eps_split", "bisected: split"), ("eps_vanish", "bisected: vanish")):
            ev = getattr(analysis, key)
            if ev:
                out[label] = tuple(ev.bracket)
    return out


def branch_findings(plan, results: dict, study: dict) -> BranchFindings:
    """The :class:`BranchFindings` of a plan's scene ``results`` and its branch ``study``
    (validation.paper.branch_study.compute_branch_study)."""
    records, errors, checks = {}, {}, []
    analyses = dict(results) | {"perfect": study.get("analysis-perfect")}
    for lab, r in study.items():
        if not _ok(r):
            errors[lab] = "not computed" if r is None else r.error
    for lab, r in study.items():
        if lab.startswith("branches-") and not lab.startswith("branches-size-") and _ok(r):
            records[lab[len("branches-"):]] = r
    for name, r in records.items():
        checks += [bracket_check(name, p, r, analyses.get(name)) for p in POINTS]
    sizes = []
    for m in plan.sizes:
        r = records.get("one-point") if m == plan.main_m else study.get(f"branches-size-m{m}")
        if _ok(r):
            sizes.append((m, r))
            if m != plan.main_m:
                checks += [bracket_check(f"one-point m = {m}", p, r,  # fold_symmetric: in sizes
                                         results.get(plan.size_label(m))) for p in POINTS
                           if BISECTED[p]]
    marks = {n: diagram_marks(n, analyses.get(n)) for n in DIAGRAM_SCENES if n in records}
    unchecked = {mz: study.get(f"unchecked-{mz}") for mz in UNCHECKED_MINIMIZERS
                 if _ok(study.get(f"unchecked-{mz}"))}
    return BranchFindings(plan.main_m, records, tuple(checks), dict(sorted(sizes)), marks,
                          unchecked, errors)
