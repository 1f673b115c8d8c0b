"""The picture's numbers (validation.layering.picture) and the placement table's
(validation.layering.placement) are the committed study files' numbers, read back; placement
reads positions from the lattice and marks the centre site."""
import json
import math

import pytest

from sim.lattice import SQRT3, stress_free_height
from tests import REPO
from validation.layering.evidence import Evidence, read_evidence
from validation.layering.picture import Picture, picture
from validation.layering.placement import placement, read_placement

RESULTS = REPO / "scans" / "results"


def _json(name):
    return json.loads((RESULTS / name).read_text())


@pytest.fixture(scope="module")
def pic():
    return picture(read_evidence(RESULTS))


def test_exponents_are_box_scale_json_s(pic):
    vac = next(s for s in _json("box-scale.json") if (s["base"], s["key"]) == ("one-point", "eps_vanish"))
    assert (pic.wide.p_H0, pic.wide.p_W) == tuple(vac["power_wide"]["p"])
    assert (pic.wide.p_H0_err, pic.wide.p_W_err) == tuple(vac["power_wide"]["p_err"])
    assert (pic.tall.p_H0, pic.tall.p_W) == tuple(vac["power_tall"]["p"])
    # the physics: the height sets the event in wide boxes, the width in tall ones
    assert abs(pic.wide.p_H0 - 1) < 3 * pic.wide.p_H0_err + 0.05 and abs(pic.wide.p_W) < 3 * pic.wide.p_W_err
    assert pic.tall.p_W > 5 * pic.tall.p_H0


def test_loops_are_hysteresis_json_s(pic):
    loops = {(lp["name"], lp["m"]): lp for lp in _json("hysteresis.json")["loops"]}
    for m in (20, 40):
        lp, rec = pic.loop(m), loops[("one-point", m)]
        assert lp.width == rec["width"] and lp.maxwell == rec["maxwell"]
        assert lp.perfect_width == loops[("perfect", m)]["width"]
        assert lp.maxwell_over_rows == rec["maxwell"] / (SQRT3 / stress_free_height(m - 1))
        assert lp.down < lp.maxwell < lp.up  # a loop: the equal-energy strain inside it
        assert lp.width_error < 1e-3 * lp.width * 10


def test_failures_and_passing_are_the_files(pic):
    sites = {(s["name"], s["m"], s["n"]): s for s in _json("failure-sites.json")["sites"]}
    per = next(f for f in pic.failures if f.name == "perfect")
    assert list(per.bracket) == sites[("perfect", 20, 19)]["bracket"]
    assert per.rows == (19, 19)  # the perfect lattice fails with all its rows
    assert tuple(pic.passing_range) == tuple(_json("passing-range.json")["ranges"]["1"])


def test_picture_round_trips_and_survives_missing_studies(pic):
    assert Picture.from_json(pic.to_json()) == pic
    empty = picture(Evidence())
    assert empty.wide is None and empty.loops == () and empty.passing_range is None


def test_placement_reads_sites_positions_and_the_perfect_lattice():
    pl = read_placement(RESULTS)
    c = pl.centre(20, 19)
    assert c.site == (9, 9) and c.x == pytest.approx(20.0) and c.y == pytest.approx(1 + 9 * SQRT3)
    rows = {r["name"]: r for r in _json("placement.json")["rows"]}
    assert c.vanish[0] == rows["m20-l9-c9"]["eps_vanish"]["value"]
    assert pl.perfect_vanish(40, 39) is not None
    lo, hi = pl.vanish_span(20, 19)
    assert lo <= c.vanish[0] <= hi
    # the mirror y -> H - y: rows 1 and 17 of 19 give the same events
    a = next(p for p in pl.points if p.site == (1, 9))
    b = next(p for p in pl.points if p.site == (17, 9))
    assert a.vanish == b.vanish and a.y + b.y == pytest.approx(2 + 18 * SQRT3)


def test_placement_keeps_seed_zero_and_one_row_per_site():
    row = {"params": {"m": 20, "n": 19, "vacancies": [[9, 8]], "seed": 0}, "name": "x",
           "eps_split": None, "eps_vanish": {"value": 0.06, "bracket": [0.0599, 0.0601]}}
    other = {**row, "params": {**row["params"], "seed": 1}}
    pl = placement([row, row, other])
    assert len(pl.points) == 1 and pl.points[0].x == pytest.approx(18.0) and not pl.points[0].centred
    assert math.isclose(pl.points[0].vanish[0], 0.06)
