"""The picture paragraph, the size-law section and the study rows of the report
(report.sections.layering, report.sections.study_claims) render the committed study files'
numbers, and a row's verdict follows its number."""
import json
import re
from types import SimpleNamespace as NS

import pytest

from report.sections.layering import layering_markdown, picture_markdown, placement_table
from report.sections.study_claims import RIGIDITY_CLAIM, study_rows, supersede
from tests import REPO
from validation.layering.evidence import Evidence, read_evidence
from validation.layering.picture import picture
from validation.layering.rigidity import Slope
from validation.layering.verdicts import study_verdicts

RESULTS = REPO / "scans" / "results"


def _json(name):
    return json.loads((RESULTS / name).read_text())


@pytest.fixture(scope="module")
def ev():
    return read_evidence(RESULTS)


def test_first_paragraph_exponents_are_box_scale_json_s(ev):
    text = picture_markdown(picture(ev))
    assert text.startswith("**What sets ε_c in this box.**")
    vac = next(s for s in _json("box-scale.json") if (s["base"], s["key"]) == ("one-point", "eps_vanish"))
    for fit in ("power_wide", "power_tall"):
        (pH, pW), (eH, eW) = vac[fit]["p"], vac[fit]["p_err"]
        assert f"p_H = {pH:.3f} ± {eH:.3f}" in text and f"p_W = {pW:.3f} ± {eW:.3f}" in text


def test_first_paragraph_loops_are_hysteresis_json_s(ev):
    text = picture_markdown(picture(ev))
    loops = {(lp["name"], lp["m"]): lp for lp in _json("hysteresis.json")["loops"]}
    for m in (20, 40):
        lp = loops[("one-point", m)]
        assert f"Maxwell {100 * lp['maxwell']:.3f} %" in text
        assert f"width {100 * lp['width']:.3f} %" in text
    pr = _json("passing-range.json")["ranges"]["1"]
    assert f"spans {100 * pr[0]:.2f} % to {100 * pr[1]:.2f} %" in text


def test_no_studies_no_paragraph():
    assert picture_markdown(None) == "" and layering_markdown(None, str) == ""
    assert picture_markdown(picture(Evidence())) == ""


def test_size_law_section_holds_each_table_and_figure(ev):
    md = layering_markdown(ev, lambda name: f"[{name}]")
    for name in ("fig_box_scale", "fig_hysteresis", "fig_failure_sites"):
        assert f"[{name}]" in md
    for head in ("| scene | event | boxes | p_H0 |", "| box | site (k, j) |", "| scene | m x n | up (%)",
                 "| scene | m × n | first failure |"):
        assert head in md


def test_placement_table_numbers_are_placement_json_s(ev):
    table = placement_table(ev.placement)
    for r in _json("placement.json")["rows"]:
        v = r["eps_vanish"]
        assert f"{100 * v['value']:.3f} % [{100 * v['bracket'][0]:.3f}, {100 * v['bracket'][1]:.3f}]" in table
    assert table.count(" centre |") == 2  # m = 20 and 40


def _row(rows, claim):
    return next(r for r in rows if r["claim"] == claim)


def test_rigidity_row_renders_rigidity_json_and_flips_with_its_ratio(ev):
    rows = study_rows(study_verdicts(ev))
    r = _row(rows, RIGIDITY_CLAIM)
    main = next(x for x in _json("rigidity.json")["results"] if (x["name"], x["m"]) == ("one-point", 20))
    assert f"{main['ratio_regular']:.3f} ± {main['ratio_regular_error']:.3f}" in r["suite"]
    assert r["verdict"] == "differs"
    s = Slope(1.0, 0.01, {5: 1.0})
    stiff = NS(name="one-point", m=20, n=19, eps_jump=0.066, after=s, before_regular=s,
               before_naive=s, ratio_regular=1.70, ratio_regular_error=0.01, maxwell=None,
               equal_n=None, equal_n1=None, ratio_equal=None, ratio_equal_error=None)
    flipped = study_rows(study_verdicts(Evidence(rigidity=NS(results=(stiff,)))))
    assert _row(flipped, RIGIDITY_CLAIM)["verdict"] == "agrees"


def test_every_row_has_its_error_column_and_no_table_breaking_bar(ev):
    for r in study_rows(study_verdicts(ev)):
        assert r["verdict"] in ("agrees", "differs", "partly", "new")
        assert r["bracket_or_error"] and "|" not in "".join(str(v) for v in r.values() if v)
        if re.search(r"\d", r["suite"] or ""):
            assert r["reason"]


def test_supersede_replaces_in_place_and_appends_the_rest():
    rows = [{"claim": "a", "v": 1}, {"claim": RIGIDITY_CLAIM, "v": 2}, {"claim": "c", "v": 3}]
    new = [{"claim": RIGIDITY_CLAIM, "v": 20}, {"claim": "d", "v": 4}]
    assert supersede(rows, new) == [rows[0], new[0], rows[2], new[1]]
