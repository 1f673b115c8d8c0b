"""The readings of the paper's relaxation as Scene fields (push = affine | piston, sd_order =
index | reversed | random | collective) and the steepest descent's kept pair terms: the physics
each must show."""
import numpy as np
import pytest

from report.cli import main
from sim.minimizers import descent, kept_pairs
from sim.contact import Law
from sim.forcefield import energy_forces, fmax
from sim.minimizers.minimize import relax
from sim.neighbours import cell_list_pairs
from sim.protocol import initial_state, predict, run
from sim.scene import PUSHES, SD_ORDERS, named_scene
from sim.scene_file import load_scene_toml
from validation.analysis.topology import mirror_permutation
from validation.paper.accepted import antisymmetry

from tests.tolerances import FF_SUM_ORDER_RTOL


def _sd(m=8, **kw):
    base = dict(minimizer="sd", tol_abs=None, tol_rel=1e-3, strain_step=0.01, strain_max=0.03,
                stop="strain_max", verify=False, allow_unconverged=True, max_iter=100000,
                observables=("positions",))
    return named_scene("one-point", m=m, **(base | kw))


# -- the fields ----------------------------------------------------------------------------------
def test_defaults_keep_every_scene_key():
    """The defaults are left out of to_dict, so a scene key from before the fields is unchanged:
    the committed size scan's one-point m = 20 point (scans/results/sizes.csv)."""
    sc = named_scene("one-point", m=20, seed=0, stop_after=3)
    assert "push" not in sc.to_dict() and "sd_order" not in sc.to_dict()
    assert sc.key() == "890d383d55a04efcdb62"
    assert sc.replace(push="piston").key() != sc.key()
    assert sc.replace(minimizer="sd", sd_order="random").key() != sc.replace(minimizer="sd").key()


@pytest.mark.parametrize("field, bad, words", [
    ("push", "down", ["push must be one of", str(PUSHES)]),
    ("sd_order", "sideways", ["sd_order must be one of", str(SD_ORDERS)]),
])
def test_bad_values_name_the_field_and_its_values(field, bad, words):
    with pytest.raises(ValueError) as exc:
        named_scene("one-point", minimizer="sd", **{field: bad})
    for w in words:
        assert w in str(exc.value)


def test_sd_order_needs_sd_and_piston_takes_no_predictor():
    with pytest.raises(ValueError, match="sd_order: set only with minimizer"):
        named_scene("one-point", sd_order="random")
    with pytest.raises(ValueError, match="push: .*predictor"):
        named_scene("one-point", push="piston", predictor="tangent")


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize("text, words", [
    ('push = "down"\n', ["push must be one of", "'affine', 'piston'"]),
    ('minimizer = "sd"\nsd_order = "spiral"\n', ["sd_order must be one of", "'collective'"]),
])
def test_cli_refuses_bad_readings_with_exit_2(capsys, tmp_path, command, text, words):
    p = tmp_path / "scene.toml"
    p.write_text("m = 4\nn = 3\nstrain_step = 2e-3\nstrain_max = 4e-3\n" + text)
    rc = main([command, str(p)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    for w in words:
        assert w in err[0]


def test_readings_load_from_toml(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('base = "one-point"\nminimizer = "sd"\npush = "piston"\nsd_order = "reversed"\n')
    sc = load_scene_toml(p)
    assert (sc.push, sc.sd_order) == ("piston", "reversed")


# -- the piston push -----------------------------------------------------------------------------
def test_piston_push_moves_only_the_piston():
    """After a push, before relaxing, the particles are where the last relaxation left them (only
    H changed), so the largest force sits on the top row, pressed into the piston; the affine push
    moves every y."""
    sc = named_scene("one-point", m=8, push="piston")
    law = Law.from_scene(sc)
    pos = initial_state(sc).pos_n2
    H_old, H = sc.H0, sc.height(0.01)
    start = predict(sc, pos, H_old, H, law)
    assert np.array_equal(start, pos) and start is not pos
    affine = predict(sc.replace(push="affine"), pos, H_old, H, law)
    assert np.allclose(affine[:, 1], pos[:, 1] * (H / H_old), rtol=0, atol=1e-13)
    f = np.zeros_like(start)
    i_p, j_p = cell_list_pairs(start, sc.W, H, 2.3)
    energy_forces(start, i_p, j_p, sc.W, H, *law.args(), f)
    top = np.argmax(np.hypot(*f.T))
    assert start[top, 1] > H - sc.R  # pressed into the piston: the top row
    fa = np.zeros_like(start)
    energy_forces(affine, i_p, j_p, sc.W, H, *law.args(), fa)
    assert fmax(f) > 10 * fmax(fa)


def test_piston_and_affine_pushes_reach_the_same_minimum():
    """At small strains the branch of minima is unique: relaxed (Newton, tol_abs 1e-12) after each
    kind of push, the states agree to the relaxation tolerance over the lowest curvature
    (different paths, same minimum)."""
    kw = dict(strain_step=0.005, strain_max=0.015, stop="strain_max", tol_abs=1e-12,
              observables=("positions",))
    a = run(named_scene("one-point", m=8, **kw))
    p = run(named_scene("one-point", m=8, push="piston", **kw))
    for fa, fp, sa, sp in zip(a.frames, p.frames, a.steps, p.steps):
        assert sa.is_minimum and sp.is_minimum
        assert np.max(np.abs(fa.pos_n2 - fp.pos_n2)) < 1e-8
        assert abs(sa.energy - sp.energy) <= 1e-12 * sa.energy


# -- the sweep's order ---------------------------------------------------------------------------
def _asymmetry(scene, state):
    sigma = mirror_permutation(scene)
    return [antisymmetry(f.pos_n2, scene.W, sigma)[1] for f in state.frames]


def test_collective_keeps_the_mirror_symmetry_and_index_order_breaks_it():
    """From the exactly symmetric start (jitter 0) the collective moves keep x -> W - x to
    round-off over three pushes; the index-order sweep (rows from the floor up, left to right)
    is itself asymmetric and leaves an asymmetry of the order of what the stop leaves unrelaxed."""
    col = _sd(jitter=0.0, sd_order="collective")
    idx = _sd(jitter=0.0, sd_order="index")
    a_col = _asymmetry(col, run(col))
    a_idx = _asymmetry(idx, run(idx))
    assert max(a_col) < 1e-12
    assert min(a_idx) > 1e-8


def test_random_order_is_bit_reproducible_and_seeded():
    sc = _sd(sd_order="random", strain_max=0.02)
    a, b = run(sc), run(sc)
    assert all(np.array_equal(x.pos_n2, y.pos_n2) for x, y in zip(a.frames, b.frames))
    assert [s.n_iter for s in a.steps] == [s.n_iter for s in b.steps]
    c = run(sc.replace(seed=1, jitter=sc.jitter))
    d = run(sc.replace(seed=1, sd_order="index"))
    assert not np.array_equal(c.pos_n2, d.pos_n2)  # the same jitter, another order


def test_sweep_orders_relax_to_the_same_minimum():
    """Every order is a descent to the same minimum: at tau = 1e-6 (a residual of 1e-9 E R) the
    states agree with Newton's minimum to the residual over the lowest curvature (3e-7 R seen)."""
    sc = named_scene("one-point", m=6)
    law = Law.from_scene(sc)
    H = sc.height(0.01)
    start = initial_state(sc).pos_n2.copy()
    start[:, 1] *= H / sc.H0
    ref = relax(start, sc.W, H, law, tol_abs=1e-13).pos_n2
    for order in SD_ORDERS:
        r = relax(start, sc.W, H, law, method="sd", tol_abs=None, tol_rel=1e-6, sd_order=order,
                  sd_seed=3, max_iter=200000)
        assert r.converged, (order, r.reason)
        assert np.max(np.abs(r.pos_n2 - ref)) < 1e-6, order


# -- the kept pair terms of the steepest descent -------------------------------------------------
def _state(m=8, eps=0.03):
    sc = named_scene("one-point", m=m)
    law = Law.from_scene(sc)
    pos = initial_state(sc).pos_n2.copy()
    H = sc.height(eps)
    pos[:, 1] *= H / sc.H0
    return sc, law, pos, H


def test_kept_terms_sum_to_the_force_field():
    sc, law, pos, H = _state()
    i_p, j_p = cell_list_pairs(pos, sc.W, H, 2.3)
    adj = kept_pairs.adjacency(i_p, j_p, len(pos))
    kept = kept_pairs.contacts(len(i_p))
    f, g = np.zeros_like(pos), np.zeros_like(pos)
    e = kept_pairs.evaluate_kept(pos, adj, sc.W, H, *law.args(), f, kept)
    e_ref = energy_forces(pos, i_p, j_p, sc.W, H, *law.args(), g)
    assert e == pytest.approx(e_ref, rel=FF_SUM_ORDER_RTOL)
    assert np.max(np.abs(f - g)) <= FF_SUM_ORDER_RTOL * np.max(np.abs(g))


@pytest.mark.parametrize("order", ["index", "random"])
def test_kept_terms_follow_the_sweep(order):
    """After an individual sweep the kept terms are those of the new positions, bit for bit (each
    pair's terms are recomputed when one of its particles moves), and the forces the sweep leaves
    are the force field's at the new positions."""
    sc, law, pos, H = _state()
    i_p, j_p = cell_list_pairs(pos, sc.W, H, 2.3)
    n = len(pos)
    adj = kept_pairs.adjacency(i_p, j_p, n)
    kept = kept_pairs.contacts(len(i_p))
    f = np.zeros_like(pos)
    kept_pairs.evaluate_kept(pos, adj, sc.W, H, *law.args(), f, kept)
    perm = np.arange(n)
    if order == "random":
        kept_pairs.shuffle(perm, np.uint64(7))
    room = kept_pairs.contacts(kept_pairs.max_degree(adj[0]))
    moved = pos.copy()
    kept_pairs.sweep(perm, moved, adj, kept, room, 1e-2 / fmax(f), sc.W, H, *law.args())
    assert np.max(np.abs(moved - pos)) > 1e-3 and np.sum(np.any(moved != pos, axis=1)) > len(pos) / 2
    fresh = kept_pairs.contacts(len(i_p))
    f2, f3 = np.zeros_like(pos), np.zeros_like(pos)
    e_fresh = kept_pairs.evaluate_kept(moved, adj, sc.W, H, *law.args(), f2, fresh)
    assert np.array_equal(kept, fresh)
    e_kept = kept_pairs.sum_kept(moved, adj, sc.W, H, law.R, law.alpha, law.c_pw, f3, kept)
    assert e_kept == e_fresh and np.array_equal(f3, f2)


def test_shuffle_is_a_seeded_permutation():
    a, b = np.arange(50), np.arange(50)
    sa = kept_pairs.shuffle(a, np.uint64(11))
    kept_pairs.shuffle(b, np.uint64(11))
    assert np.array_equal(a, b) and sorted(a) == list(range(50)) and not np.array_equal(a, np.arange(50))
    c = a.copy()
    kept_pairs.shuffle(c, sa)  # the stream goes on: the next sweep's permutation differs
    assert not np.array_equal(c, a)
