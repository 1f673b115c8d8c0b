"""report.sections.headline on made-up claim rows: the paper's claims in one table with short
cells, Table 1's rows as one, the new findings in their own table, every row's reason and
runs that reproduce it in its numbered note, bracketed strains rounded outwards so they still hold the event."""
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from report.sections import headline as H


def _row(claim, paper, suite, bracket, verdict, reason="why", runs="—"):
    return dict(claim=claim, paper=paper, theory="—", suite=suite, bracket_or_error=bracket,
                verdict=verdict, reason=reason, reproduced_by=runs)


ROWS = [
    _row("eps_c, one-point vacancy (alpha = 5/2)", "~6 %", "6.366 %", "[6.362, 6.369] %; seeds 0-7: 6.366-6.366 %",
         "agrees", "seed 0: eps_split within 10 %", "reproduced by: sd, affine pushes of 1 %, 8 of 8 seeds"),
    _row("Table 1: eps_c at tau = 0.001 (the paper's steepest descent, 1 % pushes)", "7 %", "7 %", "", "agrees"),
    _row("Table 1: eps_c at tau = 0.1 (the paper's steepest descent, 1 % pushes)", "10 %", "8 %", "", "differs"),
    _row("Table 1 as a whole: all ten values by one reading of the relaxation", "7, 8, 9, 9, 10 % (tau)",
         "best: sd, affine pushes of 1 %, 1 of 2 values", "seeds as error bar", "differs"),
    _row("mirror symmetry of the compressed vacancy", "not discussed", "lost at 2.247 %", "[2.244, 2.250] %", "new",
         "the symmetric state turns into a saddle"),
    _row("energy gap grows with size", "grows", "m=10: 0.06939, m=12: 0.08757, m=14: 0.09271, m=16: 0.1032, "
         "m=18: 0.1045, m=20: 0.1091", "max fit error 0.0015", "agrees"),
]


def test_shape_of_the_headline():
    md = "\n".join(H.headline_markdown(ROWS))
    tables = [b for b in md.split("\n\n") if b.startswith("|")]
    assert len(tables) == 2
    paper, new = ([ln.strip("|").split(" | ") for ln in t.splitlines()[2:]] for t in tables)
    assert [r[0].strip() for r in paper] == ["ε_c, one-point vacancy (α = 5/2)",
                                             "Table 1: ε_c against the relaxation's τ and s (2 settings)",
                                             "energy gap grows with size"]
    assert paper[0][2] == "6.37 % [6.36, 6.37]" and paper[1][1:4] == ["7-10 %", "1 of 2 singly; one reading: 1 of 2", "differs"]
    assert new[0][1] == "lost at 2.25 % [2.24, 2.25]"
    for t in tables:
        for ln in t.splitlines()[2:]:
            assert all(len(c.strip()) <= H.CELL_MAX for c in ln.strip("|").split("|")), ln
    # notes numbered in reading order: the paper's claims, then the new findings
    assert "1. seeds 0-7: 6.366-6.366 %; seed 0: ε_split within 10 %; reproduced by: sd, affine pushes of 1 %, 8 of 8 seeds." in md
    assert "2. this suite: m=10: 0.06939" in md and "3. the symmetric state turns into a saddle." in md
    assert "3 claims of the paper: agrees 2, differs 1." in md


def test_summary_counts_table1_once():
    facts = H.summary_facts(ROWS)
    assert facts["counts"]["total"] == 3 and facts["counts"]["new"] == 1
    assert facts["counts"]["differs"] == 1 and "Table 1" in facts["differ_names"]
    assert facts["new_names"] == "mirror symmetry of the compressed vacancy"


@given(lo=st.floats(0.0, 30.0), width=st.floats(1e-5, 5.0), t=st.floats(0.0, 1.0))
def test_rounded_bracket_still_holds_the_event(lo, width, t):
    """Whatever the bracket, the printed one contains the exact one and the printed value, and
    the value is printed to the bracket's decimals, within half its last digit."""
    hi = lo + width
    v = lo + t * width
    text = H.bracketed(v, lo, hi)
    pv, plo, phi = map(float, re.match(r"([-\d.]+) % \[([-\d.]+), ([-\d.]+)\]", text).groups())
    d = len(text.split(" %")[0].partition(".")[2])
    assert plo <= lo + 1e-9 and hi <= phi + 1e-9
    assert abs(pv - v) <= 0.5 * 10.0 ** -d + 1e-9
    assert d <= 2


def test_physics_names_replace_code_names_only_as_words():
    assert H.physics("fold_stable and fold_symmetric; eps_split, eps_vanish") == \
        "stable fold and symmetric branch's end; ε_split, ε_vanish"
    assert H.physics("pitchfork, epsilon") == "pitchfork, epsilon"


@pytest.mark.parametrize("text", ["a" * 200, "x; " * 50, "word " * 40])
def test_short_respects_the_bound(text):
    cut, was_cut = H.short(text)
    assert len(cut) <= H.CELL_MAX and was_cut
