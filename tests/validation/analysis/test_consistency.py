"""validation.analysis.consistency: a split bracketed after the vanishing (m = 12, seeds 0 and 1
gave 9.897 % after 9.866 %) is flagged, and the eps_c claim reads the event that is defined (the
vanishing), in the claim row and in its seed spread; events in order are left alone."""
from tests.reference import bracketed as _ev, synthetic_analysis
from validation.analysis.consistency import critical_event, order_flags
from validation.paper.claims import claims_table

SCENE = {"name": "one-point", "m": 12, "n": 11, "alpha": 2.5, "minimizer": "newton", "seed": 0,
         "strain_step": 1e-3, "tol_rel": None, "step_size": 1e-3}


def test_a_split_after_the_vanishing_is_flagged_and_the_vanishing_used():
    r = synthetic_analysis(SCENE, eps_split=_ev(0.09896, 0.09898), eps_vanish=_ev(0.09865, 0.09867))
    (flag,) = order_flags(r)
    assert "eps_split = 9.897 % comes after eps_vanish = 9.866 %" in flag
    assert critical_event(r) == ("eps_vanish", r.eps_vanish)
    rows = {row["claim"]: row for row in claims_table({"a": r}, main_m=12)}
    row = rows["eps_c, one-point vacancy (alpha = 5/2)"]
    assert row["suite"] == "9.866 %" and "out of order" in row["reason"]
    assert "this report's run (seed 0): eps_vanish" in row["reason"]


def test_events_in_order_or_overlapping_are_left_alone():
    for split in (_ev(0.0636, 0.0638), _ev(0.0655, 0.0658)):  # before; overlapping the vanishing
        r = synthetic_analysis(SCENE, eps_split=split, eps_vanish=_ev(0.0655, 0.0657))
        assert order_flags(r) == [] and critical_event(r) == ("eps_split", split)
    r = synthetic_analysis(SCENE, eps_vanish=_ev(0.0655, 0.0657))  # no split seen
    assert order_flags(r) == [] and critical_event(r) == ("eps_split", None)
