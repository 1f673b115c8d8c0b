"""validation.paper.claims: a critical strain measured over several jitter seeds carries its spread,
and a verdict with the paper's own resolution that holds for every seed, for none, or only for some
("partly"); the last column names the reading that reproduced the value or every one that did not."""
from sim.scene import named_scene
from validation.paper.claims import claims_table, seed_values

from validation.analysis.records import EventValue

from tests.reference import synthetic_analysis


def _result(name, seed, split, m=20, alpha=2.5):
    ev = EventValue(split, (split - 1.5e-5, split + 1.5e-5))
    return synthetic_analysis(dict(name=name, m=m, n=m - 1, alpha=alpha, minimizer="newton", seed=seed,
                                   strain_step=1e-3, tol_rel=None, step_size=1e-3,
                                   vacancies=named_scene(name, m=m).vacancies),
                              scene_key=f"{name}-m{m}-seed{seed}",
                              eps_split=ev, eps_vanish=ev)


def _row(rows, claim):
    return next(r for r in rows if r["claim"] == claim)


def test_bistable_case_is_partly_with_both_branches_listed():
    res = {f"s{s}": _result("three-point", s, v)
           for s, v in enumerate((0.04800, 0.05297, 0.04800, 0.05297, 0.04800))}
    row = _row(claims_table(res), "eps_c, three-point vacancy")
    assert row["suite"] == "4.800 %"  # the claim reads seed 0, the scene's default
    assert row["verdict"] == "partly"  # 4.80 % is within 4.8 +- 0.05 %, 5.30 % is not
    assert "seeds 0-4: 4.800-5.297 %" in row["bracket_or_error"]
    assert row["reason"].startswith("the paper's value read as 4.8 +- 0.05 % (half its last digit)")
    assert "3 at 4.80 %, 2 at 5.30 %" in row["reason"] and "depends on the seed" in row["reason"]
    assert row["reproduced_by"].startswith("not reproduced by any of: newton, minimum checked")
    assert "3 of 5 seeds within 4.8 +- 0.05 %" in row["reproduced_by"]


def test_seed_independent_case_keeps_its_verdict():
    res = {f"s{s}": _result("two-point", s, 0.05903) for s in range(4)}
    row = _row(claims_table(res), "eps_c, two-point vacancy")
    assert row["verdict"] == "differs"
    assert "4 at 5.90 %" in row["reason"] and "depends on the seed" not in row["reason"]
    assert "0 of 4 seeds within" in row["reproduced_by"]


def test_one_seed_gives_the_plain_row_judged_at_half_the_last_digit():
    """4.78 % reproduces "4.8 %" (+- 0.05 %); 4.7 % no longer does (it did at the old 10 %)."""
    row = _row(claims_table({"a": _result("two-point", 0, 0.0478)}), "eps_c, two-point vacancy")
    assert row["verdict"] == "agrees" and "seeds" not in row["bracket_or_error"]
    assert row["reproduced_by"].startswith("reproduced by: newton, minimum checked, affine pushes "
                                           "of 0.1 % [two-point; this report]: 4.78")
    row = _row(claims_table({"a": _result("two-point", 0, 0.047)}), "eps_c, two-point vacancy")
    assert row["verdict"] == "differs"


def test_one_point_reads_the_papers_own_spread_and_rows_have_no_mechanism_column():
    """6 % is read as +- 1.5 % (the paper's 6, 7 and 9 % for this box): 7.4 % agrees; every row
    of the table has the reproduced_by column, none a mechanism column."""
    rows = claims_table({"a": _result("one-point", 0, 0.074)})
    row = _row(rows, "eps_c, one-point vacancy (alpha = 5/2)")
    assert row["verdict"] == "agrees" and "6 +- 1.5 %" in row["reason"]
    assert all("mechanism" not in r and "reproduced_by" in r for r in rows)


def test_seed_values_one_per_seed_sorted_and_other_cases_ignored():
    res = {"b": _result("three-point", 2, 0.05), "a": _result("three-point", 0, 0.04),
           "c": _result("two-point", 1, 0.06), "d": _result("three-point", 1, 0.045, m=22)}
    assert seed_values(res, name="three-point", m=20) == [(0, 0.04), (2, 0.05)]


def test_size_series_reads_seed_zero_only():
    """Extra seeds of the main case must not enter the size series as another point."""
    res = {"m10": _result("one-point", 0, 0.11, m=10), "m20": _result("one-point", 0, 0.064),
           "m20s1": _result("one-point", 1, 0.02)}
    row = _row(claims_table(res), "eps_c depends weakly on size (n = m - 1)")
    assert row["suite"].startswith("6.40 .. 11.00 %")
