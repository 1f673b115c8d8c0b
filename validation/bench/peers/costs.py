"""Where the suite's sweep spends its time (``vacfrac bench costs`` -> costs.json): every costly
event of the relaxer counted and timed, per size, beside the peers' cost per force evaluation.

The sweeps are the peers' comparison sweeps (``validation.bench.peers.sizes.SIZE_SWEEPS``: one-point,
m = 20 / 100 / 317, 0-10 / 0-3 / 0-1 %), run once each with the kernels warmed up. While a sweep
runs, :func:`instrumented` wraps the relaxer's costly calls with a wall clock (this measures;
it changes no number: the instrumented sweep's energies and positions equal an uninstrumented
one's bit for bit, tests/validation/bench/peers/test_costs.py):

Definitions

factor_ok, factor_failed
    numeric factorizations of the Hessian (plus any shift) that succeeded or found a
    non-positive pivot (``sim.linalg.factor.Factor``; a failed one is a rung of the shift ladder or a
    minimum check that found a saddle); banded or CHOLMOD, with the pattern's ordering and
    symbolic analysis when it is new.
solve
    one solve with a factor: a Newton or chord step, an L-BFGS preconditioner application, the
    tangent predictor.
hessian
    assembling the Hessian's triplets (``sim.forcefield.hessian_triplets``).
pattern
    a new sparse pattern: its ordering and lower structure (``sim.linalg.sparsity.SparsePattern``).
force_eval
    a line-search trial: positions, pair list when needed, energy and forces
    (``sim.minimizers.newton.trial_point``; Newton and the L-BFGS phase). FIRE fallbacks and slides off
    saddles evaluate forces too: they are in the sweep's force evaluations, not timed here.
other
    the wall time not inside any of the above: Python between the calls, the pair lists of
    starts, predictors, records.

Each size's row: per event the count, the seconds and the seconds per call; the sweep's wall
time, force evaluations and iterations; per push the same counts; and, where a peers file of the
same sweep exists, the fastest converging peer's time, force evaluations and seconds per force
evaluation.
"""
from __future__ import annotations

import contextlib
import json
import time
from dataclasses import replace
from pathlib import Path

import sim.linalg.factor as fac
import sim.minimizers.newton as newton
import sim.linalg.sparsity as sparsity
from sim.protocol import run

from ..machine import header
from ..records import CostsResult, PeersResult, read_bench
from ..suite.scaling import loglog_fit
from .sizes import SIZE_SWEEPS, peers_file_name
from ..suite.sweep import sweep_numbers, sweep_scene, warm_up, warm_up_kernels

OPERATIONS = ("factor_ok", "factor_failed", "solve", "hessian", "pattern", "force_eval")


class Ledger:
    """Counts and seconds of each event of OPERATIONS (plain ints and floats)."""

    def __init__(self):
        self.count = dict.fromkeys(OPERATIONS, 0)
        self.seconds = dict.fromkeys(OPERATIONS, 0.0)

    def add(self, event, seconds):
        self.count[event] += 1
        self.seconds[event] += seconds

    def snapshot(self):
        return dict(self.count), dict(self.seconds)


@contextlib.contextmanager
def instrumented(ledger: Ledger):
    """Time the relaxer's costly calls into ``ledger`` while inside; everything is restored on
    exit. Not re-entrant and not thread-safe: one instrumented sweep per process at a time."""
    clock = time.perf_counter
    saved = [(fac.Factor, "__init__", fac.Factor.__init__), (fac.Factor, "solve", fac.Factor.solve),
             (sparsity.SparsePattern, "__init__", sparsity.SparsePattern.__init__),
             (fac, "hessian_triplets", fac.hessian_triplets), (newton, "trial_point", newton.trial_point)]
    init = fac.Factor.__init__

    def factor_init(self, *a, **k):
        t, inner = clock(), ledger.seconds["pattern"]  # a new pattern inside is its own event
        init(self, *a, **k)
        ledger.add("factor_ok" if self.positive_definite else "factor_failed",
                   clock() - t - (ledger.seconds["pattern"] - inner))

    def timed(event, fn):  # a function or a method (self is the first of *a)
        def call(*a, **k):
            t = clock()
            out = fn(*a, **k)
            ledger.add(event, clock() - t)
            return out
        return call

    fac.Factor.__init__ = factor_init
    fac.Factor.solve = timed("solve", fac.Factor.solve)
    sparsity.SparsePattern.__init__ = timed("pattern", sparsity.SparsePattern.__init__)
    fac.hessian_triplets = timed("hessian", fac.hessian_triplets)
    newton.trial_point = timed("force_eval", newton.trial_point)
    try:
        yield ledger
    finally:
        for owner, name, original in saved:
            setattr(owner, name, original)


def sweep_costs(m, strain_max, progress=None):
    """One instrumented sweep of the one-point scene of size ``m`` from 0 to ``strain_max``
    (the peers' comparison sweep). Returns (row dict as in the module docstring, SweepState)."""
    say = progress or (lambda msg: None)
    scene = sweep_scene("one-point", m, strain_max=strain_max)
    ledger = Ledger()
    pushes = []
    last = [ledger.snapshot(), None]  # the counts and the clock at the end of the last push

    def tick(state):
        (c0, s0), t0 = last
        c1, s1 = ledger.snapshot()
        now = time.perf_counter()
        st = state.steps[-1]
        pushes.append(dict(strain=st.strain, wall_s=now - t0, n_iter=st.n_iter,
                           force_evaluations=st.n_force_evals,
                           **{e: c1[e] - c0[e] for e in OPERATIONS},
                           seconds={e: s1[e] - s0[e] for e in OPERATIONS}))
        last[:] = [(c1, s1), now]
        say(f"m={m} {100 * st.strain:.2f} %: {now - t0:.2f} s, {c1['solve'] - c0['solve']} solves, "
            f"{c1['factor_ok'] - c0['factor_ok']}+{c1['factor_failed'] - c0['factor_failed']} "
            "factorizations (ok+failed)")

    with instrumented(ledger):
        t0 = last[1] = time.perf_counter()
        state = run(scene, progress=tick)
        wall = time.perf_counter() - t0
    count, seconds = ledger.snapshot()
    timed = sum(seconds.values())
    events = {e: dict(count=count[e], seconds=seconds[e],
                      seconds_per_call=seconds[e] / count[e] if count[e] else None) for e in OPERATIONS}
    events["other"] = dict(count=None, seconds=wall - timed, seconds_per_call=None)
    nums = sweep_numbers(state)
    row = dict(m=scene.m, N=scene.n_particles, strain_max=strain_max, pushes=len(state.steps),
               wall_s=wall, force_evaluations=nums["force_evaluations"],
               iterations=nums["iterations"], all_minima=nums["all_minima"],
               final_energy=nums["final_energy"], events=events, per_push=pushes)
    return row, state


def peer_row(rec) -> dict | None:
    """The fastest converging peer setting of a peers record (PeersResult): label, wall_s,
    force_evaluations, seconds_per_force_eval, suite_wall_s, and ``setting``: its run record's
    peer, pair_style, min_style, timestep and line (what it takes to run it again; None where
    the record has no such run); None when none converged."""
    if not isinstance(rec, PeersResult) or rec.fastest_peer is None:
        return None
    label = rec.fastest_peer["label"]
    for r in rec.rows:
        if r.get("label") == label and r.get("status") == "ok":
            fe = r["force_evaluations"]
            run_ = next((x for x in (rec.peers.get(r.get("peer")) or {}).get("runs", [])
                         if x.get("label") == label), None)
            setting = None if run_ is None else {k: run_.get(k) for k in (
                "peer", "pair_style", "min_style", "timestep", "line")}
            return dict(label=label, wall_s=r["wall_s_median"], force_evaluations=fe,
                        seconds_per_force_eval=r["wall_s_median"] / fe if fe else None,
                        suite_wall_s=rec.suite["wall_s_median"], setting=setting)
    return None


def peers_file_row(folder, m, strain_max):
    """:func:`peer_row` of the committed peers file of this sweep in ``folder`` (its name added
    as ``file``), or None."""
    path = Path(folder) / peers_file_name(m, strain_max)
    if not path.is_file():
        return None
    row = peer_row(read_bench(json.loads(path.read_text(encoding="utf-8"))))
    return None if row is None else row | dict(file=path.name)


def with_peers(d: CostsResult, records: dict) -> CostsResult:
    """``d`` with each size's peer taken from ``records`` (file stem -> benchmark record, as the
    report reads report/out/bench/), where the peers file of that sweep is among them: a peers
    file measured again after the costs run is the one shown. Sizes without one keep theirs."""
    rows = []
    for r in d.rows:
        name = peers_file_name(r["m"], r["strain_max"])
        row = peer_row(records.get(name[:-len(".json")]))
        rows.append(r if row is None else r | dict(peer=row | dict(file=name)))
    return replace(d, rows=rows)


def costs_benchmark(sweeps=SIZE_SWEEPS, peers_dir=None, progress=None) -> CostsResult:
    """``vacfrac bench costs``: :func:`sweep_costs` of each (m, strain_max) of ``sweeps``, with the
    fastest converging peer of the committed peers file of that sweep in ``peers_dir`` (None: no
    peers). One :class:`~validation.bench.records.CostsResult`."""
    say = progress or (lambda msg: None)
    head = header()
    warm_up_kernels(say)
    warm_up(sweep_scene("one-point", 20, strain_max=0.10))  # the machine, after an idle spell
    rows = []
    for m, eps in sweeps:
        say(f"== costs: one-point m={m}, 0-{100 * eps:g} %")
        row, _ = sweep_costs(m, eps, say)
        row["peer"] = None if peers_dir is None else peers_file_row(peers_dir, m, eps)
        rows.append(row)
    return CostsResult.from_json(head | dict(
        benchmark="costs", events=list(OPERATIONS) + ["other"], rows=rows,
        definitions=__doc__[__doc__.index("Definitions"):].strip()))


def cost_growth(d: CostsResult) -> dict:
    """How each unit cost grows with N over the sizes of ``d`` (least-squares exponent of seconds
    per call against N: factor_ok, solve, force_eval, and ``peer_force_eval`` where the peer was
    there), and the peer's force evaluations per suite solve at each size (``peer_evals_per_solve``,
    m -> ratio): the two factors whose product is the lead."""
    out = {}
    for e in ("factor_ok", "solve", "force_eval"):
        pts = [(r["N"], r["events"][e]["seconds_per_call"]) for r in d.rows
               if r["events"][e]["seconds_per_call"]]
        if len(pts) >= 2:
            out[e] = loglog_fit(*zip(*pts))["exponent"]
    peer = [(r["N"], r["peer"]["seconds_per_force_eval"]) for r in d.rows
            if r.get("peer") and r["peer"].get("seconds_per_force_eval")]
    if len(peer) >= 2:
        out["peer_force_eval"] = loglog_fit(*zip(*peer))["exponent"]
    out["peer_evals_per_solve"] = {r["m"]: r["peer"]["force_evaluations"] / r["events"]["solve"]["count"]
                                   for r in d.rows if r.get("peer") and r["events"]["solve"]["count"]}
    return out
