"""The passing estimate's readings (validation.stress.passing_range): closed forms of the isotropic
readings, their 1 / h scaling, and the parsing of measured cases."""
from __future__ import annotations

import math

import pytest

from validation.stress.passing_range import HEIGHTS, isotropic_estimates, measured_cases


def test_isotropic_readings_closed_forms():
    e = isotropic_estimates(1.0)
    assert e["paper mu/(1-nu)"] == pytest.approx(math.sqrt(3) / (8 * math.pi), rel=1e-12)
    assert e["isotropic 2D"] == pytest.approx(1.0 / (3 * math.sqrt(3) * math.pi), rel=1e-12)
    # the missing area of a monovacancy b h = 2 sqrt(3) R^2, b = 2 R: h = sqrt(3) R
    hb = dict(HEIGHTS)["h = sqrt(3) R"]
    assert 2.0 * (2.0 * hb) == pytest.approx(2 * math.sqrt(3))
    f = isotropic_estimates(hb)
    for k in e:
        assert f[k] / e[k] == pytest.approx(2 / math.sqrt(3), rel=1e-12)  # eps_P ~ b / h


def test_estimate_falls_as_one_over_the_number_of_sites():
    one = isotropic_estimates(1.0)
    for nv in (2, 3):
        for k, v in isotropic_estimates(float(nv)).items():
            assert v == pytest.approx(one[k] / nv, rel=1e-12)


def test_measured_cases_span_the_seeds_and_read_n_v():
    rows = [dict(name="three-point", params=dict(base="three-point", m=20, seed=s),
                 eps_split=dict(value=v, bracket=[v, v]), eps_vanish=dict(value=0.06, bracket=[0.06, 0.06]))
            for s, v in ((0, 0.0432), (1, 0.0530))]
    rows.append(dict(name="two-vacancies", params=dict(base="two-vacancies", m=20, seed=0),
                     eps_split=None, eps_vanish=dict(value=0.055, bracket=[0.055, 0.055])))
    out = {c.base: c for c in measured_cases(rows)}
    assert out["three-point"].n_v == 3 and out["three-point"].split == (0.0432, 0.0530)
    assert out["two-vacancies"].n_v == 1 and out["two-vacancies"].split is None
