"""The figures and tables of the box-scale, hysteresis and failure-site records (report/*): pure
functions of manufactured records, checked for what they draw and print."""
from __future__ import annotations

import numpy as np
import pytest

from report.figures.box_scale import box_scale_table, fig_box_scale
from report.figures.failure_site import failure_sites_table, fig_failure_sites
from report.figures.hysteresis import fig_hysteresis, hertz_reference, hysteresis_table
from validation.layering.box_scale import BoxPoint, event_scale, two_length_value
from validation.layering.failure_site import FieldSite
from validation.layering.hysteresis import Hysteresis, PathPoint, Spinodal, StrainPath


def _loop():
    load = [PathPoint(e, 2.0 * e ** 2.5, 5.0 * e ** 1.5, 19 if e < 0.0655 else 18, True, 0.01)
            for e in np.round(np.arange(1, 70) * 1e-3, 12)]
    unload = [PathPoint(e, 1.5 * e ** 2.5 + 1e-4, 4.0 * e ** 1.5, 18, True, 0.01)
              for e in np.round(np.arange(68, 35, -1) * 1e-3, 12)]
    return Hysteresis("one-point", 20, 19, (19, 18), Spinodal((0.0655, 0.0656), 0.06555, 0.06559),
                      Spinodal((0.0365, 0.0366), 0.03655, 0.03659), 0.0506, 1e-9, 0.029, 0.113,
                      0.033, None, 0.066, StrainPath("load", 0.001, tuple(load)),
                      StrainPath("unload", 0.069, tuple(unload)), 1.0)


def test_hertz_reference_of_a_pure_hertz_branch():
    assert hertz_reference(_loop()) == pytest.approx(2.0, rel=1e-12)


def test_hysteresis_figure_marks_the_ends_and_the_maxwell_strain():
    lp = _loop()
    fig = fig_hysteresis([lp, lp.to_json()])  # records or their JSON
    top = fig.axes[0]
    xs = sorted(round(line.get_xdata()[0], 6) for line in top.get_lines()
                if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1])
    assert xs == [3.659, 5.06, 6.559]  # down, Maxwell, up in percent
    assert fig_hysteresis([]) is None
    t = hysteresis_table([lp])
    assert "| one-point | 20 × 19 | 6.5590 | 3.6590 | 5.0600" in t and "| 2.900 |" in t


def test_box_scale_figure_and_table():
    pts = [BoxPoint("one-point", m, n, 2 + (n - 1) * 3 ** 0.5, 2.0 * m,
                    float(two_length_value(2 + (n - 1) * 3 ** 0.5, 2.0 * m, 1.1, 0.95, 3.5)))
           for m in (10, 20, 40, 80) for n in (11, 19, 39, 79)]
    es = event_scale(pts)
    from validation.layering.box_scale import EventScale
    es = EventScale("one-point", "eps_vanish", *[getattr(es, f) for f in (
        "points", "power_all", "power_wide", "power_tall", "cuts_height", "cuts_width",
        "two_length", "wide_ratio_mean", "wide_ratio_std")])
    fig = fig_box_scale([es])
    assert fig is not None and len(fig.axes) == 3
    t = box_scale_table([es])
    assert "1.100 ± 0.000, 0.950 ± 0.000, 3.50" in t
    assert fig_box_scale([]) is None


def test_failure_site_table_gives_shares_beside_areas():
    shares = dict(corners=0.15, **{"side walls": 0.34}, floor=0.03, piston=0.03, vacancy=0.0, bulk=0.45)
    areas = dict(corners=0.12, **{"side walls": 0.12}, floor=0.08, piston=0.08, vacancy=0.0, bulk=0.60)
    site = FieldSite(shares, areas, 0.17, (32.7, 12.6), (58, 39.1, 3.3))
    rec = dict(name="perfect", m=20, n=19, W=40.0, H=31.3, bracket=(0.0553, 0.05531),
               end_kind="fold", end_strain=0.0553, mode=site.to_json(), jump=site.to_json(),
               max_move=0.68, rows=(19, 19), vacancies=(), pos=((1.0, 1.0), (3.0, 1.0), (39.0, 3.3)),
               mode_n2=((0.1, 0.0), (0.2, 0.0), (0.9, 0.3)), jump_n2=((0.0, 0.0), (0.1, 0.0), (0.5, 0.2)))
    t = failure_sites_table([rec])
    assert "fold at 5.5300 %" in t and "49 % (24 %)" in t and "| 0.17 |" in t
    assert fig_failure_sites([rec]) is not None
