"""Numerical stress tests of the relaxer and the protocol.

The rule checked throughout: a run either ends in verified minima (every recorded Step has
converged = True and is_minimum = True, finite energy) or stops with a clear error (ValueError or
ConvergenceError naming the cause) -- never NaN and never a silently unconverged state. Physics
invariances: energies scale with E at a fixed vanish strain; lengths scale with R; particle order
does not matter; a scene reruns bit-identically. Expensive cases are marked slow (``make bench``).
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from sim.evaluation import evaluate
from sim.lattice import all_sites
from sim.contact import Law
from sim.minimizers.minimize import relax, verify_minimum
from sim.neighbours import cell_list_pairs
from sim.protocol import ConvergenceError, initial_state, run
from sim.scene import Scene, named_scene
from tests import tolerances as tol
from validation.bench.suite.sweep import eps_vanish


def _assert_verified(state, scene=None):
    """Every recorded step converged to a certified minimum with finite numbers."""
    assert state.steps, "no step recorded"
    for s in state.steps:
        assert math.isfinite(s.energy) and math.isfinite(s.fmax) and math.isfinite(s.piston_force)
        assert s.converged, (s.step, s.strain, s.reason, s.fmax)
        assert s.is_minimum is True, (s.step, s.strain, s.lowest_eigenvalue, s.saddle_escapes)
        if scene is not None and scene.tol_rel is None:
            assert s.fmax <= scene.force_tol_abs
    assert np.all(np.isfinite(state.pos_n2))


def _compressed(scene, strain):
    """The scene's jittered lattice with y scaled to the height at ``strain``: (pos_n2, H)."""
    pos = initial_state(scene).pos_n2
    H = scene.height(strain)
    pos[:, 1] *= H / scene.H0
    return pos, H


# -- strain steps and large strains ------------------------------------------------------------
@pytest.mark.parametrize("step", [1e-5, 1e-4, 1e-3, 1e-2, 5e-2])
@pytest.mark.parametrize("minimizer", ["newton", "fire"])
def test_one_push_from_1e5_to_5_percent(step, minimizer):
    """One push of 1e-5 .. 5 % from the jittered lattice (m = 6) ends in a verified minimum; the
    energy at the end is positive and grows with the push (no vacancy vanishes below 5 %)."""
    s = named_scene("one-point", m=6, strain_step=step, strain_max=step, stop="strain_max",
                    minimizer=minimizer, tol_abs=tol.STAB_TOL_ABS)
    state = run(s)
    _assert_verified(state, s)
    assert len(state.steps) == 1 and state.steps[0].energy > 0.0


def test_one_push_energy_matches_many_small_pushes():
    """5 % in one push and in 50 pushes of 0.1 % reach the same minimum (m = 6, no rearrangement
    below 5 %): the minimum does not depend on the size of the push."""
    one = run(named_scene("one-point", m=6, strain_step=5e-2, strain_max=5e-2, stop="strain_max",
                          tol_abs=tol.STAB_TOL_ABS))
    many = run(named_scene("one-point", m=6, strain_step=1e-3, strain_max=5e-2, stop="strain_max",
                           tol_abs=tol.STAB_TOL_ABS))
    _assert_verified(one)
    _assert_verified(many)
    assert abs(one.steps[-1].energy - many.steps[-1].energy) <= (
        tol.MIN_SAME_ENERGY_RTOL * many.steps[-1].energy)
    assert np.max(np.abs(one.pos_n2 - many.pos_n2)) <= tol.MIN_SAME_POS_ATOL


def test_strain_to_30_percent_small():
    """m = 6 up to 30 % in steps of 1 %: every state a verified minimum, energy finite."""
    s = named_scene("one-point", m=6, strain_step=1e-2, strain_max=0.30, stop="strain_max")
    state = run(s)
    _assert_verified(state, s)
    assert len(state.steps) == 30


@pytest.mark.slow
def test_strain_to_30_percent_main_scene_newton():
    """The main scene (m = 20, n = 19) up to 30 % in 0.1 % steps with Newton: verified minima
    throughout, and the vacancy vanishes on the way."""
    s = named_scene("one-point", strain_max=0.30, stop="strain_max")
    state = run(s)
    _assert_verified(state, s)
    assert len(state.steps) == 300
    assert eps_vanish(state.steps) is not None


@pytest.mark.slow
def test_strain_to_30_percent_main_scene_fire():
    """The same with FIRE: verified minima, or a ConvergenceError naming the reason (FIRE near a
    soft mode may need more than max_iter = 2e5 iterations); every state recorded before the error
    is a verified minimum."""
    s = named_scene("one-point", strain_max=0.30, stop="strain_max", minimizer="fire")
    seen = []
    try:
        state = run(s, progress=seen.append)
    except ConvergenceError as exc:
        assert "max_iter" in str(exc) or "stalled" in str(exc)
        assert seen, "failed at the first step"
        _assert_verified(seen[-1], s)
        return
    _assert_verified(state, s)


# -- the contact law: exponent, modulus, radius -------------------------------------------------
@pytest.mark.parametrize("alpha, tol_abs", [(2.05, 1e-9), (3.5, tol.STAB_TOL_ABS),
                                            (6.0, tol.STAB_TOL_ABS)])
def test_exponents_reach_verified_minima(alpha, tol_abs):
    """alpha = 2.05 (Hessian barely continuous at contact), 3.5 and 6 (forces ~ overlap^5, so tiny
    at small strain): every state of an m = 6 sweep to 15 % is a verified minimum. For alpha = 6
    the tolerance must be below those forces (STAB_TOL_ABS; see the xfail test below)."""
    s = named_scene("one-point", m=6, alpha=alpha, strain_step=2e-3, strain_max=0.15,
                    stop="strain_max", tol_abs=tol_abs)
    _assert_verified(run(s), s)


def test_nearly_discontinuous_hessian_tight_tolerance():
    """alpha = 2.05 with tol_abs = 1e-14: Newton's quadratic model is poor for contacts at tiny
    overlap (phi'' ~ overlap^0.05 jumps from 0), so it may stall above the tolerance. Then the sweep
    must stop with a ConvergenceError saying "stalled" -- and every state before it is verified."""
    s = named_scene("one-point", m=6, alpha=2.05, strain_step=2e-3, strain_max=0.15,
                    stop="strain_max", tol_abs=tol.STAB_TOL_ABS)
    seen = []
    try:
        state = run(s, progress=seen.append)
    except ConvergenceError as exc:
        assert "stalled" in str(exc) or "max_iter" in str(exc)
        if seen:
            _assert_verified(seen[-1], s)
        return
    _assert_verified(state, s)


def test_saddle_after_escapes_is_an_error_unless_allowed():
    """The rule: a run ends in verified minima or raises. Default tolerance, alpha = 6, m = 6."""
    s = named_scene("one-point", m=6, alpha=6.0, strain_step=2e-3, strain_max=0.01,
                    stop="strain_max")
    try:
        state = run(s)
    except ConvergenceError:
        return
    _assert_verified(state, s)


def test_young_modulus_scales_energy_not_vanish_strain():
    """E in {1e-6, 1, 1e6} (m = 8 one-point vacancy): every energy scales with E, so the vanish
    strain is the same; the absolute tolerance is scaled with E too (forces scale with E)."""
    runs = {}
    for E in (1e-6, 1.0, 1e6):
        s = named_scene("one-point", m=8, E=E, tol_abs=1e-9, strain_step=2e-3,
                        strain_max=0.25, stop="after_drop", stop_after=2)
        runs[E] = run(s)
        _assert_verified(runs[E], s)
    ev = {E: eps_vanish(st.steps) for E, st in runs.items()}
    assert ev[1.0] is not None and ev[1e-6] == ev[1.0] == ev[1e6], ev
    e1 = np.array([x.energy for x in runs[1.0].steps])
    for E in (1e-6, 1e6):
        eE = np.array([x.energy for x in runs[E].steps]) / E
        assert eE.shape == e1.shape
        assert np.max(np.abs(eE - e1) / e1) <= tol.STAB_SCALE_ENERGY_RTOL


def test_radius_scales_lengths():
    """R = 2 against R = 1 (m = 8, Newton): energies scale as R^3 (V ~ E sqrt(R) overlap^(5/2)),
    positions as R. Energies agree to round-off; positions to round-off at every step where both
    runs took the same Newton iterations, and to the convergence bound elsewhere (the minimizer's
    step cap of 0.1 is in absolute length, so its path is not exactly scale invariant)."""
    kw = dict(m=8, strain_step=2e-3, strain_max=0.25, stop="after_drop", stop_after=2,
              observables=("positions",))
    a = run(named_scene("one-point", R=1.0, tol_abs=1e-9, **kw))
    b = run(named_scene("one-point", R=2.0, tol_abs=1e-9, **kw))  # tol_abs is scaled by E R^2
    _assert_verified(a)
    _assert_verified(b)
    assert eps_vanish(a.steps) == eps_vanish(b.steps) is not None
    assert len(a.steps) == len(b.steps)
    for sa, sb, fa, fb in zip(a.steps, b.steps, a.frames, b.frames):
        assert abs(sb.energy / 8.0 - sa.energy) <= tol.STAB_SCALE_ENERGY_RTOL * sa.energy
        dx = np.max(np.abs(fb.pos_n2 / 2.0 - fa.pos_n2))
        if sa.n_iter == sb.n_iter:
            assert dx <= tol.STAB_SCALE_POS_ROUNDOFF, (sa.step, dx)
        assert dx <= tol.MIN_SAME_POS_ATOL, (sa.step, dx)


# -- bad starts ----------------------------------------------------------------------------------
@pytest.mark.parametrize("jitter", [0.05, 0.1, 0.2])
def test_large_jitter(jitter):
    """Jitter up to 0.2 R (neighbours overlap by up to ~0.5 R at the start) still relaxes to the same
    verified minima as the 1e-6 R jitter (m = 6 to 5 %, no rearrangement there)."""
    kw = dict(m=6, strain_step=5e-3, strain_max=0.05, stop="strain_max", tol_abs=tol.STAB_TOL_ABS)
    ref = run(named_scene("one-point", **kw))
    big = run(named_scene("one-point", jitter=jitter, **kw))
    _assert_verified(big)
    e_ref = np.array([x.energy for x in ref.steps])
    e_big = np.array([x.energy for x in big.steps])
    assert np.max(np.abs(e_big - e_ref) / e_ref) <= tol.MIN_SAME_ENERGY_RTOL


@pytest.mark.parametrize("d", [0.0, 1e-300])
@pytest.mark.parametrize("method", ["newton", "fire", "sd"])
def test_coincident_particles_are_a_clear_error(d, method):
    """r = 0 exactly (or r^2 underflowing to 0): the pair direction is undefined and
    sim.forcefield.accumulate raises ValueError("two particles coincide (r = 0) ...")."""
    s = named_scene("one-point", m=6)
    pos, H = _compressed(s, 0.01)
    pos[1] = pos[0] + np.array([d, 0.0])
    with pytest.raises(ValueError, match="coincide"):
        relax(pos, s.W, H, Law.from_scene(s), method=method)


@pytest.mark.parametrize("d", [1e-12, 1e-6, 1e-2])
@pytest.mark.parametrize("method", ["newton", "fire"])
def test_nearly_coincident_particles_separate(d, method):
    """Two particles a distance d apart (r -> 0): the Hertz force stays finite (overlap <= 2R), so
    they are pushed apart; the result is the verified minimum of the same packing whose particle 1
    started on its own site (the start does not matter: same energy, same positions)."""
    s = named_scene("one-point", m=6)
    law = Law.from_scene(s)
    pos, H = _compressed(s, 0.01)
    ref = relax(pos, s.W, H, law, method="newton", tol_abs=tol.STAB_TOL_ABS)
    bad = pos.copy()
    bad[1] = bad[0] + np.array([d, 0.0])
    r = relax(bad, s.W, H, law, method=method, tol_abs=tol.STAB_TOL_ABS)
    assert r.converged and np.all(np.isfinite(r.pos_n2)), (r.reason, r.fmax)
    assert verify_minimum(r.pos_n2, s.W, H, law).positive_definite
    assert abs(r.energy - ref.energy) <= tol.MIN_SAME_ENERGY_RTOL * ref.energy
    assert np.max(np.abs(r.pos_n2 - ref.pos_n2)) <= tol.MIN_SAME_POS_ATOL


@pytest.mark.parametrize("x0", [0.5, 0.0, -0.5, -5.0])
@pytest.mark.parametrize("method", ["newton", "fire"])
def test_particle_pushed_into_wall(x0, method):
    """Particle 0 (the corner one, normally at x = R) put at x0 in {0.5, 0, -0.5, -5} R, i.e. into
    or through the wall x = 0: the signed wall distance keeps a smooth, growing overlap, the
    particle is pushed back, and the packing relaxes to the same verified minimum."""
    s = named_scene("one-point", m=6)
    law = Law.from_scene(s)
    pos, H = _compressed(s, 0.01)
    ref = relax(pos, s.W, H, law, method="newton", tol_abs=tol.STAB_TOL_ABS)
    bad = pos.copy()
    bad[0, 0] = x0
    r = relax(bad, s.W, H, law, method=method, tol_abs=tol.STAB_TOL_ABS)
    assert r.converged, (r.reason, r.fmax)
    assert verify_minimum(r.pos_n2, s.W, H, law).positive_definite
    assert 0.0 < r.pos_n2[0, 0] < s.W
    assert abs(r.energy - ref.energy) <= tol.MIN_SAME_ENERGY_RTOL * ref.energy


# -- tolerances below round-off ------------------------------------------------------------------
@pytest.mark.parametrize("strain", [0.01, 0.05])
@pytest.mark.parametrize("method", ["newton", "fire", "sd"])
def test_tolerance_1e16_terminates_with_a_reason(method, strain):
    """tol_abs = 1e-16 E R, about the round-off of contact forces of ~1e-2: every method
    terminates within max_iter. Either it really reached max |f| <= 1e-16 (converged, reason
    tol_abs) or it says why not ("stalled" or "max_iter") -- it never claims convergence above the
    tolerance and never returns NaN. Newton detects the stall within a few iterations."""
    s = named_scene("one-point", m=6)
    pos, H = _compressed(s, strain)
    max_iter = 20000
    r = relax(pos, s.W, H, Law.from_scene(s), method=method, tol_abs=1e-16, max_iter=max_iter)
    assert math.isfinite(r.fmax) and math.isfinite(r.energy)
    assert r.n_iter <= max_iter
    if r.converged:
        assert r.reason == "tol_abs" and r.fmax <= 1e-16
    else:
        assert r.reason in ("stalled", "max_iter") and r.fmax > 1e-16
    if method == "newton":
        assert not r.converged and r.reason == "stalled" and r.n_iter < 50


def test_tolerance_1e16_in_a_sweep_is_a_clear_error():
    """The same tolerance in a sweep stops with ConvergenceError naming the reason."""
    s = named_scene("one-point", m=6, strain_step=1e-2, strain_max=0.02, stop="strain_max",
                    tol_abs=1e-16)
    with pytest.raises(ConvergenceError, match="stalled"):
        run(s)


# -- random small scenes ---------------------------------------------------------------------------
@st.composite
def small_scenes(draw):
    """m in 3..6 (n = m - 1), 0..2 random vacancies, 1..3 pushes of 1e-4 .. 2e-2, seeded jitter."""
    m = draw(st.integers(3, 6))
    sites = [tuple(int(v) for v in s) for s in all_sites(m, m - 1)]
    vac = draw(st.lists(st.sampled_from(sites), min_size=0, max_size=2, unique=True))
    step = draw(st.floats(1e-4, 2e-2))
    n_steps = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2 ** 32 - 1))
    return Scene(m=m, n=m - 1, vacancies=tuple(vac), strain_step=step,
                 strain_max=n_steps * step, seed=seed, tol_abs=tol.STAB_TOL_ABS,
                 observables=("eigenvalues", "positions"))


def _spectrum_ends(s, pos_n2, H):
    """(lowest, highest) eigenvalue of the Hessian at pos_n2, by dense diagonalization."""
    law = Law.from_scene(s)
    i_p, j_p = cell_list_pairs(pos_n2, s.W, H, 2 * s.R + s.skin)
    w = np.linalg.eigvalsh(evaluate(pos_n2, i_p, j_p, s.W, H, *law.args(),
                                    hessian=True).hessian.toarray())
    return float(w[0]), float(w[-1])


def _event(msg):
    """hypothesis.event inside a hypothesis test, nothing outside one."""
    try:
        event(msg)
    except Exception:  # hypothesis.errors.InvalidArgument outside a test
        pass


def _check_small_scene(s):
    """The checks of test_random_small_scenes (its docstring); returns the number of marginal
    states (see there)."""
    try:
        state = run(s)
    except ConvergenceError as exc:  # the other allowed outcome: a clear error naming the cause
        assert "stalled" in str(exc) or "max_iter" in str(exc), str(exc)
        _event("clear ConvergenceError")
        return 0
    law = Law.from_scene(s)
    n_marginal = 0
    for x, fr in zip(state.steps, state.frames):
        assert math.isfinite(x.energy) and x.converged and x.fmax <= s.tol_abs, x
        lo, hi = _spectrum_ends(s, fr.pos_n2, x.H)
        # the lowest eigenvalue is non-negative up to round-off and the residual-force term
        assert lo >= -tol.STAB_MARGINAL_EIG_RTOL * hi, (x.step, lo, hi)
        assert x.lowest_eigenvalue >= -tol.STAB_MARGINAL_EIG_RTOL * hi, (x.step, x.lowest_eigenvalue)
        if not x.is_minimum:
            n_marginal += 1  # a floppy (marginal) state: flat, not a saddle
    last = state.steps[-1]
    # forces at the result, recomputed from scratch, are below the tolerance
    i_p, j_p = cell_list_pairs(state.pos_n2, s.W, last.H, 2 * s.R + s.skin)
    ev = evaluate(state.pos_n2, i_p, j_p, s.W, last.H, *law.args())
    assert np.max(np.hypot(*np.asarray(ev.f_n2).T)) <= s.tol_abs
    # particle order: relax the last push from the previous state, rows permuted or not
    prev = state.frames[-2].pos_n2 if len(state.frames) >= 2 else initial_state(s).pos_n2
    H_prev = s.height((last.step - 1) * s.strain_step)
    start = prev.copy()
    start[:, 1] *= last.H / H_prev
    perm = np.random.default_rng(s.seed).permutation(len(start))
    a = relax(start, s.W, last.H, law, tol_abs=s.tol_abs)
    b = relax(start[perm], s.W, last.H, law, tol_abs=s.tol_abs)
    for r in (a, b):  # converged, or a stated reason (never NaN)
        assert math.isfinite(r.energy) and (r.converged or r.reason in ("stalled", "max_iter"))
    f_res = max(a.fmax, b.fmax)
    lo, hi = _spectrum_ends(s, a.pos_n2, last.H)
    if not (a.converged and b.converged):
        # a relaxation without the protocol's check may stall, with its reason stated, near a
        # saddle it has not left (seen: the permuted run at max force 3e-10 beside a lowest
        # eigenvalue of -4e-4, a big 1.7 % push of m = 6); there is no minimum to compare
        _event("a relaxation stalled (stated): order-independence not asserted")
    elif lo > tol.STAB_SOFT_MODE_RTOL * hi and len(start) >= 10:
        # (boxes of a few particles, m = 3, have near-free sliding rows: excluded)
        # a well-conditioned minimum is unique near the start: order cannot matter
        assert abs(a.energy - b.energy) <= (tol.MIN_SAME_ENERGY_RTOL * abs(a.energy)
                                            + tol.STAB_ENERGY_ATOL
                                            + len(start) * f_res * tol.MIN_SAME_POS_ATOL)
        back = np.empty_like(b.pos_n2)
        back[perm] = b.pos_n2
        bound = tol.MIN_SAME_POS_ATOL + 10.0 * f_res / max(lo, 1e-300)
        assert np.max(np.abs(back - a.pos_n2)) <= bound, (lo, bound)
    else:  # soft or floppy (unjammed): several nearby minima, the path (and order) picks one
        _event("soft mode: order-independence not asserted")
    # same scene twice: bit-identical
    again = run(s)
    assert [x.energy for x in again.steps] == [x.energy for x in state.steps]
    assert np.array_equal(again.pos_n2, state.pos_n2)
    return n_marginal


#: a big push (1.7 %) of m = 6 after which the permuted relaxation stalls near a saddle
STALLED_PERMUTED = Scene(m=6, n=5, vacancies=((2, 1),), seed=25274,
                         strain_step=0.01723340730375261, strain_max=0.03446681460750522,
                         tol_abs=tol.STAB_TOL_ABS, observables=("eigenvalues", "positions"))


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(small_scenes())
@example(STALLED_PERMUTED)
def test_random_small_scenes(s):
    """Hypothesis: random small scenes either stop with a ConvergenceError naming the reason
    (seen: Newton "stalled" at ~1e-10 while slowly leaving the mirror-symmetric saddle of a
    perfect m = 6 lattice) or end in converged states whose recomputed forces are below
    tolerance and whose lowest Hessian eigenvalue is non-negative up to round-off (relative
    STAB_MARGINAL_EIG_RTOL of the largest). Most are certified minima; the ones that are not are
    floppy packings (vacancies let them unjam: energies ~1e-24, eigenvalues ~ -1e-16 from the
    residual forces), which the protocol records with is_minimum=False after 8 escape attempts.
    Relaxing with permuted particle order gives the same energy and positions (to the bound the
    residual force and lowest eigenvalue allow) when both relaxations converge; a rerun is
    bit-identical. Derandomized: the same examples on every machine."""
    _check_small_scene(s)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_scenes())
def test_random_small_scenes_many(s):
    """As test_random_small_scenes, with many more examples."""
    _check_small_scene(s)


def test_floppy_packing_is_marginal_not_a_saddle():
    """The case hypothesis found: m = 5 with both left floor sites vacant unjams under 1.6 %
    strain (energy ~1e-24). The recorded state is converged; its Hessian is positive semidefinite
    up to the residual-force term (lowest ~ -1e-15 against highest ~5e-5): a flat minimum that the
    Cholesky certificate cannot tell from a saddle. The protocol finds the lowest eigenvalue and,
    at zero within ZERO_MODE_RTOL of the largest stiffness, records a minimum with a zero mode
    (no escape attempted) instead of escaping in vain."""
    s = Scene(m=5, n=4, vacancies=((0, 0), (0, 1)), strain_step=0.0078125, strain_max=0.015625,
              tol_abs=tol.STAB_TOL_ABS, observables=("eigenvalues", "positions"))
    _check_small_scene(s)
    state = run(s)
    for rec in state.steps:
        assert rec.is_minimum is True and rec.saddle_escapes == 0, rec
        assert rec.energy < 1e-20
    # at least one of the two states is exactly marginal (which one depends on round-off in the
    # relaxation path): recorded as a minimum with a zero mode
    assert any(rec.n_zero_modes >= 1 for rec in state.steps)


@pytest.mark.slow
def test_young_modulus_main_scene():
    """E in {1e-6, 1e6} on the main scene (m = 20, tol_abs scaled with E): the same vanish strain
    as E = 1 and energies proportional to E."""
    base = dict(strain_max=0.10, stop="strain_max")
    ref = run(named_scene("one-point", **base))
    e1 = np.array([x.energy for x in ref.steps])
    for E in (1e-6, 1e6):
        st_E = run(named_scene("one-point", E=E, tol_abs=1e-9, **base))
        _assert_verified(st_E)
        assert eps_vanish(st_E.steps) == eps_vanish(ref.steps) is not None
        eE = np.array([x.energy for x in st_E.steps]) / E
        assert np.max(np.abs(eE - e1) / e1) <= tol.STAB_SCALE_ENERGY_RTOL


@pytest.mark.slow
@pytest.mark.parametrize("jitter", [0.1, 0.2])
def test_large_jitter_main_scene(jitter):
    """The main scene started with 0.1 R and 0.2 R jitter: verified minima throughout to 10 %."""
    s = named_scene("one-point", jitter=jitter, strain_max=0.10, stop="strain_max")
    _assert_verified(run(s), s)
