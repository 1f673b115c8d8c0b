"""validation.paper.branch_claims on synthetic branch records: a located point inside, above and below
its bisected bracket; the mechanism of a paper's strain (a special point, the first push after
one, or none within 10 %); the headline's last column; the unchecked-minimizer row;
the passing-strain row with the 2D energy factor; the report lists the bifurcation figures."""
import math

import pytest

from sim.scene import named_scene
from validation.branches.records import Branches, UncheckedRun
from validation.paper.branch_claims import (Mechanisms, bracket_check, diagram_marks,
                                            mechanism_text, unchecked_row)
from validation.failure import AnalysisError
from validation.paper.claims import claims_table, headline_rows, passing_claim

from tests.reference import bracketed, synthetic_analysis


def _sp(value, kind="fold"):
    return dict(kind=kind, value=value, error=1e-16, energy=0.4, residual=3e-15,
                piston_force=0.42, converged=True)


def _record(fold_stable=0.0655987, pitchfork=0.0224600, fold_symmetric=0.0878622, m=20):
    return Branches.from_json(dict(
        scene="one-point", m=m, seed=0, fold_stable=_sp(fold_stable),
        pitchfork=None if pitchfork is None else _sp(pitchfork, "pitchfork"),
        fold_symmetric=None if fold_symmetric is None else _sp(fold_symmetric),
        folds=[_sp(fold_stable)], branches=[], fold_scaling=None, vanish_pushes=None, wall_s=0.0,
        symmetry=[], branch_points=[], modes=[], closure=None, closure_missed=0,
        closure_window=None))


def _event(lo, hi):
    return bracketed(lo, hi)


def _bisected(**events):
    """An analysis with only the bisected events ``events``."""
    return synthetic_analysis({"name": "x"}, **events)


def test_point_inside_its_bracket():
    c = bracket_check("one-point", "fold_stable", _record(),
                      _bisected(eps_vanish=_event(0.0655625, 0.065625)))
    assert c.inside is True and c.offset == 0.0 and c.event == "eps_vanish"


def test_point_just_above_the_bracket_is_outside_with_its_distance_and_reason():
    """The perfect lattice: fold 5.6189663 %, rows counted as dropped in [5.6125, 5.61875] %."""
    c = bracket_check("perfect", "fold_stable", _record(fold_stable=0.056189663),
                      _bisected(eps_vanish=_event(0.056125, 0.0561875)))
    assert c.inside is False
    assert c.offset == pytest.approx(0.056189663 - 0.0561875, rel=1e-9)
    assert "above the bracket" in c.note and "geometric threshold" in c.note


def test_point_below_the_bracket_and_missing_counterparts():
    c = bracket_check("x", "pitchfork", _record(), _bisected(eps_symmetry_break=_event(0.03, 0.031)))
    assert c.inside is False and c.offset < 0 and "below" in c.note and "past this fold" in c.note
    assert bracket_check("x", "fold_symmetric", _record(), _bisected()).inside is None
    none = bracket_check("x", "pitchfork", _record(pitchfork=None), _bisected())
    assert none.inside is None and none.value is None and none.note == "no such point"
    assert bracket_check("x", "fold_stable", _record(), None).note == "eps_vanish not bisected"


def test_mechanism_names_the_first_push_after_a_fold_with_its_distance():
    rec = _record()
    text = mechanism_text(0.09, rec, push=0.01)  # the first 1 % push after 8.786 % is 9 %
    assert text.startswith("first 1 % push after fold_symmetric = 9.000 %")
    assert "lies 0.0 % from it" in text and "no branch" not in text
    text = mechanism_text(0.07, rec, push=0.01)
    assert text.startswith("first 1 % push after fold_stable = 7.000 %")


def test_no_branch_explains_a_value_far_from_every_point():
    text = mechanism_text(0.04, _record(fold_stable=0.0551533, pitchfork=None, fold_symmetric=None))
    assert text.startswith("no branch explains it: nearest ")
    # nearest: the first 1 % push after the fold at 5.52 % is 6 %, 50 % off; the fold 37.9 % off
    assert "fold_stable = 5.515 %" in text and "37.9 %" in text
    assert mechanism_text(0.04, None) is None and mechanism_text(0.04, AnalysisError("x")) is None


def _result(name, split, vanish, m=20, alpha=2.5):
    return synthetic_analysis(dict(name=name, m=m, n=m - 1, alpha=alpha, minimizer="newton", seed=0,
                                   strain_step=1e-3, tol_rel=None, step_size=1e-3,
                                   vacancies=named_scene(name, m=m).vacancies),
                              eps_split=_event(split - 1e-5, split + 1e-5),
                              eps_vanish=_event(vanish - 1e-5, vanish + 1e-5))


def test_headline_names_the_runs_of_every_judged_row_and_appends_extra_rows():
    """No mechanism column (issue 26): a row that differs names the runs that did not reproduce
    the paper's value; a "new" row names none."""
    res = {"b": _result("one-point", 0.06366, 0.0656)}
    extra = dict(claim="x", verdict="new", reason="r")
    rows = headline_rows(res, 20, extra=(extra, None))
    assert rows[-1]["claim"] == "x" and rows[-1]["reproduced_by"] is None and len(rows[-1]) == 8
    assert all(r["reproduced_by"].startswith("not reproduced by any of")
               for r in rows if r["verdict"] == "differs")
    assert all(r["reproduced_by"].startswith("reproduced by") for r in rows if r["verdict"] == "agrees")


def _run(left, drop, minimizer="newton"):
    return UncheckedRun.from_json(dict(minimizer=minimizer, left_symmetry=left, first_drop=drop,
                                       steps=[], scene=dict(m=20, strain_step=0.001)))


def test_unchecked_row_contradicts_the_expectation_when_they_leave_early():
    """Measured at m = 20: they leave the symmetric branch ~1 % after the pitchfork and vanish in
    the push across fold_stable, far below fold_symmetric."""
    row = unchecked_row({"newton": _run([0.029, 0.030], [0.065, 0.066]),
                         "sd": _run([0.023, 0.024], [0.065, 0.066], "sd")}, _record())
    assert row["verdict"] == "new"
    assert "newton: leaves the symmetric branch in [2.9, 3.0] %" in row["suite"]
    assert "0.2-0.8 % after the pitchfork" in row["reason"]
    assert "fold_stable = 6.560 %" in row["reason"] and "contradicted" in row["reason"]


def test_unchecked_row_holds_when_they_ride_the_saddle_to_its_fold():
    row = unchecked_row({"fire": _run(None, [0.087, 0.088], "fire")}, _record())
    assert "the expectation holds" in row["reason"] and "never" in row["suite"]
    assert unchecked_row({}, _record()) is None
    assert unchecked_row({"fire": _run(None, None)}, _record(pitchfork=None)) is None


def test_passing_row_has_the_anisotropic_estimate_and_the_energy_factor():
    paper, iso = math.sqrt(3) / (8 * math.pi), 1 / (3 * math.sqrt(3) * math.pi)
    from validation.stress.anisotropic import AnisotropicPassing
    passing = AnisotropicPassing(20, 19, 1.0, (), dict(vacancy=dict(estimate=0.074, pair=0.075,
                                                                    largest=None)), paper, iso)
    row = passing_claim(passing, _result("one-point", 0.06366, 0.0656))
    assert paper / iso == pytest.approx(9 / 8, rel=1e-12)
    assert row["paper"] == "sqrt(3)/(8 pi) = 6.89 %" and "6.13 %" in row["theory"]
    assert "energy factor K(60°) 7.40 %" in row["theory"] and "exact pair field 7.50 %" in row["theory"]
    assert row["verdict"] == "differs" and "9/8" in row["reason"]  # 12.5 % > 10 %
    assert row["reproduced_by"].startswith("not reproduced by any of")
    assert "eps_split 6.366 %" in row["suite"] and passing_claim(None, None) is None


def test_diagram_marks_and_figure_list():
    marks = diagram_marks("one-point", _bisected(eps_vanish=_event(0.0655625, 0.065625)))
    assert marks["paper ~6 %"] == 0.06 and marks["bisected: vanish"] == (0.0655625, 0.065625)
    assert diagram_marks("perfect", None) == {}
    from report.figures.catalogue import FIGURES
    names = {f.name for f in FIGURES}
    assert {"fig_branches_one_point", "fig_branches_stiff_one_point",
            "fig_branches_perfect"} <= names


def test_branch_findings_from_a_synthetic_study():
    """Records by scene, every scene's checks (the size series labelled by m), the diagrams'
    marks, the unchecked runs and the failures."""
    from types import SimpleNamespace

    from validation.paper.branch_claims import branch_findings
    plan = SimpleNamespace(main_m=20, sizes=(10, 20), size_label=lambda m: "one-point" if m == 20
                           else f"size-m{m}")
    results = {"one-point": _bisected(eps_vanish=_event(0.0655625, 0.065625),
                                      eps_symmetry_break=_event(0.0224375, 0.0225)),
               "size-m10": _bisected(eps_vanish=_event(0.1123, 0.1125))}
    study = {"branches-one-point": _record(), "branches-size-m10": _record(fold_stable=0.1124, m=10),
             "branches-perfect": AnalysisError("ConvergenceError: x"),
             "unchecked-newton": _run([0.029, 0.030], [0.065, 0.066]), "analysis-perfect": None}
    b = branch_findings(plan, results, study)
    assert set(b.records) == {"one-point"} and list(b.sizes) == [10, 20]
    assert b.errors == {"branches-perfect": "ConvergenceError: x", "analysis-perfect": "not computed"}
    checks = {(c.scene, c.point): c for c in b.checks}
    assert checks[("one-point", "fold_stable")].inside and checks[("one-point", "pitchfork")].inside
    assert checks[("one-point m = 10", "fold_stable")].inside
    assert set(b.marks) == {"one-point"} and "bisected: vanish" in b.marks["one-point"]
    assert set(b.unchecked) == {"newton"} and b.mechanisms.size_text().startswith("the branch")


def test_branch_records_read_back_unchanged():
    """to_json -> from_json -> to_json is the identity on the study's records (the cache entries)."""
    from validation.paper.branch_claims import mechanism
    from validation.branches.records import FoldScaling, Mechanism
    rec = _record().to_json() | dict(
        fold_scaling=dict(slope=0.5, error=1e-3, n_points=4, distances=[1e-3, 1e-4, 1e-5, 1e-6],
                          eigenvalues=[1e-2, 3e-3, 1e-3, 3e-4], smooth=False, dropped=2,
                          switch_distance=1e-3, nearest_overlap=3e-5, slope_all=0.3,
                          error_all=0.01, n_all=7),
        vanish_pushes=[0.065, 0.066],
        branches=[dict(points=[dict(strain=0.01, energy=0.1, piston_force=0.4,
                                    lowest_eigenvalue=None, morse_index=0, order_parameter=None,
                                    blocks={"symmetric": [0, 1e-3]})],
                       symmetric=True, folds=[_sp(0.08)], stop_reason="p left [0, 0.6]",
                       symmetry=["x-mirror"], tine=None, **{"from": None})])
    assert Branches.from_json(rec).to_json() == rec
    assert FoldScaling.from_json(None) is None
    run = _run([0.029, 0.030], [0.065, 0.066]).to_json() | dict(steps=[[0.01, 0.2, 0.0]])
    assert UncheckedRun.from_json(run).to_json() == run
    m = mechanism(0.09, _record(), push=0.01).to_json()
    assert Mechanism.from_json(m).to_json() == m and m["candidate"].startswith("first 1 % push")
