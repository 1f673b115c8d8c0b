"""report.sections.theory: the Markdown Theory section."""
import re

import pytest

from report.sections.theory import TABLE_STRAINS, theory_markdown
from theory.lattice.compressed_lattice import nu_eff


def test_section_quotes_the_papers_results():
    text = theory_markdown()
    assert text.startswith("## Theory\n")
    assert "6.89 %" in text
    assert "3 - \\nu" in text                                     # concentration factor, LaTeX
    assert "- \\frac{P \\left(\\nu + 3\\right)}{4}" in text       # sigma_x'x' from sympy.latex
    assert "\\nu = \\frac{a k + 5 f}{3 a k - f}" in text          # pre-compressed lattice
    assert "\\frac{2 \\sqrt{3} k}{3}" in text                     # E = 2k/sqrt(3)
    assert "lattice-sum estimate" in text


def test_nu_eff_table_has_a_row_per_strain_with_the_right_values():
    text = theory_markdown()
    rows = [line for line in text.splitlines() if re.match(r"^\| \d+ % \|", line)]
    assert len(rows) == len(TABLE_STRAINS)
    for row, eps in zip(rows, TABLE_STRAINS):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[0] == f"{100 * eps:.0f} %"
        assert float(cells[2]) == pytest.approx(float(nu_eff(eps, 2.5)), abs=5e-5)


def test_markdown_tables_are_well_formed():
    """Every row of a table has as many cells as its header (no stray | inside math)."""
    lines = theory_markdown().splitlines()
    for i, line in enumerate(lines):
        if line.startswith("|---"):
            width = lines[i - 1].count("|")
            j = i + 1
            while j < len(lines) and lines[j].startswith("|"):
                assert lines[j].count("|") == width, lines[j]
                j += 1


def test_depends_on_nu_and_is_pure():
    assert theory_markdown(0.25) == theory_markdown(0.25)
    assert theory_markdown(0.25) != theory_markdown()
    assert "2.7500" in theory_markdown(0.25)                       # 3 - nu


def test_bad_nu():
    with pytest.raises(ValueError, match=r"^nu must lie in \[-0.999999, 0.999999\]"):
        theory_markdown(1.0)
