"""The packing as a continuation system (sim.equilibria) on the one-point vacancy at m = 8:
the exact strain derivative and the stable branch against the protocol (the symmetries:
tests/test_symmetry.py)."""
import numpy as np
import pytest

from sim.continuation import continue_branch, point_at
from sim.continuation import bordered_test
from sim.equilibria import Packing
from sim.protocol import run
from sim.scene import named_scene


@pytest.fixture(scope="module")
def sweep():
    scene = named_scene("one-point", m=8, observables=("positions",), stop="strain_max",
                        strain_max=0.14)
    state = run(scene)
    frames = {f.step: f.pos_n2 for f in state.frames}
    return scene, state, frames, Packing.from_scene(scene, force_tol=1e-11)


@pytest.fixture(scope="module")
def stable(sweep):
    """The asymmetric stable branch from the protocol's first minimum after the pitchfork (the
    step whose check left a saddle) to its fold."""
    scene, state, frames, pk = sweep
    k = next(s for s in state.steps if s.saddle_escapes > 0)
    x0 = frames[k.step].ravel()
    br = continue_branch(pk.system(x0), x0, k.strain, ds=0.004, p_max=0.14, tol=1e-11,
                         steps_after_fold=3)
    return k, br


def test_strain_derivative_equals_central_differences(sweep):
    scene, state, frames, pk = sweep
    s = state.steps[60]
    x = frames[s.step].ravel()
    h = 1e-6
    fd = (pk.gradient(x, s.strain + h) - pk.gradient(x, s.strain - h)) / (2 * h)
    exact = pk.dgrad_deps(x, s.strain)
    assert np.count_nonzero(exact) >= 8                   # the top row touches the piston
    assert np.max(np.abs(fd - exact)) < 1e-6 * np.max(np.abs(exact))


def test_jacobian_is_the_derivative_of_the_residual(sweep):
    scene, state, frames, pk = sweep
    s = state.steps[60]
    x = frames[s.step].ravel()
    v = np.random.default_rng(3).standard_normal(x.size)
    h = 1e-6
    fd = (pk.gradient(x + h * v, s.strain) - pk.gradient(x - h * v, s.strain)) / (2 * h)
    jv = pk.jacobian(x, s.strain) @ v
    assert np.max(np.abs(fd - jv)) < 1e-6 * np.max(np.abs(jv))


def test_energy_along_the_branch_integrates_the_piston_force(sweep, stable):
    # dU/deps = H0 P on a branch of equilibria (the piston term is the only explicit dependence)
    scene, _, _, pk = sweep
    _, br = stable
    pts = [p for p in br.points if p.t_p > 0]
    e = np.array([pk.energy_piston(p.x, p.p)[0] for p in pts])
    f = np.array([pk.energy_piston(p.x, p.p)[1] for p in pts])
    eps = np.array([p.p for p in pts])
    de = np.diff(e)
    trapezoid = scene.H0 * 0.5 * (f[1:] + f[:-1]) * np.diff(eps)
    assert np.max(np.abs(de - trapezoid)) < 2e-3 * np.max(np.abs(de))


def test_stable_branch_energies_equal_the_protocol_minima(sweep, stable):
    scene, state, frames, pk = sweep
    k, br = stable
    sysm = pk.system(br.points[0].x)
    checked = 0
    for s in state.steps:
        if k.strain < s.strain <= max(p.p for p in br.points) - 1e-4 and s.step % 5 == 0:
            x = point_at(sysm, br, s.strain, tol=1e-11)
            assert abs(pk.energy_piston(x, s.strain)[0] - s.energy) < 1e-10
            checked += 1
    assert checked >= 5


def test_index_is_zero_on_the_stable_branch_and_the_fold_is_a_softest_mode(sweep, stable):
    scene, _, _, pk = sweep
    _, br = stable
    (fold,) = br.folds
    assert all(p.n_negative == 0 for p in br.points if p.p < fold.p and p.t_p > 0)
    assert all(p.n_negative == 1 for p in br.points if p.t_p < 0)
    assert fold.converged and fold.residual < 1e-10 and fold.error < 1e-9
    hess = pk.jacobian(fold.x, fold.p).toarray()
    lam, vec = np.linalg.eigh(hess)
    assert abs(lam[0]) < 1e-9 * lam[-1] and lam[1] > 1e-6 * lam[-1]
    assert abs(vec[:, 0] @ fold.null_vector) > 1 - 1e-8
    assert abs(fold.transversality) > 1e-3                  # v . dG/deps != 0: a fold


def test_test_function_changes_sign_across_the_fold(sweep, stable):
    _, _, _, pk = sweep
    _, br = stable
    v = br.folds[0].null_vector
    for p in br.points[-6:]:
        psi, _ = bordered_test(pk.jacobian(p.x, p.p), v)
        assert (psi > 0) == (p.t_p > 0)


def test_corrector_converges_quadratically_on_the_packing(stable):
    _, br = stable
    checked = 0
    for p in br.points[1:]:
        h = p.history
        for a, b in zip(h[1:-1], h[2:]):
            if 1e-9 < a < 1e-4:
                # b <= C a^2 with one C (largest next to the pitchfork, where J is nearly
                # singular): a linear rate b = r a would need C = r / a ~ 1e5 at a = 1e-6
                assert b < 1e4 * a * a
                checked += 1
    assert checked >= 3
