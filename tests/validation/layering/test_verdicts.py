"""The study verdicts (validation.layering.verdicts): each rule on manufactured records, its
verdict flipping when its number crosses the rule's bound; and on the committed studies, the
verdicts the numbers give."""
from __future__ import annotations

from types import SimpleNamespace as NS

import pytest

from tests import REPO
from validation.analysis.glide_angles import GlideAngles, TrackAngle
from validation.layering.evidence import read_evidence
from validation.layering.rigidity import RigidityStudy, Slope
from validation.layering.verdicts import (flat_from, gap_verdict, glide_verdict, modulus_verdict,
                                          passing_nv_verdict, passing_range_verdict,
                                          rigidity_verdict, study_verdicts)
from validation.stress.passing_range import Measured, PassingRange

RESULTS = REPO / "scans" / "results"


def _rigidity(ratio, err=0.01):
    s = Slope(1.0, 0.01, {5: 1.0})
    r = NS(name="one-point", m=20, n=19, eps_jump=0.066, after=s, before_regular=s, before_naive=s,
           ratio_regular=ratio, ratio_regular_error=err, maxwell=0.05, equal_n=s, equal_n1=s,
           ratio_equal=0.8, ratio_equal_error=0.003)
    return NS(results=(r,))


def test_rigidity_verdict_flips_at_ten_percent_of_the_papers_seventy():
    assert rigidity_verdict(_rigidity(1.7)).verdict == "agrees"
    assert rigidity_verdict(_rigidity(1.7 * 1.09)).verdict == "agrees"
    assert rigidity_verdict(_rigidity(1.7 * 1.15, err=0.0)).verdict == "differs"
    assert rigidity_verdict(_rigidity(0.694)).verdict == "differs"
    assert rigidity_verdict(None) is None


def _loops(gaps, ms=(10, 14, 20, 28, 40)):
    return tuple(NS(name="one-point", m=m, gap_up=g) for m, g in zip(ms, gaps))


def test_gap_verdict_follows_the_numbers():
    assert flat_from([10, 20, 40, 80], [0.07, 0.11, 0.115, 0.112]) == 20
    assert flat_from([10, 20, 40], [0.07, 0.11, 0.115]) is None  # two sizes make no plateau
    rising = gap_verdict(_loops([0.05, 0.07, 0.09, 0.11, 0.13]))
    assert rising.verdict == "agrees" and rising.numbers["flat_from"] is None
    part = gap_verdict(_loops([0.07, 0.095, 0.113, 0.116, 0.118]))
    assert part.verdict == "partly" and part.numbers["flat_from"] == 20
    flat = gap_verdict(_loops([0.11, 0.112, 0.113, 0.111, 0.114]))
    assert flat.verdict == "differs" and flat.numbers["flat_from"] == 10


def _passing(one, others):
    meas = (Measured("one-point", 1, 20, (one, one), (one, one)),) + tuple(
        Measured(b, nv, 20, (v, v), (v, v)) for b, nv, v in others)
    return PassingRange(20, 19, (), {1: (0.0613, 0.0727), 2: (0.025, 0.035)}, meas)


def test_passing_nv_verdict_flips_when_the_ratio_reaches_one_over_n_v():
    assert passing_nv_verdict(_passing(0.064, [("two-point", 2, 0.059)])).verdict == "differs"
    assert passing_nv_verdict(_passing(0.064, [("two-point", 2, 0.032)])).verdict == "agrees"
    r = passing_nv_verdict(_passing(0.064, [("two-point", 2, 0.059)])).numbers["ratios"][0]
    assert r["predicted"] == 0.5 and r["measured"][0] == pytest.approx(0.059 / 0.064, rel=1e-15)


def test_passing_range_verdict_by_size():
    pr = _passing(0.064, [])
    assert passing_range_verdict(pr).verdict == "agrees"
    far = PassingRange(20, 19, (), pr.ranges, pr.measured + (Measured("one-point", 1, 40, (0.033, 0.033), None),))
    assert passing_range_verdict(far).verdict == "partly"


def _row(name, params, split):
    ev = {"value": split, "bracket": [split - 3e-5, split + 3e-5]}
    return {"params": params, "name": name, "eps_symmetry_break": None, "eps_split": ev,
            "eps_vanish": ev}


def _stiff(split_at_e100):
    return (_row("one-point", {"base": "one-point", "m": 20}, 0.0636),
            _row("one-point-E100", {"base": "one-point", "E": 100.0}, split_at_e100))


def test_modulus_verdict_agrees_only_when_an_event_moves_with_E():
    assert modulus_verdict(_stiff(0.0636)).verdict == "differs"
    assert modulus_verdict(_stiff(0.0700)).verdict == "agrees"


def _track(angle):
    return TrackAngle(0.059, 0.065, 3.9, angle, 59.0, 58.1, 59.8, 58.4)


def test_glide_verdict_gives_each_track_and_flips_beyond_ten_degrees():
    v = glide_verdict(GlideAngles("v", {20: (_track(60.67), _track(59.17))}))
    assert v.verdict == "agrees"
    assert [t["path_angle"] for t in v.numbers["tracks"]["20"]] == [60.67, 59.17]
    assert glide_verdict(GlideAngles("v", {20: (_track(60.6), _track(71.0))})).verdict == "differs"


def test_committed_studies_give_the_verdicts_their_numbers_say():
    v = {x.key: x for x in study_verdicts(read_evidence(RESULTS))}
    assert set(v) == {"rigidity", "passing-range", "passing-nv", "modulus", "gap", "split",
                      "glide", "sectors"}
    rig = RigidityStudy.from_json(__import__("json").loads((RESULTS / "rigidity.json").read_text()))
    main = next(r for r in rig.results if (r.name, r.m) == ("one-point", 20))
    assert v["rigidity"].numbers["one-point m=20"]["ratio"] == main.ratio_regular
    assert v["rigidity"].verdict == "differs"
    assert v["gap"].verdict == "partly" and v["gap"].numbers["flat_from"] == 20
    assert v["passing-nv"].verdict == "differs" and v["modulus"].verdict == "differs"
    s20 = v["split"].numbers["sizes"]["20"]
    assert s20["steady"] and s20["match_minima"] and s20["match_distance"] < 1e-6
    assert s20["match_span"][0] >= 0.0636 and s20["match_span"][1] <= 0.0656
    assert set(s20["thresholds"]) == {"1", "2", "3", "4"}
    assert v["sectors"].numbers["best_at_60"].startswith("anisotropic")
