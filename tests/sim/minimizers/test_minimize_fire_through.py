"""fire_through: FIRE slides through the first indefinite Hessian of a Newton relaxation, Newton
finishes. The option is checked, leaves the default's scene keys and numbers alone, reaches a
certified minimum from a start where the Hessian is indefinite, and only fires there."""
import math

import numpy as np
import pytest

from sim.contact import Law
from sim.linalg.factor import factorize_shifted
from sim.lattice import lattice_positions
from sim.minimizers.minimize import relax, verify_minimum
from sim.neighbours import cell_list_pairs
from sim.protocol import energy_drops, run
from sim.scene import named_scene
from sim.scene_file import scene_from_dict


@pytest.fixture(scope="module")
def box():
    s = named_scene("one-point", m=8)
    law = Law.from_scene(s)
    pos, _ = lattice_positions(s.m, s.n, s.vacancies)
    H = s.height(0.05)
    return s, law, pos, H


def _start(pos, s, H, amp, seed=3):
    p = pos + amp * np.random.default_rng(seed).uniform(-1, 1, pos.shape)
    p[:, 1] *= H / s.H0
    return p


def test_scene_option_is_checked_and_the_default_keeps_the_key():
    s = named_scene("one-point", m=8)
    assert "fire_through" not in s.to_dict()
    t = s.replace(fire_through=1e-7)
    assert t.key() != s.key()
    assert scene_from_dict(t.to_dict()) == t
    for bad in (0.0, -1e-7, math.nan, math.inf, 1e-2):
        with pytest.raises(ValueError, match="fire_through"):
            s.replace(fire_through=bad)
    with pytest.raises(ValueError, match="fire_through: set only with minimizer"):
        s.replace(minimizer="fire", fire_through=1e-7)


def test_relax_refuses_a_bad_fire_through(box):
    s, law, pos, H = box
    with pytest.raises(ValueError, match="fire_through must be None or a finite max force > 0"):
        relax(pos, s.W, H, law, fire_through=-1.0)


@pytest.mark.parametrize("amp", [0.05, 0.1, 0.2])
def test_from_an_indefinite_start_it_slides_once_and_newton_certifies_the_minimum(box, amp):
    s, law, pos, H = box
    p = _start(pos, s, H, amp)
    i_p, j_p = cell_list_pairs(p, s.W, H, 2.0 * law.R + s.skin_length)
    _, sigma = factorize_shifted(p, i_p, j_p, s.W, H, *law.args())
    assert sigma > 0.0  # the premise: the start's Hessian is not positive definite
    plain = relax(p, s.W, H, law)
    slid = relax(p, s.W, H, law, fire_through=1e-6)
    assert slid.converged and slid.fmax <= 1e-9
    assert slid.n_fallback >= 1  # the slide ran (once: it is counted as a fallback)
    assert slid.n_force_evals > plain.n_force_evals  # FIRE's evaluations are counted
    assert verify_minimum(slid.pos_n2, s.W, H, law).positive_definite
    # this small packing has one minimum near the start: both paths end in it
    assert slid.energy == pytest.approx(plain.energy, rel=1e-12)
    assert np.max(np.abs(slid.pos_n2 - plain.pos_n2)) < 1e-6


def test_where_every_hessian_is_positive_definite_nothing_changes(box):
    s, law, pos, H = box
    m0 = relax(_start(pos, s, H, 1e-3), s.W, H, law, tol_abs=1e-11)
    p = m0.pos_n2.copy()
    p[:, 1] *= s.height(0.051) / H  # a small push from a minimum: a convex start
    a = relax(p, s.W, s.height(0.051), law)
    b = relax(p, s.W, s.height(0.051), law, fire_through=1e-7)
    assert a.n_fallback == b.n_fallback == 0
    assert np.array_equal(a.pos_n2, b.pos_n2) and a.energy == b.energy
    assert a.residuals == b.residuals


def test_a_sweep_through_rearrangements_records_only_certified_minima():
    s = named_scene("one-point", m=8, strain_max=0.16)
    a = run(s)
    b = run(s.replace(fire_through=1e-7))
    assert len(a.steps) == len(b.steps)
    assert all(x.converged and x.is_minimum for x in b.steps)
    # before the first rearrangement (the first energy drop) the branch is unique and both
    # paths give it to round-off; both find that drop at the same push; the minimum after it may
    # differ (an inertial slide may settle elsewhere)
    drops_a = energy_drops([x.strain for x in a.steps], [x.energy for x in a.steps])
    drops_b = energy_drops([x.strain for x in b.steps], [x.energy for x in b.steps])
    assert drops_a and drops_b and drops_a[0][:2] == drops_b[0][:2]
    first = next((k for k, (x, y) in enumerate(zip(a.steps, b.steps))
                  if abs(x.energy - y.energy) > 1e-12 * abs(x.energy)), None)
    assert first is None or a.steps[first].strain >= drops_a[0][1] - 1e-12
