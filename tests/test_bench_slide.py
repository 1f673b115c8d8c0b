"""validation.bench.slide: both sweeps of a size, the agreement arithmetic, the peer ratios, the
record's round trip and the report's table."""
import pytest

from report.bench_text import slide_markdown
from validation.bench.records import SlideResult, read_bench
from validation.bench.slide import AGREE_REL, slide_row, slide_table, with_peer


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
    from report.bench_figures import fig_slide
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

    from validation.bench.costs import peer_row
    from validation.bench.slide import lammps_settings
    from validation.bench.sweep import sweep_scene
    from validation.paths import BENCH_DIR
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
    import validation.bench.slide as sl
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
