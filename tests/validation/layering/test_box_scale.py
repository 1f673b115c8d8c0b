"""Height and width apart (validation.layering.box_scale): the fits recover manufactured laws, and the
committed scans give the regimes the findings state."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.lattice import SQRT3, box_width, stress_free_height
from validation.layering.box_scale import (BoxPoint, box_points, box_scale, event_scale, power_fit,
                                  table_rows, two_length_fit, two_length_value)
from tests import REPO as REPO_ROOT

MS = (10, 14, 20, 28, 40, 56, 80)
NS = (11, 15, 19, 23, 27, 31, 39, 47, 55, 79)


def _grid():
    H0 = np.array([stress_free_height(n) for m in MS for n in NS])
    W = np.array([box_width(m) for m in MS for n in NS])
    return H0, W


def test_power_fit_recovers_known_exponents_and_their_error():
    H0, W = _grid()
    rng = np.random.default_rng(3)
    noise = 0.02
    eps = 0.9 * H0 ** -1.0 * W ** -0.2 * np.exp(noise * rng.standard_normal(H0.size))
    f = power_fit([H0, W], eps, ("H0", "W"))
    assert f.variables == ("H0", "W") and f.n_points == H0.size
    for p, e, true in zip(f.p, f.p_err, (1.0, 0.2)):
        assert abs(p - true) < 4 * e
        assert 0.2 * noise / math.sqrt(H0.size) < e < 5 * noise  # an error of the right size
    assert f.rms == pytest.approx(noise, rel=0.3)
    assert f.c == pytest.approx(0.9, rel=0.2)
    with pytest.raises(ValueError, match="more than 3 boxes"):
        power_fit([H0[:3], W[:3]], eps[:3], ("H0", "W"))


def test_two_length_fit_recovers_a_manufactured_crossover():
    H0, W = _grid()
    eps = two_length_value(H0, W, 1.08, 0.97, 3.4)
    f = two_length_fit(H0, W, eps)
    assert (f.a, f.c, f.s) == pytest.approx((1.08, 0.97, 3.4), rel=1e-5)
    assert f.rms < 1e-8
    # the one-length laws miss: each length alone cannot describe both regimes
    assert f.height_only_rms > 0.1 and f.width_only_rms > 0.3
    # divided by eps_rows the law depends on W / H0 alone
    r1 = two_length_value(40.0, 80.0, 1.08, 0.97, 3.4) * 40.0 / SQRT3
    r2 = two_length_value(80.0, 160.0, 1.08, 0.97, 3.4) * 80.0 / SQRT3
    assert r1 == pytest.approx(r2, rel=1e-12)


def test_regimes_of_a_manufactured_two_length_map():
    H0, W = _grid()
    pts = [BoxPoint("x", m, n, h, w, float(two_length_value(h, w, 1.0, 1.0, 8.0)))
           for (m, n), h, w in zip([(m, n) for m in MS for n in NS], H0, W)]
    es = event_scale(pts)
    assert es.power_wide.p == pytest.approx((1.0, 0.0), abs=0.02)  # height sets it
    assert es.power_tall.p[1] > 0.8 and es.power_tall.p[0] < 0.15   # width sets it
    assert es.wide_ratio_mean == pytest.approx(1.0, abs=0.01)
    assert set(es.cuts_height) == set(MS) and set(es.cuts_width) == set(NS)


def test_box_points_average_seeds_and_default_to_the_size_series():
    rows = [dict(name="one-point", params=dict(base="one-point", m=20, seed=s),
                 eps_vanish=dict(value=v, bracket=[v, v])) for s, v in ((0, 0.06), (1, 0.07))]
    rows.append(dict(name="perfect", params=dict(base="perfect", m=20, n=11, seed=0),
                     eps_vanish=dict(value=0.09, bracket=[0.09, 0.09])))
    (p,) = box_points(rows, "eps_vanish", "one-point")
    assert (p.m, p.n, p.eps) == (20, 19, pytest.approx(0.065))
    assert p.H0 == stress_free_height(19) and p.W == 40.0
    (q,) = box_points(rows, "eps_vanish", "perfect")
    assert q.n == 11


@pytest.mark.skipif(not (REPO_ROOT / "scans" / "results" / "aspect.json").exists(),
                    reason="the committed aspect scan is not there")
def test_committed_scans_height_sets_wide_boxes_width_sets_tall_ones():
    scales = {(s.base, s.key): s for s in box_scale(table_rows(REPO_ROOT / "scans" / "results"))}
    for base in ("one-point", "perfect"):
        s = scales[(base, "eps_vanish")]
        pw, pt = s.power_wide, s.power_tall
        assert abs(pw.p[0] - 1.0) < 3 * pw.p_err[0] + 0.03 and abs(pw.p[1]) < 3 * pw.p_err[1] + 0.03
        assert pt.p[1] > 0.7 and pt.p[0] < 0.2
        assert 1.0 < s.wide_ratio_mean < 1.15  # the row-squeezing strain, within 15 %
