"""The layering transition loaded and unloaded (validation.layering.hysteresis): the Maxwell strain of
manufactured branches, and the loop of a small box checked against its own definitions."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.contact import Law
from sim.scene import named_scene
from validation.layering.hysteresis import Hysteresis, branch_crossings, grid_crossing, hysteresis_loop
from validation.layering.jumps import JUMP_DISTANCE, relax_at
from validation.analysis.order import count_rows


def test_grid_crossing_of_manufactured_hertz_branches():
    # U_n = 2 eps^(5/2), U_(n-1) = eps^(5/2) + 1e-3: equal energies at eps^(5/2) = 1e-3
    eps = np.round(np.arange(40, 90) * 1e-3, 12)
    du = (eps ** 2.5 + 1e-3) - 2.0 * eps ** 2.5
    exact = 1e-3 ** 0.4
    e0, err = grid_crossing(eps, du)
    assert abs(e0 - exact) < 1e-9
    assert err >= abs(e0 - exact)  # the error estimate covers the true error
    # the linear zero alone is off by far more than the cubic's: the estimate is not trivial
    k = int(np.flatnonzero(np.sign(du[:-1]) != np.sign(du[1:]))[0])
    lin = eps[k] - du[k] * (eps[k + 1] - eps[k]) / (du[k + 1] - du[k])
    assert abs(lin - exact) > 100 * abs(e0 - exact)


def test_branch_crossings_use_only_shared_strains():
    # loading grid 1..10, unloading grid 4..12 (other points): one sign change, between 6 and 7
    s_a = np.arange(1, 11) * 0.01
    s_b = np.arange(4, 13) * 0.01
    u_a = s_a ** 2
    u_b = 0.5 * s_b ** 2 + 0.0021  # crosses u_a where s^2 = 0.0042: s = 0.0648
    cross = branch_crossings(s_a, u_a, s_b, u_b)
    assert len(cross) == 1
    lo, hi, du_lo, du_hi = cross[0]
    assert (lo, hi) == (0.06, 0.07) and du_lo > 0 > du_hi
    assert branch_crossings(s_a, u_a, s_b, u_a[3:] * 0 + 10.0) == []  # never below: no crossing


@pytest.fixture(scope="module")
def loop_m10():
    return hysteresis_loop(named_scene("one-point", m=10), start_after=2)


def test_loop_ends_bracket_their_folds_and_order(loop_m10):
    h = loop_m10
    assert h.rows == (9, 8)
    lo, hi = h.up.bracket
    assert hi - lo <= 1e-4 + 1e-12
    assert h.up.fold is not None and lo - 1e-9 <= h.up.fold <= hi + 1e-9  # the fold where it jumps
    assert h.down is not None
    # a first-order transition: the unloading end, the Maxwell strain and the loading end in order
    assert h.down.best < h.maxwell < h.up.best
    assert h.width == pytest.approx(h.up.best - h.down.best)
    assert h.gap_up > 0  # the jump at the loading end releases energy at fixed strain
    # the loading end is validation.analysis.critical's eps_vanish of the same scene (bisected there to 1e-4)
    assert abs(h.up.best - 0.11240625) < 1e-4


def test_both_states_are_minima_with_equal_energy_at_the_maxwell_strain(loop_m10):
    h = loop_m10
    sc = named_scene("one-point", m=10).replace(observables=("positions",), stop="strain_max")
    law = Law.from_scene(sc)
    from validation.layering.hysteresis import loading_path, unloading_path
    sc, load, pos = loading_path(sc, after=3)
    _, _, _, rows = load.arrays()
    drop = int(np.argmax(rows < rows[0]))
    k0 = int(round(load.points[drop].strain / sc.strain_step))
    unload, upos = unloading_path(sc, pos[drop], k0, load, law)
    # the grid states that bracket eps_M on each branch, relaxed at eps_M
    lo = math.floor(h.maxwell / sc.strain_step) * sc.strain_step
    i_a = next(i for i, q in enumerate(load.points) if abs(q.strain - lo) < 1e-12)
    i_b = next(i for i, q in enumerate(unload.points) if abs(q.strain - lo - sc.strain_step) < 1e-12)
    p_a, u_a, _, min_a, move_a = relax_at(sc, pos[i_a], lo, h.maxwell, law)
    p_b, u_b, _, min_b, move_b = relax_at(sc, upos[i_b], lo + sc.strain_step, h.maxwell, law)
    assert min_a and min_b and move_a < JUMP_DISTANCE and move_b < JUMP_DISTANCE
    assert count_rows(p_a) == 9 and count_rows(p_b) == 8  # two minima coexist there
    assert abs(u_a - u_b) < 1e-7 * abs(u_a)  # with equal energy: the Maxwell strain


def test_unloading_retraces_the_loading_path_above_the_jump(loop_m10):
    # unloaded from two pushes past the drop, the packing follows the (n-1)-row states the loading
    # path went through, point for point, and stays on that branch below the loading end
    h = loop_m10
    on_load = {round(q.strain, 12): q for q in h.loading.points}
    drop = next(q.strain for q in h.loading.points if q.n_rows < h.rows[0])
    above = [q for q in h.unloading.points if q.strain >= drop - 1e-12]
    assert above
    for q in above:
        ref = on_load[round(q.strain, 12)]
        assert q.n_rows == ref.n_rows == h.rows[1]
        assert q.energy == pytest.approx(ref.energy, rel=1e-9)
    below = [q for q in h.unloading.points if h.down.bracket[1] <= q.strain < drop - 1e-12]
    assert below and all(q.n_rows == h.rows[1] and not q.jumped and q.is_minimum for q in below)


def test_record_round_trips_through_json(loop_m10):
    import json
    d = json.loads(json.dumps(loop_m10.to_json()))
    back = Hysteresis.from_json(d)
    assert back == loop_m10


def test_a_scene_whose_rows_never_drop_is_refused():
    sc = named_scene("one-point", m=10, strain_max=0.02)
    with pytest.raises(ValueError, match="rows never drop"):
        hysteresis_loop(sc)
