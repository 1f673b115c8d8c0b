"""validation.paper.box_hypothesis: the box at which an event that falls as 1/m equals a given value."""
import pytest

from validation.paper.box_hypothesis import box_hypothesis, crossings, series


def _rows(case, law, seeds=(0,), sizes=(10, 14, 20, 28, 40)):
    return [{"params": {"base": case, "m": m, "seed": s},
             "eps_split": {"value": law(m, s), "bracket": [law(m, s), law(m, s)]}}
            for m in sizes for s in seeds]


def test_the_crossing_of_a_1_over_m_law_is_exact():
    """eps = 0.01 + 1.0 / m equals 0.06 at m = 20 exactly, and 0.05 at m = 25 (between sizes)."""
    pts = [(m, 0.01 + 1.0 / m) for m in (10, 14, 20, 28, 40)]
    assert crossings(pts, 0.05) == [pytest.approx(25.0)]
    assert crossings(pts, 0.06) == [20.0]
    assert crossings(pts, 0.5) == []


def test_the_seeds_give_a_range_and_a_case_out_of_range_says_so():
    law = lambda m, s: 0.01 + (1.0 + 0.2 * s) / m  # noqa: E731 -- two seeds, two laws
    rows = _rows("two-point", law, seeds=(0, 1)) + _rows("one-point", lambda m, s: 0.3)
    h = box_hypothesis(rows, "two-point")  # the paper's 4.8 % split
    assert h.m_low == (pytest.approx(1.0 / 0.038),) and h.m_high == (pytest.approx(1.2 / 0.038),)
    assert "m = 26.3 to 31.6" in h.text() and h.sizes[0] == (10, 0.11, pytest.approx(0.13))
    assert [m for m, _ in series(rows, "two-point", "eps_split")] == [10, 14, 20, 28, 40]
    never = box_hypothesis(rows, "one-point")
    assert never.m_low == () and "never in m = 10..40" in never.text()
