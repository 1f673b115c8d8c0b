"""validation.bench.peers.slide: both sweeps of a size, the agreement arithmetic, the peer ratios, the
record's round trip and the report's table."""
import pytest

from report.sections.bench import slide_markdown
from validation.bench.records import SlideResult, read_bench
from report.cli.bench_tables import slide_table
from validation.bench.peers.slide import AGREE_REL, slide_row, with_peer


@pytest.fixture(scope="module")
def row():
    return slide_row(8, 0.02, tau=1e-7, repeat=2)


def test_both_sweeps_are_timed_and_agree_where_every_push_is_convex(row):
    assert row["pushes"] == 20 == len(row["rel_diff"]) == len(row["per_push_slide_s"])
    assert len(row["wall_s_default"]) == len(row["wall_s_slide"]) == 2
    assert row["speedup"] == pytest.approx(row["median_default_s"] / row["median_slide_s"])
    assert row["all_minima_default"] and row["all_minima_slide"]
    # 0-2 % at m = 8 has no rearrangement: every relaxation stays convex, nothing slides, and the
    # two kinds give the same numbers
    assert row["max_rel_diff"] == 0.0 and row["pushes_apart"] == 0 and row["slide_lower"] == 0
    assert row["force_evaluations_slide"] == row["force_evaluations_default"]
    assert max(row["rel_diff"]) <= AGREE_REL


def test_peer_ratios(row):
    peer = dict(label="lammps table fire dt=0.1", wall_s=10.0, force_evaluations=1000,
                seconds_per_force_eval=0.01, suite_wall_s=2.0, file="peers.json")
    r = with_peer(row, peer)
    assert r["ratio_default"] == pytest.approx(10.0 / row["median_default_s"])
    assert r["ratio_slide"] == pytest.approx(10.0 / row["median_slide_s"])
    assert r["ratio_slide_in_peers_run"] == pytest.approx(5.0 * row["speedup"])
    assert with_peer(row, None)["peer"] is None


def test_record_round_trip_and_rendering(row):
    peer = dict(label="lammps table fire dt=0.1", wall_s=10.0, force_evaluations=1000,
                seconds_per_force_eval=0.01, suite_wall_s=2.0, file="peers.json")
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[with_peer(row, peer), with_peer(row, None)]))
    assert read_bench(d.to_json()) == d
    text = "\n".join(slide_markdown(d))
    assert "fire_through = 1e-07" in text and "0 of 20 (0 lower)" in text
    assert f"{10.0 / row['median_default_s']:.1f}x / {10.0 / row['median_slide_s']:.1f}x" in text
    first, second = slide_table(d).splitlines()
    assert first.startswith("m=8 (N=") and f"x{5.0 * row['speedup']:.1f} scaled" in first
    assert "lammps" not in second


def test_figure_has_a_panel_per_size_and_rings_the_pushes_in_another_minimum(row):
    from report.figures.bench import fig_slide
    apart = dict(row, rel_diff=[0.0] * (row["pushes"] - 2) + [1e-6, 1e-3])
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[with_peer(row, None), with_peer(apart, None)]))
    fig = fig_slide(d)
    assert len(fig.axes) == 2
    lines = [ln.get_label() for ln in fig.axes[0].get_lines()]
    assert len(lines) == 2 and "another minimum" not in lines  # nothing apart: no rings
    rings = [ln for ln in fig.axes[1].get_lines() if ln.get_label() == "another minimum"]
    assert len(rings) == 1 and len(rings[0].get_xdata()) == 2
    assert list(fig.axes[0].get_lines()[0].get_ydata()) == row["per_push_default_s"]


@pytest.mark.parametrize("name", ["peers.json", "peers-m100-3pct.json", "peers-m317-1pct.json"])
def test_the_committed_fastest_setting_narrows_the_peers_settings_to_itself(name):
    import json

    from validation.bench.peers.costs import peer_row
    from validation.bench.peers.slide import lammps_settings
    from validation.bench.suite.sweep import sweep_scene
    from report.paths import BENCH_DIR
    rec = read_bench(json.loads((BENCH_DIR / name).read_text()))
    peer = peer_row(rec)
    st = peer["setting"]
    assert st["peer"] == "lammps" and peer["label"] == f"lammps {st['pair_style']} fire dt={st['timestep']:g}"
    got = lammps_settings(sweep_scene("one-point", rec.m, strain_max=rec.strain_max), st, 1)
    lam = got["lammps"]
    assert lam["pair_styles"] == [st["pair_style"]] and lam["min_styles"] == [st["min_style"]]
    assert lam["runs"] == [dict(min_style="fire", timestep=st["timestep"])]
    cg = lammps_settings(sweep_scene("one-point", 20), dict(st, min_style="cg", line="forcezero"), 1)
    assert [(r["min_style"], r["line"]) for r in cg["lammps"]["runs"]] == [("cg", "forcezero")]
    assert lammps_settings(sweep_scene("one-point", 20), dict(st, peer="jax"), 1) is None
    assert lammps_settings(sweep_scene("one-point", 20), None, 1) is None


def test_a_peer_in_the_run_sits_between_two_halves_of_the_suites_timing(monkeypatch):
    import validation.bench.peers.slide as sl
    calls = []
    monkeypatch.setattr(sl, "peer_in_run", lambda scene, label, setting, rep, **k: calls.append(
        (scene.m, label, setting, rep)) or dict(label=label, status="ok", wall_s_median=7.0,
                                                repeats=1, force_evaluations=10, all_converged=True))
    setting = dict(peer="lammps", pair_style="table", min_style="fire", timestep=0.1, line=None)
    r = sl.slide_row(8, 0.005, repeat=1, peer=dict(label="lammps table fire dt=0.1", setting=setting),
                     peer_repeat=1)
    assert calls == [(8, "lammps table fire dt=0.1", setting, 1)]
    assert r["repeat"] == 2 and len(r["wall_s_slide"]) == 2  # one pair before, one after
    assert r["ratio_default_in_run"] == pytest.approx(7.0 / r["median_default_s"])
    assert r["ratio_slide_in_run"] == pytest.approx(7.0 / r["median_slide_s"])
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[with_peer(r, None)]))
    assert f"{r['ratio_default_in_run']:.1f}x / {r['ratio_slide_in_run']:.1f}x" in "\n".join(
        slide_markdown(d))
    assert "in this run lammps table fire dt=0.1 7 s" in slide_table(d)


def _budget_row(peer_s, converged=True):
    return dict(m=8, N=100, strain_max=0.004, strains=[0.001, 0.002, 0.003, 0.004],
                per_push_default_s=[5.0, 1.0, 1.0, 2.0], per_push_slide_s=[3.0, 2.0, 1.0, 4.0],
                peer_in_run=dict(label="lammps table fire dt=0.1", wall_s_median=peer_s,
                                 all_converged=converged))


def test_budget_of_a_manufactured_sweep():
    from validation.bench.peers.budget import budget
    # best of both per push: 3, 1, 1, 2 (7 s); the fastest push 1 s
    b = budget(_budget_row(40.0))
    assert (b.budget_s, b.best_s, b.floor_s) == (4.0, 7.0, 4.0)
    assert b.best_ratio == pytest.approx(40.0 / 7.0) and b.floor_share == 1.0 and not b.met
    # the two slowest pushes at their best (3 + 2 s) alone exceed the 4 s budget
    assert b.over_budget_strains == (0.001, 0.004) and b.over_budget_s == 5.0
    # a 5 s budget needs three of the four pushes: the excess is spread, not in a few pushes
    spread = budget(_budget_row(50.0))
    assert spread.over_budget_strains == () and not spread.met
    met = budget(_budget_row(80.0))
    assert met.met and met.over_budget_strains == () and met.to_json()["over_budget_strains"] == []
    # no budget without a converged peer timed in the same run
    assert budget(_budget_row(40.0, converged=False)) is None
    assert budget(dict(_budget_row(40.0), peer_in_run=None)) is None


def test_budget_table_in_the_report():
    from report.sections.bench import budget_markdown
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[_budget_row(40.0), dict(_budget_row(40.0), peer_in_run=None)]))
    lines = budget_markdown(d)
    assert sum(ln.startswith("| 8 |") for ln in lines) == 1  # the row without a peer has no budget
    text = "\n".join(lines)
    assert "| 8 | 100 | lammps table fire dt=0.1, 40 s | 4 | 7 s (5.7x) | no | 4 s (100 %) |" in text
    assert "2 of 4: 0.1 %, 0.4 % (5 s)" in text


def test_budget_per_push_against_the_peer():
    from report.sections.bench import budget_markdown
    from validation.bench.peers.budget import budget
    row = _budget_row(40.0)
    row["peer_in_run"]["per_push_s"] = [6.0, 10.0, 20.0, 4.0]  # over the best 3, 1, 1, 2 s
    b = budget(row)
    assert b.per_push_ratio == (2.0, 10.0, 20.0, 2.0)
    assert b.under_target == ((0.001, 2.0), (0.004, 2.0))  # 10x itself is not under 10x
    assert budget(_budget_row(40.0)).per_push_ratio is None  # the peer did not time its pushes
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[row]))
    assert "| 2 of 4: 0.1 % 2.0x, 0.4 % 2.0x |" in "\n".join(budget_markdown(d))


def test_peer_per_push_times_are_medians_over_the_timed_runs():
    from validation.bench.peers.law import run_summary
    steps = [dict(n_force_evals=3, n_iter=2, reason="ftol")] * 2
    out = run_summary(steps, [1.0, 3.0, 2.0], [[0.4, 0.6], [1.0, 2.0], [0.5, 1.5]])
    assert out["per_push_s"] == [0.5, 1.5] and out["wall_s_median"] == 2.0
    assert "per_push_s" not in run_summary(steps, [1.0])


def test_figure_draws_the_peers_pushes_where_its_run_timed_them(row):
    from report.figures.bench import fig_slide
    timed = dict(row, peer_in_run=dict(label="lammps table fire dt=0.1", wall_s_median=1.0,
                                       per_push_s=[0.05] * row["pushes"]))
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[timed, with_peer(row, None)]))
    fig = fig_slide(d)
    peer_lines = [[ln for ln in ax.get_lines() if ln.get_label().startswith("lammps")]
                  for ax in fig.axes]
    assert len(peer_lines[0]) == 1 and list(peer_lines[0][0].get_ydata()) == [0.05] * row["pushes"]
    assert peer_lines[1] == []


def test_plain_table_names_the_budget_where_a_peer_ran():
    row = dict(_budget_row(40.0), N=100, tau=1e-7, median_default_s=7.5, median_slide_s=7.2,
               speedup=1.04, pushes=4, pushes_apart=0, slide_lower=0, max_rel_diff=0.0)
    row["peer_in_run"]["status"] = "ok"
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[row]))
    assert slide_table(d).endswith("; 10x budget 4 s: best of both per push 7 s (x5.7), floor 100 % of it")


def test_budget_table_counts_zero_pushes_under_target():
    from report.sections.bench import budget_markdown
    row = _budget_row(40.0)
    row["peer_in_run"]["per_push_s"] = [30.0, 10.0, 20.0, 40.0]  # 10x or more on every push
    d = SlideResult.from_json(dict(date="d", machine={}, versions={}, blas="none", benchmark="slide",
                                   tau=1e-7, agree_rel=AGREE_REL, definitions="Definitions",
                                   rows=[row]))
    assert budget_markdown(d)[-2].endswith("| 0 of 4 |")
