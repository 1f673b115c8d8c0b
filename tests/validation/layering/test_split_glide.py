"""eps_split read closely (validation.layering.split_glide): a threshold on a steady glide, and the
1 % push's split a reading at the vanishing, not another minimum."""
from __future__ import annotations

import pytest

from sim.scene import named_scene
from validation.layering.split_glide import glide_is_steady, split_glide, threshold_crossing


def test_threshold_crossing_reads_the_first_push_past_it():
    s = [0.01, 0.02, 0.03, 0.04]
    d = [1.6, 3.4, 3.4, 7.2]
    assert threshold_crossing(s, d, 2.0) == (0.01, 0.02)
    assert threshold_crossing(s, d, 4.0) == (0.03, 0.04)
    assert threshold_crossing(s, d, 8.0) is None


@pytest.fixture(scope="module")
def glide_m20():
    return split_glide(named_scene("one-point", m=20), n_matches=3)


def test_split_moves_with_its_threshold_on_a_steady_glide(glide_m20):
    g = glide_m20
    assert glide_is_steady(g)  # no jump between the onset and the vanishing
    mids = [0.5 * sum(g.thresholds[k]) for k in (1.0, 2.0, 3.0)]
    assert mids[0] < mids[1] < mids[2] < g.vanish[0]  # each spacing further, a later "split"
    assert mids[2] == pytest.approx(0.063656, abs=1e-4)  # the suite's eps_split at 3 spacings
    assert mids[2] - mids[0] > 0.004  # by more than 0.4 % strain over two spacings
    assert 4.0 in g.at_vanish  # 4 spacings are not reached before the dislocations vanish
    # the distance read grows with strain, in steps of about one spacing, from the bound pair
    # (between steps it shrinks a little with the compression of the lattice)
    d = [s.distance for s in g.steps if g.onset <= s.strain < g.vanish[0] and s.distance > 0]
    assert all(b > a - 0.1 for a, b in zip(d, d[1:])) and d[-1] - d[0] > 3.0


def test_a_coarse_push_reaches_the_same_minima_between_split_and_vanishing(glide_m20):
    assert len(glide_m20.matches) == 3
    for x in glide_m20.matches:
        assert x.start == pytest.approx(0.06)  # one push from the 1 % grid's state at 6 %
        assert x.both_minima
        assert x.max_distance < 1e-5 and abs(x.energy_difference) < 1e-12
        assert x.distance_coarse == pytest.approx(x.distance_fine)
