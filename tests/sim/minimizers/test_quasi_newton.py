"""sim.minimizers.quasi_newton: the preconditioned L-BFGS phase Newton runs on the sparse path.

Checked: the two-loop recursion is the BFGS inverse-Hessian (symmetric, positive definite, the
secant condition on its newest pair, P^-1 without pairs); on a quadratic whose Hessian is the
preconditioner one step lands on the minimum; on a non-quadratic manufactured energy the phase
converges to the known minimum; and a Newton relaxation of a packing on the sparse path reaches
the same minimum with and without the phase, with far fewer factorizations and the sparse
pattern kept over pair-list rebuilds."""
from dataclasses import replace

import numpy as np
import pytest

import sim.linalg.factor as fa
from sim.minimizers import quasi_newton as qn
from sim.contact import Law
from sim.minimizers.minimize import relax
from sim.scene import named_scene
from tests.reference import jittered_start


def _spd(n, seed, cond=50.0):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return q @ np.diag(np.geomspace(1.0, cond, n)) @ q.T


def _dense_two_loop(s_hist, y_hist, p_inv):
    """The BFGS inverse update H <- (I - rho s y^T) H (I - rho y s^T) + rho s s^T, pair by pair."""
    h = p_inv.copy()
    eye = np.eye(h.shape[0])
    for s, y in zip(s_hist, y_hist):
        rho = 1.0 / (s @ y)
        h = (eye - rho * np.outer(s, y)) @ h @ (eye - rho * np.outer(y, s)) + rho * np.outer(s, s)
    return h


def test_two_loop_is_the_bfgs_inverse_hessian():
    n = 12
    a = _spd(n, 1)
    p = _spd(n, 2, cond=5.0)
    p_inv = np.linalg.inv(p)
    rng = np.random.default_rng(3)
    s_hist = [rng.standard_normal(n) for _ in range(5)]
    y_hist = [a @ s for s in s_hist]  # curvature pairs of the quadratic with Hessian a
    rho = [1.0 / (s @ y) for s, y in zip(s_hist, y_hist)]
    solve = lambda b: p_inv @ b  # noqa: E731
    cols = np.array([qn.two_loop(e, s_hist, y_hist, rho, solve) for e in np.eye(n)]).T
    assert np.allclose(cols, _dense_two_loop(s_hist, y_hist, p_inv), rtol=1e-10, atol=1e-12)
    assert np.allclose(cols, cols.T, atol=1e-12)
    assert np.min(np.linalg.eigvalsh(0.5 * (cols + cols.T))) > 0.0
    assert np.allclose(cols @ y_hist[-1], s_hist[-1], rtol=1e-10, atol=1e-12)  # secant
    q = rng.standard_normal(n)
    assert np.array_equal(qn.two_loop(q, [], [], [], solve), p_inv @ q)


def _quartic(a, c, x_star):
    """U(x) = (x - x*)^T a (x - x*) / 2 + c sum (x - x*)^4 / 4: minimum x*, Hessian a there."""
    def trial_point(pos, d, t, i_p, j_p, pos_ref, trial, f_t):
        trial[...] = pos + t * d.reshape(pos.shape)
        z = trial.ravel() - x_star
        e = 0.5 * z @ a @ z + 0.25 * c * np.sum(z ** 4)
        f_t[...] = -(a @ z + c * z ** 3).reshape(pos.shape)
        return e, float(np.max(np.hypot(f_t[:, 0], f_t[:, 1]))), False, i_p, j_p
    return trial_point


def _phase(a, c, p, x0, x_star, tol, **kw):
    tp = _quartic(a, c, x_star)
    pos = x0.copy()
    f = np.empty_like(pos)
    e, fm, *_ = tp(pos, np.zeros(pos.size), 0.0, None, None, None, pos.copy(), f)
    p_inv = np.linalg.inv(p)
    start = qn.Iterate(pos, f, e, fm, None, None, pos.copy(), np.empty_like(pos), np.empty_like(pos))
    at, *out = qn.lbfgs_phase(start, lambda b: p_inv @ b, tp, tol, 10.0, qn.PhaseLimits(**kw))
    return (at.pos, at.f, at.e, at.fm, at.i_p, at.j_p, at.pos_ref, at.trial, at.f_t, *out)


def test_one_step_on_a_quadratic_preconditioned_by_its_hessian():
    n = 16
    a = _spd(n, 4)
    x_star = np.random.default_rng(5).standard_normal(n)
    x0 = (x_star + np.random.default_rng(6).standard_normal(n)).reshape(-1, 2)
    out = _phase(a, 0.0, a, x0, x_star, 1e-11)
    pos, fm, n_iter, code = out[0], out[3], out[9], out[11]
    assert code == qn.CONVERGED and n_iter == 1
    assert np.allclose(pos.ravel(), x_star, atol=1e-10)


def test_phase_converges_on_a_non_quadratic_energy_with_a_stale_preconditioner():
    """The quartic term makes the Hessian change along the path; P = the Hessian at the minimum
    stays fixed (as the last minimum's factor does in a sweep); the BFGS pairs make up the rest."""
    n = 20
    a = _spd(n, 7)
    x_star = np.random.default_rng(8).standard_normal(n)
    x0 = (x_star + 0.8 * np.random.default_rng(9).standard_normal(n)).reshape(-1, 2)
    out = _phase(a, 5.0, a, x0, x_star, 1e-10, window=50, max_iter=500)
    pos, e, fm, n_iter, code, res = out[0], out[2], out[3], out[9], out[11], out[12]
    assert code == qn.CONVERGED and fm <= 1e-10
    assert np.allclose(pos.ravel(), x_star, atol=1e-9)
    assert len(res) == n_iter and res[-1] == fm


def test_phase_stops_when_it_stops_paying():
    """Without progress the phase hands back (SLOW), for Newton to factorize: a preconditioner
    ten thousand times too stiff makes every step tiny. It is the window rule that stops it, long
    before the iteration cap: a whole number of windows, the max force nowhere near the
    tolerance."""
    n = 10
    a = _spd(n, 10)
    x_star = np.zeros(n)
    x0 = np.random.default_rng(11).standard_normal(n).reshape(-1, 2)
    out = _phase(a, 0.0, 1e4 * np.eye(n), x0, x_star, 1e-12, window=5, max_iter=400, memory=1)
    n_iter, fm = out[9], out[3]
    assert out[11] == qn.SLOW and 5 <= n_iter < 400 and n_iter % 5 == 0
    assert fm > 1e9 * 1e-12


@pytest.fixture(scope="module")
def packing():
    """A jittered m = 12 one-point lattice compressed to 2 %, not relaxed."""
    s = named_scene("one-point", m=12)
    pos, H = jittered_start(s, 0.02, 2e-3, seed=1)
    return s, Law.from_scene(s), pos, H


def test_newton_on_the_sparse_path_reaches_the_same_minimum(packing, monkeypatch):
    """A relaxation chained from a first minimum (its factor the chord and preconditioner) on the
    supernodal path: with and without the L-BFGS phase, the same certified minimum to the
    tolerance, and with the phase fewer factorizations."""
    import sim.minimizers.newton as nw
    s, law, pos, H = packing
    monkeypatch.setattr(fa, "BANDED_MAX_KD", -1)
    made = []
    real_fs, real_newton = nw.factorize_shifted, nw.newton
    monkeypatch.setattr(nw, "factorize_shifted", lambda *a, **k: made.append(1) or real_fs(*a, **k))
    first = relax(pos, s.W, H, law, tol_abs=1e-11)
    chord = fa.factorize(first.pos_n2, *first.pairs, s.W, H, *law.args())
    assert first.converged and chord.kind == "cholmod" and chord.positive_definite
    H2 = H * (1.0 - 1e-2)
    start = first.pos_n2 + 0.05 * np.random.default_rng(4).uniform(-1, 1, pos.shape)
    start[:, 1] *= H2 / H
    out = {}
    for phase in (False, True):
        made.clear()
        monkeypatch.setattr("sim.minimizers.minimize.newton",
                            lambda *a, _p=phase, **k: real_newton(
                                *a[:4], replace(a[4], quasi_newton_phase=_p), **k))
        r = relax(start, s.W, H2, law, tol_abs=1e-11, chord=chord)
        assert r.converged and r.fmax <= 1e-11
        assert fa.factorize(r.pos_n2, *r.pairs, s.W, H2, *law.args()).positive_definite
        out[phase] = (r, len(made))
    (r0, n0), (r1, n1) = out[False], out[True]
    assert abs(r0.energy - r1.energy) <= 1e-12 * abs(r0.energy)
    assert np.max(np.abs(r0.pos_n2 - r1.pos_n2)) <= 1e-8
    assert n1 < n0, (n0, n1)


def test_a_pattern_serves_while_its_contacts_stay_inside(packing, monkeypatch):
    """The sparse pattern is kept over pair-list rebuilds while every contact lies in it, and
    replaced when one does not; a factor on the kept pattern solves as one on its own list (to
    round-off) and, rebuilt on a cache seeded with its ``pattern_pairs``, bit for bit."""
    from sim.neighbours import cell_list_pairs
    s, law, pos, H = packing
    monkeypatch.setattr(fa, "BANDED_MAX_KD", -1)
    first = relax(pos, s.W, H, law, tol_abs=1e-10)
    x = first.pos_n2
    cache = fa.PatternCache()
    pairs0 = cell_list_pairs(x, s.W, H, 2 * s.R + 0.3)
    f0 = fa.factorize(x, *pairs0, s.W, H, *law.args(), patterns=cache)
    moved = x + 0.05 * np.random.default_rng(2).uniform(-1, 1, x.shape)  # the same contacts
    pairs1 = cell_list_pairs(moved, s.W, H, 2 * s.R + 1.5)  # another (longer) pair list
    assert len(pairs1[0]) > len(pairs0[0])
    f1 = fa.factorize(moved, *pairs1, s.W, H, *law.args(), shift=1.0, patterns=cache)
    assert f1.pattern_pairs[0] is f0.pattern_pairs[0]  # kept
    b = np.random.default_rng(3).standard_normal(f1.n_dof)
    own = fa.factorize(moved, *pairs1, s.W, H, *law.args(), shift=1.0)
    assert np.max(np.abs(f1.solve(b) - own.solve(b))) <= 1e-10 * np.max(np.abs(own.solve(b)))
    seeded = fa.PatternCache()
    seeded.seed(*f1.pattern_pairs, x.shape[0])
    again = fa.factorize(moved, *pairs1, s.W, H, *law.args(), shift=1.0, patterns=seeded)
    assert np.array_equal(again.solve(b), f1.solve(b))
    far = x.copy()
    far[0] = far[0] + np.array([0.0, 1.5])  # particle 0 pushed into new neighbours
    pairs2 = cell_list_pairs(far, s.W, H, 2 * s.R + 0.3)
    f2 = fa.factorize(far, *pairs2, s.W, H, *law.args(), shift=50.0, patterns=cache)
    assert f2.pattern_pairs[0] is not f0.pattern_pairs[0]  # replaced
