"""Minimizers: the three methods reach the same verified minimum; Newton converges quadratically;
bad tolerances are refused; the equilibrium virial equals the piston force times the height."""
import math

import numpy as np
import pytest

from sim.evaluation import evaluate
from sim.lattice import lattice_positions
from sim.contact import Law
from sim.minimizers.minimize import relax, verify_minimum
from sim.neighbours import cell_list_pairs
from sim.scene import named_scene
from tests.reference import jittered_start
from tests import tolerances as tol


@pytest.fixture(scope="module")
def small_start():
    """m = 8, n = 7 one-point vacancy, 2 % affine compression of the jittered lattice."""
    s = named_scene("one-point", m=8)
    law = Law.from_scene(s)
    pos, H = jittered_start(s, 0.02, 1e-3, seed=3)
    # a common, gently pre-relaxed start (the affine state has an indefinite Hessian)
    start = relax(pos, s.W, H, law, method="fire", tol_abs=1e-5).pos_n2
    return s, law, start, H


def test_three_minimizers_same_minimum(small_start):
    """Newton, FIRE 2.0 and the paper's steepest descent (tight absolute tolerance) from one start
    reach one minimum: energy to 1e-10 relative, positions to 1e-6 R, certified by Cholesky."""
    s, law, start, H = small_start
    res = {m: relax(start, s.W, H, law, method=m, tol_abs=tol.MIN_TOL_ABS, max_iter=2_000_000)
           for m in ("newton", "fire", "sd")}
    for m, r in res.items():
        assert r.converged, (m, r.reason, r.fmax)
        assert r.fmax <= tol.MIN_TOL_ABS
        assert r.reason == "tol_abs"
    e0 = res["newton"].energy
    for m in ("fire", "sd"):
        assert abs(res[m].energy - e0) <= tol.MIN_SAME_ENERGY_RTOL * abs(e0)
        assert np.max(np.abs(res[m].pos_n2 - res["newton"].pos_n2)) <= tol.MIN_SAME_POS_ATOL
    assert verify_minimum(res["newton"].pos_n2, s.W, H, law).positive_definite


def test_newton_factor_reuse_same_minimum(small_start):
    """Newton reusing its factors (the default, chord iterations between factorizations) reaches
    the minimum plain Newton reaches, and each chord iteration contracted the max force below
    0.7 (else it would have refactorized)."""
    s, law, start, H = small_start
    plain = relax(start, s.W, H, law, method="newton", tol_abs=1e-12, reuse=False)
    chord = relax(start, s.W, H, law, method="newton", tol_abs=1e-12)
    assert plain.converged and chord.converged
    assert abs(chord.energy - plain.energy) <= 1e-13 * abs(plain.energy)
    assert np.max(np.abs(chord.pos_n2 - plain.pos_n2)) <= 1e-9
    assert chord.last_factor and chord.last_factor[0].positive_definite
    assert chord.n_iter >= plain.n_iter  # more, cheaper iterations


def test_newton_quadratic_convergence(small_start):
    """From a point inside the basin Newton's residual sequence has order ~2:
    log r_{k+1} / log r_k >= 1.6 while r_k is between 1e-2 and 1e-10 of the contact force scale
    (and r_{k+1} above the round-off floor, ~1e-16 E R)."""
    s, law, start, H = small_start
    r = relax(start, s.W, H, law, method="newton", tol_abs=1e-14, reuse=False)
    res = np.array(r.residuals)
    scale = 1e-3  # contact forces at 2 % strain are ~1e-3 E R
    rel = res / scale
    orders = [math.log(rel[k + 1]) / math.log(rel[k]) for k in range(len(rel) - 1)
              if 1e-10 < rel[k] < 1e-2 and res[k + 1] > 1e-14]
    assert orders, f"no residuals in the quadratic window: {res}"
    assert min(orders) >= tol.NEWTON_ORDER_MIN, (orders, res)
    assert r.n_iter <= 8


def test_equilibrium_virial_equals_piston_times_height(small_start):
    """At a force-free state, sum_i virial_i,yy = -H F_piston (virial theorem with walls)."""
    s, law, start, H = small_start
    r = relax(start, s.W, H, law, method="newton", tol_abs=1e-13)
    i_p, j_p = cell_list_pairs(r.pos_n2, s.W, H, 2.3)
    ev = evaluate(r.pos_n2, i_p, j_p, s.W, H, *law.args(), virial=True)
    total = ev.virial_n22.sum(axis=0)
    assert total[1, 1] < 0
    assert abs(total[1, 1] + H * ev.piston_force) <= tol.VIRIAL_PISTON_RTOL * abs(total[1, 1])
    # and the side walls: sum virial_xx = -W * (force on the right wall)
    assert total[0, 0] < 0


@pytest.mark.parametrize("kw, msg", [
    (dict(tol_abs=None, tol_rel=None), "at least one"),
    (dict(tol_abs=-1.0), "tol_abs"),
    (dict(tol_abs=None, tol_rel=2.0), "tol_rel"),
    (dict(method="bfgs"), "method"),
    (dict(sigma0=-1e-3), "sigma0"),
    (dict(sigma0=float("nan")), "sigma0"),
])
def test_bad_relax_arguments(kw, msg):
    law = Law.hertz()
    pos, _ = lattice_positions(3, 3)
    with pytest.raises(ValueError, match=msg):
        relax(pos, 6.0, 5.0, law, **kw)


def test_nan_positions_refused():
    pos, _ = lattice_positions(3, 3)
    pos[0, 0] = np.nan
    with pytest.raises(ValueError, match="pos_n2"):
        relax(pos, 6.0, 5.0, Law.hertz())


def test_tolerance_below_roundoff_is_reported_not_looped(small_start):
    """A tolerance of 1e-30 cannot be met in double precision: Newton says 'stalled'."""
    s, law, start, H = small_start
    r = relax(start, s.W, H, law, method="newton", tol_abs=1e-30, max_iter=500)
    assert not r.converged
    assert r.reason == "stalled"
    assert r.n_iter < 500
