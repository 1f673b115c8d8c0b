"""The quasi-static protocol: verified minima, bit-identical reruns and resumes, stop rules,
and scenes refused before any work."""
import json

import numpy as np
import pytest

from sim.protocol import ConvergenceError, advance, initial_state, run
from sim.scene import Scene, named_scene
from sim.scene_file import load_scene_toml, scene_from_dict
from sim.store.checkpoint import Checkpoint
from sim.store.outputs import write_outputs

SMALL = dict(m=8, strain_step=2e-3, strain_max=0.03, observables=("positions",))


def _arrays(state):
    return (np.array([s.energy for s in state.steps]), state.pos_n2.copy())


@pytest.fixture(scope="module")
def small_run():
    s = named_scene("one-point", **SMALL)
    return s, run(s)


def test_every_recorded_state_is_a_verified_minimum(small_run):
    s, st = small_run
    assert len(st.steps) == 15
    assert all(r.converged and r.is_minimum for r in st.steps)
    assert all(r.fmax <= s.tol_abs for r in st.steps)
    E = np.array([r.energy for r in st.steps])
    assert np.all(np.diff(E) > 0), "no rearrangement expected below 3 % in an 8-wide box"
    P = np.array([r.piston_force for r in st.steps])
    assert np.all(np.diff(P) > 0)


def test_same_scene_same_seed_bit_identical(small_run):
    s, st = small_run
    e1, p1 = _arrays(st)
    e2, p2 = _arrays(run(s))
    assert np.array_equal(e1, e2) and np.array_equal(p1, p2)


def test_seed_changes_the_jitter_not_the_physics(small_run):
    """Another seed starts from other jittered positions but reaches the same minima."""
    from sim.protocol import initial_state
    s, st = small_run
    s7 = s.replace(seed=7)
    assert not np.array_equal(initial_state(s).pos_n2, initial_state(s7).pos_n2)
    e1, p1 = _arrays(st)
    e2, p2 = _arrays(run(s7))
    assert np.allclose(e1, e2, rtol=1e-10, atol=0)
    assert np.max(np.abs(p1 - p2)) < 1e-6


def _interrupted_then_resumed(tmp_path, s, at_step):
    """Run s with a checkpoint, interrupt it after step ``at_step``, resume; the resumed state."""
    def boom(state):
        if state.step == at_step:
            raise KeyboardInterrupt

    ck = Checkpoint(tmp_path, s)
    with pytest.raises(KeyboardInterrupt):
        run(s, checkpoint=ck, progress=boom)
    assert ck.load().step == at_step
    return run(s, checkpoint=ck)


def test_interrupted_run_resumes_bit_identical(tmp_path, small_run):
    s, st = small_run
    resumed = _interrupted_then_resumed(tmp_path, s, 6)
    e1, p1 = _arrays(st)
    e2, p2 = _arrays(resumed)
    assert np.array_equal(e1, e2) and np.array_equal(p1, p2)
    assert [f.step for f in resumed.frames] == [f.step for f in st.frames]
    summ = write_outputs(tmp_path, s, resumed)
    data = json.loads((tmp_path / "summary.json").read_text())
    assert data["n_steps"] == 15 and data["scene_key"] == s.key() == summ["scene_key"]
    lines = (tmp_path / "steps.csv").read_text().splitlines()
    assert len(lines) == 16 and lines[0].startswith("step,strain,H,energy")
    xyz = (tmp_path / "trajectory.xyz").read_text().splitlines()
    assert int(xyz[0]) == s.n_particles and "Lattice=" in xyz[1]


def test_unverified_run_resumes_bit_identical(tmp_path):
    """Without verification the next step's chord operator is Newton's last factor, made at an
    iterate, not at the minimum: the checkpoint keeps where (positions and height), so a resumed
    run rebuilds the same factor and stays bit-identical."""
    s = named_scene("one-point", **(SMALL | dict(verify=False)))
    st = run(s)
    assert all(r.converged and r.is_minimum is None for r in st.steps)
    assert st.chord_at is not None  # a factor made during the relaxations is carried on
    resumed = _interrupted_then_resumed(tmp_path, s, 7)
    e1, p1 = _arrays(st)
    e2, p2 = _arrays(resumed)
    assert np.array_equal(e1, e2) and np.array_equal(p1, p2)


@pytest.mark.parametrize("verify", [True, False])
def test_resume_is_bit_identical_on_the_sparse_path(tmp_path, monkeypatch, verify):
    """On the supernodal sparse path (large boxes) the ordering of a factorization follows the
    pattern of its pair list: the checkpoint keeps the pair list of the chord operator, so a
    resumed run rebuilds the very same factor."""
    import sim.linalg.factor as nw
    monkeypatch.setattr(nw, "BANDED_MAX_KD", -1)
    s = named_scene("one-point", **(SMALL | dict(verify=verify)))
    st = run(s)
    resumed = _interrupted_then_resumed(tmp_path, s, 5)
    e1, p1 = _arrays(st)
    e2, p2 = _arrays(resumed)
    assert np.array_equal(e1, e2) and np.array_equal(p1, p2)


def test_resume_after_a_minimum_with_zero_modes_is_bit_identical(tmp_path):
    """At a minimum with a zero mode (a floppy particle) the Cholesky of H fails and the next
    step's chord operator is H + shift I with the small shift that made it positive definite: the
    checkpoint keeps that shift, so a resumed run rebuilds the same factor."""
    s = Scene(m=5, n=4, vacancies=((0, 0), (0, 1)), strain_step=0.0078125 / 2,
              strain_max=0.0078125 * 2.5, tol_abs=1e-9, observables=("positions",))
    st = run(s)
    shifted = [k for k, r in enumerate(st.steps, 1) if r.n_zero_modes >= 1]
    assert shifted, "the scene was chosen for its floppy, marginal minima"
    resumed = _interrupted_then_resumed(tmp_path, s, shifted[0])
    e1, p1 = _arrays(st)
    e2, p2 = _arrays(resumed)
    assert np.array_equal(e1, e2) and np.array_equal(p1, p2)


def test_advance_appends_the_records_it_does_not_copy_them():
    """A sweep's cost is linear in its pushes: each push appends its Step (and Frame) to the one
    pair of record lists the sweep carries; copying them at every push made 1e6 pushes cost
    ~25 min of copies. The lists and every earlier record are the same objects after each push."""
    sc = named_scene("one-point", m=4, n=3, strain_step=1e-3, strain_max=0.01,
                     observables=("positions",))
    state = initial_state(sc)
    steps, frames = state.steps, state.frames
    seen = []
    for k in range(1, 5):
        state = advance(sc, state)
        assert state.step == k and state.steps is steps and state.frames is frames
        assert len(steps) == len(frames) == k
        assert all(a is b for a, b in zip(steps, seen)), "an earlier record was copied"
        seen = list(steps)
    assert [s.step for s in steps] == [1, 2, 3, 4] and [f.step for f in frames] == [1, 2, 3, 4]


def test_only_requested_observables_are_recorded(small_run):
    s, st = small_run
    assert all(f.e_n is None and f.virial_n22 is None for f in st.frames)
    assert all(r.lowest_eigenvalue is None for r in st.steps)
    s2 = named_scene("one-point", m=8, strain_step=5e-3, strain_max=0.01,
                     observables=("eigenvalues", "virial"))
    st2 = run(s2)
    assert all(r.lowest_eigenvalue is not None and r.lowest_eigenvalue > 0 for r in st2.steps)
    assert all(f.pos_n2 is None and f.virial_n22.shape == (s2.n_particles, 2, 2)
               for f in st2.frames)


def test_stop_after_energy_drop():
    """m = 8 one-point vacancy: the vacancy vanishes (energy drops) below 10 %; the run stops
    stop_after steps later instead of going on to strain_max."""
    s = named_scene("one-point", m=8, strain_step=2e-3, strain_max=0.2, stop="after_drop",
                    stop_after=3)
    st = run(s)
    E = np.array([r.energy for r in st.steps])
    drops = np.where(np.diff(E) < 0)[0]
    assert len(drops) >= 1
    assert st.stop_reason.startswith("3 steps after")
    assert st.steps[-1].strain < 0.2
    assert all(r.is_minimum for r in st.steps)


def test_unconverged_is_an_error_unless_allowed():
    s = named_scene("one-point", m=4, strain_step=1e-2, strain_max=0.02, minimizer="sd",
                    tol_abs=1e-14, max_iter=5)
    with pytest.raises(ConvergenceError, match="allow_unconverged"):
        run(s)
    st = run(s.replace(allow_unconverged=True))
    assert not st.steps[0].converged and st.steps[0].reason == "max_iter"


@pytest.mark.parametrize("kw, field", [
    (dict(m=1), "m"), (dict(n=0), "n"), (dict(alpha=2.0), "alpha"),
    (dict(vacancies=[(30, 0)]), "vacancies"), (dict(vacancies=[(0, 0), (0, 0)]), "twice"),
    (dict(strain_step=-1e-3), "strain_step"), (dict(strain_step=float("nan")), "strain_step"),
    (dict(minimizer="lbfgs"), "minimizer"), (dict(observables=("colour",)), "observables"),
    (dict(nu=1.0), "nu"), (dict(E=0.0), "E"), (dict(tol_abs=None, tol_rel=None), "tol"),
])
def test_bad_scenes_refused(kw, field):
    with pytest.raises(ValueError, match=field):
        Scene(**kw)


def test_toml_scene(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('base = "two-point"\nm = 10\nn = 9\nstrain_max = 0.05\nvacancies = [[4, 4], [4, 5]]\n')
    s = load_scene_toml(p)
    assert (s.m, s.n, s.vacancies, s.strain_max) == (10, 9, ((4, 4), (4, 5)), 0.05)
    p.write_text('m = 10\ncolour = "red"\n')
    with pytest.raises(ValueError, match="unknown scene key"):
        load_scene_toml(p)


def test_named_cases_follow_scene_md():
    assert named_scene("one-point").vacancies == ((9, 9),)
    assert named_scene("two-point").vacancies == ((9, 9), (9, 10))
    assert named_scene("three-point").vacancies == ((9, 9), (9, 10), (10, 10))
    assert named_scene("two-vacancies").vacancies == ((9, 9), (9, 13))
    assert named_scene("stiff-one-point").alpha == 3.5
    s = named_scene("one-point", m=11)
    assert (s.m, s.n) == (11, 10)
    assert scene_from_dict(s.to_dict()) == s and scene_from_dict(s.to_dict()).key() == s.key()


def test_minimum_check_is_a_record_with_the_true_lowest_eigenvalue():
    """relax_verified returns a frozen MinimumCheck: a verified minimum with a positive-definite
    factor of its Hessian (the next chord operator), and the lowest eigenvalue of that Hessian,
    as the dense eigensolver gives it."""
    import dataclasses

    from sim.contact import Law
    from sim.evaluation import hessian_csr
    from sim.protocol import MinimumCheck, initial_state, relax_verified
    s = named_scene("one-point", m=6, observables=("eigenvalues",))
    law = Law.from_scene(s)
    H = s.height(0.02)
    pos = initial_state(s).pos_n2
    pos[:, 1] *= H / s.H0
    rel, check = relax_verified(s, pos, H, law, 1)
    assert isinstance(check, MinimumCheck) and rel.converged
    assert check.is_minimum and check.factor.positive_definite and check.shift == 0.0
    assert check.saddle_escapes == 0 and check.n_iter == rel.n_iter
    dense = hessian_csr(rel.pos_n2, *check.pairs, s.W, H, *law.args()).toarray()
    lam = np.linalg.eigvalsh(dense)[0]
    assert abs(check.lowest_eigenvalue - lam) <= 1e-8 * abs(lam)
    assert check.mode_v.shape == (2 * s.n_particles,)
    assert set(check.to_json()) >= {"is_minimum", "lowest_eigenvalue", "n_zero_modes",
                                    "saddle_escapes"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        check.is_minimum = False


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_blas_threads_refuses_a_bad_count(bad):
    from sim.protocol import blas_threads
    with pytest.raises(ValueError, match="blas_threads"):
        blas_threads(bad)


def test_blas_threads_limits_every_loaded_blas_and_restores_it():
    from threadpoolctl import threadpool_info

    from sim.protocol import blas_threads

    def counts():
        return [d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"]
    with blas_threads(1):  # the first call loads the libraries a sweep uses, then controls them
        pass
    before = counts()
    for _ in range(2):  # from the controller the first call made
        with blas_threads(1):
            assert counts() and all(n == 1 for n in counts())
        assert counts() == before
