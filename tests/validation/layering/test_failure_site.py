"""Where a packing fails first (validation.layering.failure_site): the regions and the field statistics
on manufactured fields, and the first failure of the m = 20 boxes."""
from __future__ import annotations

import numpy as np
import pytest

from sim.scene import named_scene
from validation.layering.failure_site import REGIONS, failure_site, field_site, region_of


def test_regions_of_known_positions():
    W, H = 40.0, 30.0
    pos = np.array([[1.0, 1.0], [1.0, 15.0], [20.0, 1.0], [20.0, 29.0], [20.0, 15.0],
                    [30.0, 15.0], [39.0, 29.5]])
    reg = [REGIONS[k] for k in region_of(pos, W, H, vacancies_v2=[[20.0, 16.0]])]
    assert reg == ["corners", "side walls", "floor", "piston", "vacancy", "bulk", "corners"]


def test_field_site_of_a_localized_and_a_uniform_field():
    W, H = 40.0, 30.0
    xs, ys = np.meshgrid(np.arange(1.0, 40.0, 2.0), np.arange(1.0, 30.0, 2.0))
    pos = np.column_stack([xs.ravel(), ys.ravel()])
    reg = region_of(pos, W, H)
    one = np.zeros_like(pos)
    one[0] = (0.3, 0.4)  # the corner particle (1, 1) alone
    s = field_site(one, pos, reg)
    assert s.shares["corners"] == pytest.approx(1.0)
    assert s.participation == pytest.approx(1.0 / len(pos))
    assert s.peak[0] == 0 and s.dominant == "corners"
    u = field_site(np.ones_like(pos), pos, reg)
    assert u.participation == pytest.approx(1.0)
    for r in REGIONS:
        assert u.shares[r] == pytest.approx(u.areas[r])
    assert u.centroid == pytest.approx((pos[:, 0].mean(), pos[:, 1].mean()))


@pytest.fixture(scope="module")
def sites_m20():
    return {b: failure_site(named_scene(b, m=20)) for b in ("perfect", "one-point")}


def test_the_perfect_lattice_fails_first_at_a_side_wall_before_its_rows_drop(sites_m20):
    f = sites_m20["perfect"]
    assert f.end_kind == "fold" and f.rows == (19, 19)  # a rearrangement that keeps the rows
    assert 0.054 < f.bracket[0] < 0.0562  # before its rows drop (fold of that branch 5.619 %)
    wall = f.mode.shares["side walls"] + f.mode.shares["corners"]
    area = f.mode.areas["side walls"] + f.mode.areas["corners"]
    assert wall > 1.8 * area  # the mode lives at the side walls
    assert f.mode.participation < 0.3 and f.max_move > 0.2


def test_the_vacancy_lattice_fails_first_at_its_row_drop_by_a_box_wide_mode(sites_m20):
    f = sites_m20["one-point"]
    assert f.rows == (19, 18)  # its first failure is the layering transition itself
    assert f.end_strain == pytest.approx(0.0655987226, abs=1e-8)  # the fold of section 5
    assert f.mode.participation > 0.4  # spread over the box, against < 0.3 at the walls
    assert abs(f.mode.centroid[0] - f.W / 2) < 1.0
    assert f.mode.shares["side walls"] + f.mode.shares["corners"] < \
        f.mode.areas["side walls"] + f.mode.areas["corners"]
