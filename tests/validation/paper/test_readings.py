"""validation.paper.readings: a paper value's resolution, and which reading's seeds reproduce it."""
import pytest

from sim.scene import named_scene
from validation.paper.readings import (PAPER_TABLE1, Reading, first_push, match, reading_of,
                                       scenes_of, table1_matches, table1_uncertainty, uncertainty)


def test_table1_resolution_is_its_own_spread():
    """Table 1 gives 7 % and 9 % at tau = s = 0.001: +-1 %, twice half its last digit."""
    u, why = table1_uncertainty()
    assert u == pytest.approx(0.01) and "own spread" in why
    assert uncertainty(0.06, 2) == (0.005, "half its last digit")
    assert uncertainty(0.048, 3, (0.048,))[0] == pytest.approx(0.0005)


def test_match_counts_the_seeds_within_the_value():
    m = match(0.09, 0.01, [0.08, 0.10, 0.11, None])
    assert m.n_within == 2 and m.verdict == "partly" and "2 of 4 seeds" in m.text()
    assert match(0.07, 0.01, [0.07, 0.07]).verdict == "reproduced"
    assert match(0.07, 0.01, [None]).verdict == "not reproduced"


def _row(scene, vanish):
    return {"params": {}, "scene_key": scene.key(), "eps_vanish": None if vanish is None else
            {"value": vanish - 0.005, "bracket": [vanish - 0.01, vanish]}}


def test_table1_matches_gathers_each_protocol_over_tau_s_and_seeds():
    """Two seeds of one protocol at the paper's (tau, s) points: each printed row is matched
    against the runs at its setting; another push is another protocol."""
    rows, scenes = [], []
    got = {(0.001, 0.001): [0.07, 0.08], (0.1, 0.001): [0.10, 0.12], (0.001, 0.005): [0.07, 0.07]}
    for (tau, s), vals in got.items():
        for seed, v in enumerate(vals):
            sc = named_scene("one-point", minimizer="sd", tol_rel=tau, step_size=s, seed=seed,
                             strain_step=0.01, verify=False)
            rows.append(_row(sc, v))
            scenes.append(sc.to_dict())
    sc = named_scene("one-point", minimizer="sd", tol_rel=0.001, push="piston", strain_step=0.01)
    rows.append(_row(sc, 0.10))
    scenes.append(sc.to_dict())
    out = table1_matches({"rows": rows}, scenes)
    assert len(out) == 2
    affine = next(v for k, v in out.items() if k.push == "affine")
    by_row = dict(affine)
    assert set(by_row) == {0, 4, 6, 7, 8, 9}  # every printed row at a setting that ran
    assert by_row[0].verdict == "reproduced"           # 7 %: 7 and 8
    assert by_row[4].verdict == "partly"               # 10 %: 10 and 12
    assert by_row[6].verdict == "partly"               # 9 %: 7 and 8
    assert by_row[7].verdict == "reproduced"           # 8 %: 7 and 7
    assert by_row[9].verdict == "not reproduced"       # 9 %: 7 and 7
    assert PAPER_TABLE1[9] == (0.001, 0.005, 0.09)


def test_reading_and_first_push_of_a_row():
    sc = named_scene("one-point", minimizer="sd", tol_rel=0.01, sd_order="random", jitter=0.0)
    rd = reading_of({}, sc.to_dict())
    assert isinstance(rd, Reading) and (rd.push, rd.sd_order, rd.tau, rd.jitter) == (
        "affine", "random", 0.01, 0.0)
    assert "random order, jitter 0, tau 0.01" in rd.label()
    assert "newton" in reading_of({}, named_scene("one-point").to_dict()).label()
    assert first_push(_row(sc, 0.08)) == 0.08 and first_push(_row(sc, None)) is None


def test_scenes_of_checks_the_record_against_its_sweep(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('base = "one-point"\n[grid]\nseed = [0, 1]\n')
    ok = {"rows": [_row(named_scene("one-point", seed=k), 0.07) for k in (0, 1)]}
    assert [d["seed"] for d in scenes_of(ok, p)] == [0, 1]
    bad = {"rows": ok["rows"][::-1]}
    with pytest.raises(ValueError, match="not this file's"):
        scenes_of(bad, p)
    with pytest.raises(ValueError, match="2 points, the record has 1 rows"):
        scenes_of({"rows": ok["rows"][:1]}, p)
