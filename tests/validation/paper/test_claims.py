"""validation.paper.claims: a critical strain measured over several jitter seeds carries its spread,
and a verdict that holds for every seed, for none, or only for some ("partly")."""
from validation.paper.claims import claims_table, seed_values

from validation.analysis.records import EventValue

from tests.reference import synthetic_analysis


def _result(name, seed, split, m=20, alpha=2.5):
    ev = EventValue(split, (split - 1.5e-5, split + 1.5e-5))
    return synthetic_analysis(dict(name=name, m=m, n=m - 1, alpha=alpha, minimizer="newton", seed=seed,
                                   strain_step=1e-3, tol_rel=None, step_size=1e-3),
                              eps_split=ev, eps_vanish=ev)


def _row(rows, claim):
    return next(r for r in rows if r["claim"] == claim)


def test_bistable_case_is_partly_with_both_branches_listed():
    res = {f"s{s}": _result("three-point", s, v)
           for s, v in enumerate((0.04322, 0.05297, 0.04322, 0.05297, 0.04322))}
    row = _row(claims_table(res), "eps_c, three-point vacancy")
    assert row["suite"] == "4.322 %"  # the claim reads seed 0, the scene's default
    assert row["verdict"] == "partly"  # 4.32 % is within 10 % of 4.8 %, 5.30 % is not
    assert "seeds 0-4: 4.322-5.297 %" in row["bracket_or_error"]
    assert row["reason"].startswith("seed 0: eps_split within 10 %")
    assert "3 at 4.32 %, 2 at 5.30 %" in row["reason"]
    assert "depends on the seed" in row["reason"] and "3 of 5 seeds agree" in row["reason"]


def test_seed_independent_case_keeps_its_verdict():
    res = {f"s{s}": _result("two-point", s, 0.05903) for s in range(4)}
    row = _row(claims_table(res), "eps_c, two-point vacancy")
    assert row["verdict"] == "differs"
    assert "4 at 5.90 %" in row["reason"] and "depends on the seed" not in row["reason"]


def test_one_seed_gives_the_plain_row():
    row = _row(claims_table({"a": _result("two-point", 0, 0.047)}), "eps_c, two-point vacancy")
    assert row["verdict"] == "agrees" and "seeds" not in row["bracket_or_error"]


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
