"""The checks of a state an unchecked relaxation accepted (validation.paper.accepted): a relative stop
past a fold accepts a state that is no equilibrium, and the check says so; the Morse index from
the inertia; the checks of the paper's descent at small strains."""
import math

import numpy as np
import pytest

from sim.linalg.factor import hessian
from sim.evaluation import hessian_csr
from sim.minimizers.minimize import force_tolerance
from sim.neighbours import cell_list_pairs
from sim.protocol import run
from tests.sim.test_paper_relaxation import _sd, _state
from validation.paper.accepted import (AcceptedState, check_state, check_sweep, morse_count, morse_index,
                                 verdict)


def _fold_energy(x, a):
    """A 1-dof tilted double well E = x^4/4 - x^2/2 - a x: the left minimum exists for
    a < a_c = 2 / (3 sqrt(3)) and ends in a saddle-node fold at x = -1/sqrt(3); past it the force
    -E' = a - x^3 + x is small but nowhere zero on the left (the fold's ghost)."""
    return x ** 4 / 4 - x ** 2 / 2 - a * x, -(x ** 3 - x - a), 3 * x ** 2 - 1


def _descend(x, a, tau, s=1e-3):
    """The suite's reading of the paper's descent in one dof: x += mu F, mu = s / |F_0| fixed,
    stopped by the relative rule of sim.minimizers.minimize.force_tolerance."""
    _, f, _ = _fold_energy(x, a)
    tol = force_tolerance(abs(f), None, tau)
    mu = s / abs(f)
    for _ in range(10 ** 7):
        _, f, _ = _fold_energy(x, a)
        if abs(f) <= tol:
            return x
        x += mu * f
    raise AssertionError("no stop")


def _newton(x, a):
    for _ in range(200):
        _, f, k = _fold_energy(x, a)
        x += f / k if k > 0 else math.copysign(0.5, f)  # a descent step where E'' <= 0
    return x


def _check_1dof(x, a):
    _, f, k = _fold_energy(x, a)
    floor = -abs(f)  # the zero-mode floor at the residual force (R = 1)
    x_n = _newton(x, a)
    step = abs(f / (k - floor)) if k != floor else math.inf  # (H - floor I)^-1 F, as the particles'
    return verdict(morse_count([k], floor), step, abs(x_n - x)), x_n


def test_a_relative_stop_accepts_the_ghost_past_a_fold_and_the_check_flags_it():
    a_c = 2 / (3 * math.sqrt(3))
    # before the fold: the descent from the old minimum stops at the minimum, and the check agrees
    x = _descend(-1.0, 0.9 * a_c, 0.1)
    assert _check_1dof(x, 0.9 * a_c)[0] == "minimum"
    # past it: no minimum on the left, the force is >= a - a_c everywhere there; a stop at
    # tau |F_0| above that accepts a state by the vanished minimum, still moving
    a = 1.02 * a_c
    x = _descend(-1.0, a, 0.1)
    _, f, _ = _fold_energy(x, a)
    assert x < 0 and abs(f) >= a - a_c
    label, x_n = _check_1dof(x, a)
    assert label == "not an equilibrium" and x_n > 1.0  # Newton runs to the right well
    assert verdict(morse_count([-0.5], -1e-9), 1e-9, 2.0) == "saddle"


def test_morse_index_from_the_inertia_equals_the_eigenvalue_count():
    """The particle check counts unstable directions by the inertia of H - floor I; on a state
    with unstable directions (an unrelaxed, strongly perturbed packing) that equals the number of
    dense eigenvalues below the floor."""
    sc, law, pos, H = _state(m=6, eps=0.06)
    rng = np.random.default_rng(0)
    pos = pos + 0.05 * rng.standard_normal(pos.shape)
    i_p, j_p = cell_list_pairs(pos, sc.W, H, 2.3)
    hs = hessian(pos, i_p, j_p, sc.W, H, *law.args())
    lam = np.linalg.eigvalsh(hessian_csr(pos, i_p, j_p, sc.W, H, *law.args()).toarray())
    floor = -1e-6
    assert morse_count(lam, floor) >= 1
    assert morse_index(hs, floor) == morse_count(lam, floor)


def test_check_sweep_of_an_unchecked_run():
    """The paper's descent (tau = 1e-3) at small strains accepts minima: Morse index 0, Newton's
    minimum next to it, the same rows; every field recorded."""
    sc = _sd(strain_max=0.02)
    rows = check_sweep(sc, run(sc))
    assert len(rows) == 2 and all(isinstance(r, AcceptedState) for r in rows)
    for r in rows:
        assert r.verdict == "minimum" and r.morse_index == 0 and r.rows == r.newton_rows
        assert r.newton_distance < 1e-2 and r.newton_step < 1e-2 and r.energy >= r.newton_energy - 1e-12
        assert r.newton_is_minimum and r.lowest_eigenvalue > 0 and r.antisymmetry > 0
    with pytest.raises(ValueError, match="positions"):
        check_sweep(sc, run(sc.replace(observables=())))
    assert check_state(sc, run(sc).pos_n2, sc.height(0.02)).verdict == "minimum"
