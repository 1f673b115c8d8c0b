"""The push's start (sim.protocol.predict): the branch tangent is exact to first order in the
strain step (its error falls fourfold when the step halves, the affine start's twofold), and both
starts reach the same minima on small scenes."""
import numpy as np
import pytest

from sim.contact import Law
from sim.linalg.factor import factorize
from sim.minimizers.minimize import relax
from sim.neighbours import cell_list_pairs
from sim.protocol import predict, run
from sim.scene import named_scene


def _minimum(scene, strain, pos=None):
    law = Law.from_scene(scene)
    H = scene.height(strain)
    if pos is None:
        rng = np.random.default_rng(2)
        from sim.lattice import lattice_positions
        pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies)
        pos = pos + 1e-3 * rng.uniform(-1, 1, pos.shape)
        pos[:, 1] *= H / scene.H0
    r = relax(pos, scene.W, H, law, tol_abs=1e-13)
    assert r.converged
    return r.pos_n2, H, law


def test_tangent_start_is_second_order():
    sc = named_scene("one-point", m=8, predictor="tangent")
    pos, H_old, law = _minimum(sc, 0.02)
    i_p, j_p = cell_list_pairs(pos, sc.W, H_old, 2.0 * sc.R + sc.skin)
    fac = factorize(pos, i_p, j_p, sc.W, H_old, *law.args())
    assert fac.positive_definite
    err = {}
    for deps in (4e-5, 2e-5):
        H = sc.height(0.02 + deps)
        exact, _, _ = _minimum(sc, 0.02 + deps, predict(sc, pos, H_old, H, law, fac))
        tangent = predict(sc, pos, H_old, H, law, fac)
        affine = predict(sc.replace(predictor="affine"), pos, H_old, H, law, fac)
        err[deps] = (np.max(np.abs(tangent - exact)), np.max(np.abs(affine - exact)))
    (t1, a1), (t2, a2) = err[4e-5], err[2e-5]
    assert 3.0 < t1 / t2 < 5.0  # O(deps^2)
    assert 1.7 < a1 / a2 < 2.3  # O(deps)
    assert t1 < 1e-2 * a1


def test_no_factor_means_the_affine_start():
    sc = named_scene("one-point", m=6, predictor="tangent")
    pos, H_old, law = _minimum(sc, 0.01)
    H = sc.height(0.011)
    np.testing.assert_array_equal(predict(sc, pos, H_old, H, law, None),
                                  predict(sc.replace(predictor="affine"), pos, H_old, H, law))


def test_predictor_is_checked_and_the_default_keeps_the_key():
    with pytest.raises(ValueError, match="predictor must be one of"):
        named_scene("one-point", predictor="quadratic")
    sc = named_scene("one-point", m=6)
    assert "predictor" not in sc.to_dict()
    assert sc.replace(predictor="tangent").key() != sc.key()


@pytest.mark.parametrize("name", ["one-point", "two-point", "perfect"])
def test_both_starts_reach_the_same_minima(name):
    sc = named_scene(name, m=8, strain_max=0.05, stop="strain_max")
    a = run(sc)
    t = run(sc.replace(predictor="tangent"))
    ea = np.array([s.energy for s in a.steps])
    et = np.array([s.energy for s in t.steps])
    assert all(s.is_minimum for s in t.steps)
    np.testing.assert_allclose(et, ea, rtol=1e-10, atol=0.0)
    assert sum(s.n_iter for s in t.steps) <= sum(s.n_iter for s in a.steps)
