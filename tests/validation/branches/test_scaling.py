"""validation.branches.scaling and .contacts: a contact switch and a large relative change of a
contact's overlap make a sample non-smooth; and (slow) the fold-scaling anomalies of the size series
and the two-point vacancy: fitted only where the branch is smooth, the slope is 1/2 (10 s)."""
import math

import numpy as np
import pytest

from sim.equilibria import Packing
from sim.protocol import blas_threads
from sim.scene import named_scene
from validation.branches.contacts import gaps, switched
from validation.branches.path import stable_path, sweep_for_branches
from validation.branches.scaling import SMOOTH_RTOL, fold_scaling, overlap_change
from validation.branches.scene import DEFAULT_STEP, RESIDUAL_TOL


def test_overlap_change_and_switches():
    here = {(0, 1): -1e-4, (1, 2): 2e-4, (3, "floor"): -1e-2}
    assert overlap_change(here, {(0, 1): -1.05e-4, (1, 2): 1e-4, (3, "floor"): -1e-2}) == \
        pytest.approx(0.05)
    assert overlap_change(here, {(1, 2): 2e-4}) == math.inf      # the contact left the list
    opening, closing = switched(here, {(0, 1): 1e-6, (1, 2): -1e-6, (3, "floor"): -1e-2})
    assert opening == [(0, 1)] and closing == [(1, 2)]
    assert 0 < SMOOTH_RTOL < 1


def test_gaps_of_a_lattice_state():
    sc = named_scene("perfect", m=6)
    pk = Packing.from_scene(sc)
    from sim.lattice import lattice_positions
    pos, _ = lattice_positions(sc.m, sc.n, (), sc.R)
    g = gaps(pk, pos.ravel(), 0.0)
    assert abs(g[(0, 1)]) < 1e-12                     # neighbours in a row touch
    assert abs(g[(0, "left")]) < 1e-12 and abs(g[(0, "floor")]) < 1e-12


#: the former fit's window: 7 arclengths 1e-3..1e-6, every stable sample
OLD_WINDOW = tuple(float(s) for s in np.geomspace(1e-3, 1e-6, 7))


@pytest.mark.parametrize("name, m, old", [("one-point", 32, 0.2922), ("two-point", 20, 0.4709)])
def test_anomalous_slopes_are_one_half_where_the_branch_is_smooth(name, m, old):
    """The anomaly reproduced and explained: over the former window (7 arclengths 1e-3..1e-6,
    every stable sample) the slope is 0.2922 +- 0.0097 (m = 32) and 0.4709 +- 0.0041
    (two-point), as reported; a contact is nearly tangent at the fold (overlap 3.3e-5 R and
    4.9e-4 R) and its overlap changes by more than 10 % beyond eps_c - eps ~ 1.5e-9 and 8e-9;
    nearer the fold, where the branch is smooth, the slope is 1/2."""
    sc = named_scene(name, m=m)
    pk = Packing.from_scene(sc, force_tol=RESIDUAL_TOL)
    with blas_threads(1):
        scn, state = sweep_for_branches(sc)
        path = stable_path(scn, pk, state, ds=DEFAULT_STEP, tol=RESIDUAL_TOL)
        s, f = path.fold_stable
        r = fold_scaling(pk, path.segments[s].system, f, tol=RESIDUAL_TOL)
        former = fold_scaling(pk, path.segments[s].system, f, arclengths=OLD_WINDOW,
                              tol=RESIDUAL_TOL)
    assert former.slope_all == pytest.approx(old, abs=2e-3) and former.n_all == 7
    assert former.slope is None and former.n_points < 4   # too few of them are smooth to fit
    assert not r.smooth and r.dropped >= 1 and r.nearest_overlap < 1e-3
    assert r.n_points >= 4 and abs(r.slope - 0.5) < 0.005
    # blind to the contacts, the fit over every stable sample is the anomaly: far from 1/2
    assert r.n_all == r.n_points + r.dropped and r.slope_all < r.slope - 0.015
    assert abs(r.slope_all - 0.5) > 5 * r.error_all
