"""The paper's Table 1 rerun: eps_c against the termination tolerance tau and the step size s of
its steepest descent (m = 20, n = 19, one-point vacancy), beside the converged minimizer.

The paper reports eps_c in whole per cent and keeps "the variation of the height ... within 1 %
in each push", so its observable is read here as: the strain of the first push after which the
vacancy is gone (the rows have dropped), with pushes of ``PAPER_PUSH`` = 1 %. The same scenes are
also bisected (bracket below one push) to separate the push discretisation from the relaxation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.scene import named_scene

from ..analysis.records import EventValue
from ..failure import ok
from ..record import Record
from ..vocabulary import EVENTS, PAPER_PUSH

#: The paper's Table 1 (m = 20, n = 19): tau (at s = 0.001) and s (at tau = 0.001) against eps_c.
#: (Its s column lists 0.001 and 0.005 twice, with different eps_c; the first of each is kept.)
PAPER_TABLE1_TAU = {0.001: 0.07, 0.005: 0.08, 0.01: 0.09, 0.05: 0.09, 0.1: 0.10}
PAPER_TABLE1_S = {0.0005: 0.08, 0.001: 0.09, 0.005: 0.08}

#: cap on iterations of one steepest-descent relaxation; a relaxation stopped by it is recorded
#: (allow_unconverged) and counted in the table, never hidden.
SD_MAX_ITER = 20000


def table1_scenes(m: int = 20, push: float = PAPER_PUSH) -> dict:
    """name -> Scene: sd at each tau (s = 0.001) and each s (tau = 0.001), and newton (tol_abs 1e-9)
    at the same push."""
    base = dict(m=None if m == 20 else m, strain_step=push, strain_max=0.25, stop="after_drop",
                stop_after=3)
    out = {}
    for tau in PAPER_TABLE1_TAU:
        out[f"table1-tau{tau:g}"] = named_scene(
            "one-point", minimizer="sd", tol_abs=None, tol_rel=tau, step_size=0.001,
            allow_unconverged=True, max_iter=SD_MAX_ITER, **base)
    for s in PAPER_TABLE1_S:
        if s == 0.001:
            continue  # the tau = 0.001 scene already has s = 0.001
        out[f"table1-s{s:g}"] = named_scene(
            "one-point", minimizer="sd", tol_abs=None, tol_rel=0.001, step_size=s,
            allow_unconverged=True, max_iter=SD_MAX_ITER, **base)
    out["table1-newton"] = named_scene("one-point", **base)
    return out


def paper_protocol_scene(m: int):
    """The size series (one-point vacancy, n = m - 1, 0.1 % pushes) relaxed as the paper did:
    steepest descent with s = 1e-3 R stopped at tau = 1e-3, no check that a state is a minimum.
    It tells whether the size dependence of eps_c comes from the relaxation protocol."""
    return named_scene("one-point", m=m, minimizer="sd", tol_abs=None, tol_rel=0.001,
                       step_size=0.001, verify=False, allow_unconverged=True)


def first_push_gone(result) -> float | None:
    """Strain of the first recorded push whose state has fewer rows than the start (the vacancy
    has vanished), or None."""
    steps = result.steps
    if not steps:
        return None
    r0 = steps[0].get("n_rows")
    for s in steps:
        if s.get("n_rows") is not None and s["n_rows"] < r0:
            return s["strain"]
    return None


def table1_rows(results: dict) -> list[dict]:
    """One row per scene of :func:`table1_scenes` found in ``results`` (any keys): minimizer, tau, s,
    push, the paper's eps_c, the first push at which the vacancy is gone, the bisected bracket of
    the vanishing, and how many relaxations hit the iteration cap."""
    rows = []
    for r in results.values():
        sc = r.scene
        if sc["name"] != "one-point" or abs(sc["strain_step"] - PAPER_PUSH) > 1e-12:
            continue
        tau, s = sc["tol_rel"], sc["step_size"]
        paper = paper_value(tau, s) if sc["minimizer"] == "sd" else None
        va = r.eps_vanish
        rows.append(dict(
            minimizer=sc["minimizer"], tau=tau if sc["minimizer"] == "sd" else None,
            s=s if sc["minimizer"] == "sd" else None, tol_abs=sc["tol_abs"], push=sc["strain_step"],
            paper=paper, first_push_gone=first_push_gone(r),
            vanish_bracket=None if va is None else list(va.bracket),
            capped=capped(r),
            n_steps=len(r.steps)))
    rows.sort(key=lambda x: (x["minimizer"] != "sd", x["s"] or 0, x["tau"] or 0))
    return rows


def paper_value(tau, s) -> float | None:
    """The paper's eps_c at a (tau, s) point of its Table 1 (tau varied at s = 0.001, s varied at
    tau = 0.001), or None."""
    if abs(s - 0.001) < 1e-12 and tau in PAPER_TABLE1_TAU:
        return PAPER_TABLE1_TAU[tau]
    if abs(tau - 0.001) < 1e-12 and s in PAPER_TABLE1_S:
        return PAPER_TABLE1_S[s]
    return None


def capped(result) -> int:
    """How many relaxations of a result stopped at the iteration cap."""
    return sum(1 for x in result.steps if x.get("n_iter", 0) >= result.scene["max_iter"])


#: Table-1 events, in the order the rerun shows them.
TABLE1_EVENTS = ("split", "vanish", "instability")


@dataclass(frozen=True)
class Table1Run(Record):
    """One run of the Table-1 rerun: ``label``, ``tau``, ``s`` (None for a newton reference), the
    paper's eps_c there (``paper``), ``error`` (text) when the run failed or is not in the report;
    else its push, first push without the vacancy, the bisected events (``events``: name ->
    validation.analysis.records.EventValue or None, for every event of validation.vocabulary.EVENTS), and how many of
    its ``n_steps`` relaxations hit the iteration cap."""

    NESTED = {"events": ("dict", EventValue)}

    label: str
    tau: float | None
    s: float | None
    paper: float | None
    error: str | None
    push: float | None = None
    first_push_gone: float | None = None
    events: dict[str, EventValue | None] | None = None
    capped: int | None = None
    n_steps: int | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    def event(self, name):
        return (self.events or {}).get(name)


def table1_run(label, result, tau=None, s=None) -> Table1Run:
    """The :class:`Table1Run` of an analysis result (None: not computed)."""
    paper = None if tau is None else paper_value(tau, s)
    if not ok(result):
        return Table1Run(label, tau, s, paper,
                         "not computed" if result is None else f"failed: {result.error}")
    return Table1Run(label, tau, s, paper, None, push=result.scene["strain_step"],
                     first_push_gone=first_push_gone(result),
                     events={e: result.event_value(e) for e in EVENTS},
                     capped=capped(result), n_steps=len(result.steps))


@dataclass(frozen=True)
class EventSpan(Record):
    """How far one event moves over the grid: lowest and highest value, their spread, the widest
    bracket, and ``moves`` = spread above two bracket widths."""

    event: str
    low: float
    high: float
    spread: float
    width: float
    moves: bool


@dataclass(frozen=True)
class ReferenceComparison(Record):
    """A converged newton reference against the grid: its split and vanish events, which of the two
    lies closer to the text's "about 6 %" (None without either), and per event the range of
    (steepest descent - newton) over the grid (``differences``: event -> (min, max))."""

    NESTED = {"split": EventValue, "vanish": EventValue}
    TUPLES = ("differences",)

    label: str
    split: EventValue | None
    vanish: EventValue | None
    closer_to_six: str | None
    differences: dict


@dataclass(frozen=True)
class Table1Comparison(Record):
    """Which observable and event the paper's Table-1 numbers correspond to: ``n_points`` grid
    points with a paper value and a result, ``n_same_push`` of them whose first push without the
    vacancy equals the paper's value (within half a push of ``push``), ``deviations`` (event -> mean
    |eps_sd - eps_paper| over the points, for events seen at every point) and the ``closest`` event,
    ``spans`` of split and vanish, the ``failed`` points (tau, s, error) and the references."""

    NESTED = {"spans": ("tuple", EventSpan), "references": ("tuple", ReferenceComparison)}
    TUPLES = ("failed",)

    n_points: int
    n_same_push: int
    push: float | None
    deviations: dict
    closest: str | None
    spans: tuple[EventSpan, ...]
    failed: tuple
    references: tuple[ReferenceComparison, ...]


def compare_table1(grid, references) -> Table1Comparison:
    """The :class:`Table1Comparison` of the grid runs and reference runs (:class:`Table1Run`)."""
    pairs = [r for r in grid if r.paper is not None and r.ok]
    failed = tuple((r.tau, r.s, r.error.removeprefix("failed: ")) for r in grid
                   if r.error is not None and r.error != "not computed")
    same = sum(1 for r in pairs if r.first_push_gone is not None
               and abs(r.first_push_gone - r.paper) <= 0.5 * r.push + 1e-12)
    dev = {}
    for e in EVENTS:
        d = [abs(r.event(e).value - r.paper) for r in pairs if r.event(e)]
        if pairs and len(d) == len(pairs):
            dev[e] = float(np.mean(d))
    spans = []
    for e in ("split", "vanish"):
        got = [r.event(e) for r in pairs if r.event(e)]
        if got:
            vals = [x.value for x in got]
            spread = max(vals) - min(vals)
            width = max(x.bracket[1] - x.bracket[0] for x in got)
            spans.append(EventSpan(e, min(vals), max(vals), spread, width, spread > 2 * width))
    refs = []
    for ref in references:
        if not ref.ok:
            continue
        sp, va = ref.event("split"), ref.event("vanish")
        near = [(abs(ev.value - 0.06), name) for name, ev in (("split", sp), ("vanish", va)) if ev]
        diffs = {}
        for e, ev in (("split", sp), ("vanish", va)):
            d = [r.event(e).value - ev.value for r in pairs if ev and r.event(e)]
            if d:
                diffs[e] = (min(d), max(d))
        refs.append(ReferenceComparison(ref.label, sp, va, min(near)[1] if near else None, diffs))
    return Table1Comparison(n_points=len(pairs), n_same_push=same, push=pairs[0].push if pairs else None,
                            deviations=dev, closest=min(dev, key=dev.get) if dev else None,
                            spans=tuple(spans), failed=failed, references=tuple(refs))
