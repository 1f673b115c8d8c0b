"""validation.bench.peers.costs: the instrumented sweep changes no number, its ledger adds up (per push
to the totals, nested timers within the wall time), every verified minimum is one successful
factorization, and the relaxer's functions are restored afterwards; the report renders it."""
import numpy as np
import pytest

import sim.linalg.factor as fac
import sim.minimizers.newton as newton
import sim.linalg.sparsity as sparsity
from sim.protocol import run
from report.cli.bench_tables import costs_table
from validation.bench.peers.costs import OPERATIONS, Ledger, instrumented, sweep_costs
from validation.bench.records import CostsResult
from validation.bench.suite.sweep import sweep_scene


@pytest.mark.parametrize("m, eps", [(8, 0.03), (40, 0.003)])  # the banded path; CHOLMOD's (m > 37)
def test_instrumented_sweep_is_bit_identical_and_adds_up(m, eps):
    plain = run(sweep_scene("one-point", m, strain_max=eps))
    row, state = sweep_costs(m, eps)
    assert [s.energy for s in state.steps] == [s.energy for s in plain.steps]
    assert np.array_equal(state.pos_n2, plain.pos_n2)
    ev = row["events"]
    assert row["pushes"] == len(plain.steps) == len(row["per_push"])
    for e in OPERATIONS:  # the pushes' counts and seconds add up to the sweep's
        assert sum(p[e] for p in row["per_push"]) == ev[e]["count"]
        assert sum(p["seconds"][e] for p in row["per_push"]) == pytest.approx(ev[e]["seconds"])
    # every verified minimum is certified by one successful Cholesky; Newton solves with them
    assert row["all_minima"] is True
    assert ev["factor_ok"]["count"] >= row["pushes"]
    assert ev["solve"]["count"] >= row["pushes"]
    assert ev["hessian"]["count"] >= row["pushes"]
    assert 0 < ev["force_eval"]["count"] <= row["force_evaluations"]
    # the timers are nested inside the wall clock: what is left over is not negative
    timed = sum(ev[e]["seconds"] for e in OPERATIONS)
    assert timed <= row["wall_s"] and ev["other"]["seconds"] == pytest.approx(row["wall_s"] - timed)
    if m > 37:
        assert ev["pattern"]["count"] >= 1  # the sparse path made at least its first pattern


def test_the_relaxer_is_restored_after_instrumenting():
    before = (fac.Factor.__init__, fac.Factor.solve, sparsity.SparsePattern.__init__,
              fac.hessian_triplets, newton.trial_point)
    ledger = Ledger()
    with pytest.raises(RuntimeError):
        with instrumented(ledger):
            assert fac.Factor.solve is not before[1]
            raise RuntimeError("interrupted")
    assert (fac.Factor.__init__, fac.Factor.solve, sparsity.SparsePattern.__init__,
            fac.hessian_triplets, newton.trial_point) == before


def _record():
    row, _ = sweep_costs(8, 0.02)
    row["peer"] = dict(label="peer", wall_s=1.0, force_evaluations=1000,
                       seconds_per_force_eval=1e-3, suite_wall_s=0.1, file="peers.json")
    return CostsResult.from_json(dict(date="d", machine={}, versions={}, blas="none",
                                      benchmark="costs", events=list(OPERATIONS) + ["other"],
                                      rows=[row], definitions="Definitions"))


def test_costs_render_as_table_markdown_and_figure():
    from report.figures.bench import fig_costs
    from report.sections.bench import costs_markdown
    d = _record()
    assert CostsResult.from_json(d.to_json()) == d
    assert "m=8 N=" in costs_table(d)
    md = "\n".join(costs_markdown(d))
    assert "Where the suite's time goes" in md and "1000 force evaluations" in md
    fig = fig_costs(d)
    bars = fig.axes[0].patches
    assert len(bars) == len(d.events)  # one stacked segment per event, one size
    assert sum(b.get_height() for b in bars) == pytest.approx(100.0)


def test_cost_growth_recovers_manufactured_power_laws():
    from validation.bench.peers.costs import cost_growth
    rows = []
    for m, n in ((20, 370), (100, 9850), (317, 100013)):
        ev = {e: dict(count=10, seconds=1.0, seconds_per_call=None) for e in OPERATIONS}
        ev["factor_ok"]["seconds_per_call"] = 2e-7 * n ** 1.5
        ev["solve"]["seconds_per_call"] = 3e-8 * n ** 1.25
        ev["force_eval"]["seconds_per_call"] = 4e-8 * n
        ev["solve"]["count"] = 100
        rows.append(dict(m=m, N=n, events=ev, peer=dict(seconds_per_force_eval=1e-7 * n ** 1.1,
                                                         force_evaluations=1000 * m)))
    d = CostsResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="costs",
                                   events=list(OPERATIONS), rows=rows, definitions=""))
    g = cost_growth(d)
    assert g["factor_ok"] == pytest.approx(1.5) and g["solve"] == pytest.approx(1.25)
    assert g["force_eval"] == pytest.approx(1.0) and g["peer_force_eval"] == pytest.approx(1.1)
    assert g["peer_evals_per_solve"] == {20: 200.0, 100: 1000.0, 317: 3170.0}


def test_the_report_shows_the_peers_file_as_it_is_now():
    """A peers file measured again after the costs run replaces the costs record's snapshot."""
    import json

    from validation.bench.peers.costs import with_peers
    from validation.bench.records import read_bench
    from report.paths import BENCH_DIR
    peers20 = read_bench(json.loads((BENCH_DIR / "peers.json").read_text()))
    d = _record()
    row = dict(d.rows[0], m=20, strain_max=0.10)
    d = CostsResult.from_json(dict(d.to_json(), rows=[row]))
    fresh = with_peers(d, {"peers": peers20})
    p = fresh.rows[0]["peer"]
    assert p["label"] == peers20.fastest_peer["label"] and p["file"] == "peers.json"
    assert p["wall_s"] == peers20.fastest_peer["wall_s_median"]
    assert p["seconds_per_force_eval"] == pytest.approx(p["wall_s"] / p["force_evaluations"])
    assert with_peers(d, {}).rows[0]["peer"] == d.rows[0]["peer"]  # no file: the snapshot stays
