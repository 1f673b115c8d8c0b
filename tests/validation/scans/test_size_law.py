"""The size-law fits recover manufactured laws, choose the law the data were made with, and give
the crossover of two known curves; the measured critical strains of the one-point vacancy (the
continuation's exact folds, m = 10..40) follow a law whose limit is stated with its error."""
import math
from dataclasses import replace

import numpy as np
import pytest

from validation.scans.table import PointResult, ScanTable
from validation.vocabulary import EVENT_KEYS
from validation.analysis.records import EventValue
from validation.scans.size_claims import size_law_claims
from validation.scans.size_law import eps_rows, event_law, fit_law, size_law, size_points

from tests import REPO

M = (10, 14, 20, 28, 40, 57, 80, 113, 160)


def _row(base, m, seed, **events):
    """A scan row (validation.scans.table.PointResult) with the events ``events`` (name -> (value,
    half-width of its bracket)), the others not seen."""
    return PointResult(params={"base": base, "m": m, "seed": seed}, name=base,
                       scene_key=f"{base}-{m}-{seed}", code_version="v", resolution=1e-4,
                       **{k: None if k not in events else
                          EventValue(events[k][0], (events[k][0] - events[k][1],
                                                    events[k][0] + events[k][1]))
                          for k in EVENT_KEYS}, wall_s=0.0)


def _rows(base, law, seeds=(0, 1, 2, 3), noise=0.0, half=1e-6, key="eps_vanish", rng=None):
    rng = rng or np.random.default_rng(0)
    out = []
    for m in M:
        for s in seeds:
            v = float(law(m) + noise * rng.standard_normal())
            out.append(_row(base, m, s, **{key: (v, half)}))
    return out


def test_eps_rows_is_the_layering_strain():
    # H0 = 2 R + (n - 1) sqrt(3) R with n = m - 1
    assert eps_rows(20) == pytest.approx(math.sqrt(3) / (2 + 18 * math.sqrt(3)), rel=1e-15)
    assert eps_rows(20, R=2.0) == pytest.approx(eps_rows(20), rel=1e-15)


@pytest.mark.parametrize("form,law", [
    ("inverse_m", lambda m: 0.004 + 0.9 / m),
    ("rows", lambda m: 0.002 + 1.3 * eps_rows(m)),
    ("power", lambda m: 0.003 + 2.0 * m ** -1.4),
    ("power0", lambda m: 0.4 * m ** -0.8),
    ("layering", lambda m: eps_rows(m) * (1.6 - 3.0 * m ** -0.8)),
])
def test_fit_recovers_a_manufactured_law_and_is_chosen(form, law):
    rows = _rows("one-point", law, noise=2e-5, rng=np.random.default_rng(1))
    ev = event_law(rows, "eps_vanish", "one-point")
    fit = ev.fit(form)
    truth = law(1e12)
    assert abs(fit.eps_inf - truth) < 4 * fit.eps_inf_error + 1e-6
    assert fit.eps_inf_error < 2e-3
    if form == "layering":  # the ratio's limit, k = 1.6
        assert abs(fit.params["k"] - 1.6) < 4 * fit.errors["k"] + 1e-6
    assert ev.chosen == form or ev.fit(ev.chosen).score <= fit.score
    # the exact law is at least as good as the others within the noise
    assert fit.score < 3.0


def test_exact_data_give_the_parameters_to_rounding():
    m = np.array(M, float)
    fit = fit_law(m, 0.01 + 0.5 * m ** -0.7, np.full(len(m), 1e-9), "power")
    assert fit.params["a"] == pytest.approx(0.01, abs=1e-7)
    assert fit.params["p"] == pytest.approx(0.7, rel=1e-5)
    assert fit.rms_residual < 1e-9


def test_a_wrong_law_gets_errors_as_large_as_its_misses():
    m = np.array(M, float)
    y = 0.5 * m ** -0.5  # eps_inf = 0, a law far from 1/m
    err = np.full(len(m), 1e-6)
    wrong = fit_law(m, y, err, "inverse_m")
    right = fit_law(m, y, err, "power")
    assert wrong.score > 100 * right.score
    assert abs(wrong.eps_inf) / wrong.eps_inf_error < 200  # scaled by its misfit


def test_size_points_mean_error_and_bracket_floor():
    rows = _rows("perfect", lambda m: 1.0 / m, seeds=(0, 1), half=1e-3)
    pts = size_points(rows, "eps_vanish", "perfect")
    assert [p.m for p in pts] == list(M)
    assert all(p.error == pytest.approx(1e-3) for p in pts)  # identical seeds: the bracket floor
    assert size_points(rows, "eps_vanish", "one-point") == ()


def test_crossover_of_two_known_lines():
    # vacancy 0.01 + 0.6/m, perfect 0.02 + 0.36/m: equal at m* = 24
    rows = (_rows("one-point", lambda m: 0.01 + 0.6 / m)
            + _rows("perfect", lambda m: 0.02 + 0.36 / m))
    law = size_law(rows)
    c = law.crossover
    assert c.m_star == pytest.approx(24.0, rel=1e-6)
    assert c.sign_change == ((20, 28),)
    assert c.agree_from is None  # they part again beyond m*
    assert law.to_json()["crossover"]["m_star"] == c.m_star


# The one-point vacancy's fold_stable (= eps_vanish) and pitchfork, located exactly by
# validation.branches (errors < 1e-13), m = 10..40, seed 0.
MEASURED = {10: (0.112398848, 0.053090742), 12: (0.098676345, 0.042524725),
            16: (0.078830647, 0.029430834), 20: (0.065598723, 0.022460016),
            24: (0.056172618, 0.018116331), 30: (0.046095319, 0.013949874),
            40: (0.036296778, 0.010126654)}


def test_measured_folds_follow_a_law_with_a_stated_limit():
    m = np.array(sorted(MEASURED), float)
    y = np.array([MEASURED[int(k)][0] for k in m])
    err = np.full(len(m), 1e-9)  # the values carry 8-9 digits
    fits = {f: fit_law(m, y, err, f) for f in ("inverse_m", "rows", "power", "power0", "layering")}
    best = min(fits.values(), key=lambda f: f.score)
    # the vanishing strain falls more slowly than 1/m over these sizes: a power law with an
    # exponent below 1 fits best, its residuals far below the straight lines in 1/m and eps_rows
    assert best.form in ("power", "power0", "layering")
    assert 0.3 < fits["power0"].params["p"] < 1.0
    assert best.rms_residual < 0.3 * min(fits["inverse_m"].rms_residual, fits["rows"].rms_residual)
    assert math.isfinite(best.eps_inf) and math.isfinite(best.eps_inf_error)
    # eps_vanish / eps_rows climbs with m (1.03 at m = 10 up to 1.4 at m = 40)
    ratio = y / np.array([eps_rows(int(k)) for k in m])
    assert np.all(np.diff(ratio) > 0)


def _manufactured_law():
    rows = (_rows("one-point", lambda m: 0.01 + 0.6 / m)
            + _rows("one-point", lambda m: 0.008 + 0.5 / m, key="eps_split")
            + _rows("perfect", lambda m: 0.02 + 0.36 / m))
    merged = {}
    for r in rows:  # one row per point, both events of the vacancy in it
        k = (r.params["base"], r.params["m"], r.params["seed"])
        merged[k] = replace(merged.get(k, r), **{e: r.event(e) for e in ("eps_vanish", "eps_split")
                                                if r.event(e) is not None})
    return size_law(list(merged.values()))


def test_claims_rows_state_the_limit_and_the_crossover():
    from validation.vocabulary import CLAIM_COLUMNS as COLUMNS
    rows = size_law_claims(_manufactured_law())
    assert all(tuple(r) == COLUMNS for r in rows)
    assert len(rows) == 4
    assert rows[-1]["suite"] == "laws equal at m* = 24.0"
    assert rows[1]["verdict"] == "differs"  # eps_split -> 0.8 %, not the paper's 6 %


def test_size_law_figure_and_table():
    from report.figures.size_law import fig_size_law, size_law_table
    law = _manufactured_law()
    fig = fig_size_law(law)
    assert len(fig.axes) == 2
    assert fig_size_law(law.to_json()).axes[1].get_xscale() == "log"  # (b): log m; (a): 1/m
    lines = size_law_table(law)
    assert len(lines) == 2 + len(M) + 3 + sum(len(e.fits) for e in (law.vanish, law.split,
                                                                     law.perfect)) + 3 + 3


def test_a_negative_limit_is_not_chosen():
    # data of a pure power law with a curvature the offset law turns into a negative limit
    m = np.array(M, float)
    y = 0.7 * m ** -0.8 * (1 + 0.3 / m)
    rows = [_row("one-point", int(k), 0, eps_vanish=(float(v), 1e-6)) for k, v in zip(m, y)]
    ev = event_law(rows, "eps_vanish", "one-point")
    chosen = ev.fit()
    assert chosen.eps_inf + 2 * chosen.eps_inf_error >= 0
    if ev.fit("power").eps_inf + 2 * ev.fit("power").eps_inf_error < 0:
        assert ev.chosen != "power"


def test_the_scans_brackets_hold_the_continuations_exact_folds():
    # two independent measurements of eps_vanish: the scan's bisected bracket (validation.scans.runner,
    # scans/results/sizes.json) and the continuation's located fold (MEASURED)

    from validation.scans.size_law import size_rows
    folder = REPO / "scans" / "results"
    rows = [r for r in size_rows(folder) if r.params["base"] == "one-point"]
    if not rows:
        pytest.skip("scans/results/sizes.json is not there (make sizes)")
    checked = 0
    for r in rows:
        m = r.params["m"]
        if m in MEASURED:
            lo, hi = r.eps_vanish.bracket
            assert lo <= MEASURED[m][0] <= hi, (m, r.params["seed"], lo, hi)
            checked += 1
    assert checked >= 8  # m = 10, 20, 40 with their seeds
    law = size_law(size_rows(folder))
    assert law.vanish.chosen is not None and law.perfect.chosen is not None


def test_local_exponents_of_a_power_law_and_of_a_finite_limit():
    pure = event_law(_rows("one-point", lambda m: 0.5 * m ** -0.8), "eps_vanish", "one-point")
    assert all(p == pytest.approx(0.8, rel=1e-9) for _, p in pure.local_p)
    fin = event_law(_rows("one-point", lambda m: 0.01 + 0.5 / m), "eps_vanish", "one-point")
    ps = [p for _, p in fin.local_p]
    assert all(b < a for a, b in zip(ps, ps[1:]))  # falling toward 0: the limit shows


def test_the_fit_window_of_an_exact_law_is_flat():
    law = lambda m: eps_rows(m) * (1.6 - 3.0 * m ** -0.8)  # noqa: E731
    ev = event_law(_rows("one-point", law, half=1e-8), "eps_vanish", "one-point", m_min=20)
    assert ev.chosen == "layering"
    assert [m0 for m0, _, _ in ev.window] == [20, 28, 40, 57]  # each leaves >= 1 dof
    assert all(v == pytest.approx(1.6, abs=1e-4) for _, v, _ in ev.window)


def test_write_size_law_round_trip(tmp_path):
    import json

    from validation.scans.size_claims import write_size_law
    assert write_size_law(tmp_path) is None  # no tables: nothing written
    rows = _rows("one-point", lambda m: 0.01 + 0.6 / m) + _rows("perfect", lambda m: 0.02 + 0.36 / m)
    (tmp_path / "sizes.json").write_text(json.dumps(ScanTable("sizes", tuple(rows), 0, 0).to_json()))
    law = write_size_law(tmp_path)
    assert json.loads((tmp_path / "size-law.json").read_text()) == json.loads(json.dumps(law.to_json()))
    assert (tmp_path / "size-law-claims.csv").read_text().startswith("claim,")
