"""README.md: its numbers are rendered from the committed result files (report.readme) and match
them, and it stays a page a new user reads in five minutes (its Python example is run by
tests/test_readme.py)."""
import json
import re

import pytest

from report.build import bench_data
from report.readme import README, ReadmeError, readme_blocks, render_readme, speed_rows
from report.paths import BENCH_DIR

TEXT = README.read_text()


def test_generated_blocks_are_what_the_files_give():
    """The committed README equals its rendering from report/out/bench/*.json: a file measured
    again and not rendered (`make readme`) fails here."""
    assert render_readme(TEXT, readme_blocks(bench_data())) == TEXT


def test_speed_table_numbers_match_peers_sizes_json():
    """Each row of the README's speed table, read back as numbers, is the row of peers-sizes.json
    to the digits printed (3 significant digits for times, 0.05 for the ratio)."""
    rows = json.loads((BENCH_DIR / "peers-sizes.json").read_text())["rows"]
    block = TEXT.split("<!-- generated: speed -->", 1)[1].split("<!-- end generated: speed -->")[0]
    lines = [ln for ln in block.splitlines() if re.match(r"\| \d", ln)]
    assert len(lines) == len(rows) >= 3
    for ln, r in zip(lines, rows):
        cells = [c.strip() for c in ln.strip("|").split("|")]
        assert cells[0] == f"{r['m']} ({r['N']})"
        assert float(cells[2].removesuffix(" s")) == pytest.approx(r["suite_s"], rel=5e-3)
        assert float(cells[4].removesuffix(" s")) == pytest.approx(r["peer_s"], rel=5e-3)
        assert float(cells[5].removesuffix("x")) == pytest.approx(r["ratio"], abs=0.05)
        assert ("LAMMPS" in cells[3]) == r["peer"].startswith("lammps")
    assert [c[2] for c in speed_rows(bench_data()["peers-sizes"])] == [
        ln.strip("|").split("|")[2].strip() for ln in lines]


def test_render_refuses_a_missing_or_unknown_block():
    with pytest.raises(ReadmeError, match="missing"):
        render_readme("no blocks here", {"speed": "x"})
    with pytest.raises(ReadmeError, match="unknown"):
        render_readme("<!-- generated: other -->\n<!-- end generated: other -->", {})


def test_readme_is_short_and_has_what_a_new_user_needs():
    """100-150 lines; the two commands, the Python example, the command line, scenes, results,
    findings, speed, exit codes and layout, no session diary."""
    n = len(TEXT.splitlines())
    assert 100 <= n <= 150, n
    for head in ("## Two commands", "## Python, sites and OVITO", "## The command line", "## Scenes",
                 "## Where the results are", "## What the report finds", "## Speed",
                 "## Bad input, exit codes and files", "## Layout"):
        assert head in TEXT, head
    for word in ("today", "session", "not adopted", "tried before"):
        assert word not in TEXT.lower(), word
    findings = TEXT.split("## What the report finds", 1)[1].split("\n## ", 1)[0]
    assert findings.count("\n- ") == 5


def test_readme_links_resolve():
    """Every relative link of the README names a file of the checkout (the report's pages too)."""
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", TEXT)
    assert links
    for href in links:
        assert not re.match(r"[a-z]+:", href), href
        assert (README.parent / href).is_file(), href


def test_measurement_history_is_dated_newest_first():
    """docs/MEASUREMENTS.md: one section per day, ISO dates, newest first."""
    text = (README.parent / "docs" / "MEASUREMENTS.md").read_text()
    days = re.findall(r"^## (\d{4}-\d{2}-\d{2})", text, re.M)
    assert len(days) >= 2 and days == sorted(days, reverse=True)
