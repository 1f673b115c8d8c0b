"""validation.paper.evidence: each paper number against every reading of its case."""
import pytest

from sim.scene import named_scene
from validation.paper.evidence import (PAPER_NUMBERS, Run, evidence, paper_evidence,
                                       table1_by_reading, table1_whole_claim, vacancy_shape)
from validation.paper.readings import reading_of


def test_the_case_is_the_vacancy_shape_not_the_scene_label():
    shape = lambda **kw: vacancy_shape(named_scene("one-point", **kw).to_dict())
    assert [vacancy_shape(named_scene(c).to_dict()) for c in
            ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point")] == [
        "one-point", "two-point", "three-point", "two-vacancies", "one-point"]
    assert shape(vacancies=((9, 9), (10, 10))) == "two-point"      # +60 degrees: adjacent
    assert shape(vacancies=((9, 9), (8, 10))) == "two-point"       # -60 degrees
    assert shape(vacancies=((9, 8), (9, 9), (9, 10))) == "three-point"  # collinear chain
    assert shape(vacancies=((9, 9), (13, 11))) == "two-vacancies"  # 4 spacings on a glide line
    assert shape(vacancies=((9, 9), (9, 11))) == "two-vacancies"   # one site between
    assert shape(vacancies=((5, 9),)) == "off-centre"


def _run(strain, seed=0, key=None, **kw):
    sc = named_scene("one-point", seed=seed, **kw).to_dict()
    return Run("test", key or f"{sorted(kw.items())}-{seed}", sc, reading_of({}, sc), sc["name"],
               strain)


def test_a_reading_reproduces_a_value_when_every_seed_lies_within_its_resolution():
    one_point = PAPER_NUMBERS[0]
    assert one_point.resolution()[0] == pytest.approx(0.015)  # 6 % in the text, 7 and 9 % in Table 1
    sd = dict(minimizer="sd", tol_rel=1e-3, strain_step=0.01, verify=False)
    runs = [_run(0.07, s, **sd) for s in range(3)] + [_run(0.05, 0), _run(0.08, 1)]
    ev = evidence(one_point, runs)
    assert ev.verdict == "agrees" and len(ev.readings) == 2
    assert [e.match.verdict for e in ev.reproduced] == ["reproduced"]
    assert ev.text().startswith("reproduced by: sd, affine pushes of 1 %") and "3 of 3 seeds" in ev.text()
    # the newton reading (5 and 8 %: 1 of 2 within 6 +- 1.5) alone: partly
    ev = evidence(one_point, runs[3:])
    assert ev.verdict == "partly" and ev.text().startswith("not reproduced by any of: newton")
    assert evidence(PAPER_NUMBERS[1], runs).verdict == "not computed"  # no two-point run


def test_a_scene_in_two_scans_counts_once():
    runs = [_run(0.07, 0, key="k"), _run(0.07, 0, key="k"), _run(0.09, 1)]
    ev = evidence(PAPER_NUMBERS[0], runs)
    assert len(ev.readings) == 1 and len(ev.readings[0].match.events) == 2


def test_table1_rows_carry_the_tables_own_spread_and_gather_by_reading():
    t1 = [n for n in PAPER_NUMBERS if n.tau is not None]
    assert len(t1) == 10 and all(n.resolution()[0] == pytest.approx(0.01) for n in t1)
    assert all("own spread" in n.resolution()[1] for n in t1)
    sd = dict(minimizer="sd", strain_step=0.01, verify=False)
    runs = [_run(0.08, tol_rel=1e-3, step_size=1e-3, **sd), _run(0.10, tol_rel=0.1, step_size=1e-3, **sd),
            _run(0.12, tol_rel=0.1, step_size=1e-3, push="piston", **sd)]
    by = table1_by_reading(paper_evidence(runs))
    assert [rd.push for rd, _ in by] == ["affine", "piston"]
    affine = by[0][1]
    # rows 1, 7, 9 at (0.001, 0.001): 8 % is within 7 +- 1 and 9 +- 1; row 5: 10 %
    assert sorted(affine) == [0, 4, 6, 8]
    assert [affine[i].match.verdict for i in (0, 4, 6, 8)] == ["reproduced"] * 4
    assert by[1][1][4].match.verdict == "not reproduced"


def test_table1_as_a_whole_needs_one_reading_for_all_ten_values():
    """8 % at tau = s = 0.001 lies within both 7 +- 1 and 9 +- 1, 8.5 % at s = 0.005 within 8 and
    9 +- 1: a reading giving these reproduces all ten printed values; another reading that
    misses one value does not, and the row names how many each gave."""
    sd = dict(minimizer="sd", strain_step=0.01, verify=False)
    got = {(0.001, 0.001): 0.08, (0.005, 0.001): 0.08, (0.01, 0.001): 0.09, (0.05, 0.001): 0.09,
           (0.1, 0.001): 0.10, (0.001, 0.0005): 0.08, (0.001, 0.005): 0.085}
    runs = [_run(v, tol_rel=t, step_size=s, **sd) for (t, s), v in got.items()]
    row = table1_whole_claim(paper_evidence(runs))
    assert row["verdict"] == "agrees" and row["reproduced_by"].startswith("reproduced by: sd, affine")
    got[(0.1, 0.001)] = 0.12
    runs = [_run(v, tol_rel=t, step_size=s, push="piston", **sd) for (t, s), v in got.items()]
    row = table1_whole_claim(paper_evidence(runs))
    assert row["verdict"] == "differs" and "9 of 10 run" in row["reproduced_by"]
    assert table1_whole_claim(paper_evidence([])) is None
