"""sim.forcefield: energy, forces, piston force, per-particle energy and virial, and the Hessian.

Checked against: central finite differences (forces = -grad U, Hessian = -grad f), an independent
numpy evaluation (tests.reference.reference_hertz), the strain derivative of U (virial), the virial
theorem with wall forces, symmetries (permutation, mirror x -> W - x), and the perfect lattice.
"""
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numba import njit

from sim.contact import contact_prefactors
from sim.evaluation import evaluate, Evaluation, hessian_csr
from sim.forcefield import (accumulate, energy_forces, energy_forces_piston, hessian_capacity,
                            hessian_triplets)
from sim.lattice import box_width, lattice_positions, row_length, stress_free_height
from sim.neighbours import all_pairs, cell_list_pairs
from tests.reference import affine_lattice, central_gradient, central_jacobian, reference_hertz
from tests.tolerances import (FF_EQUILIBRIUM_FMAX, FF_FD_CONTACT_GAP, FF_FD_RTOL, FF_FD_STEP,
                              FF_SUM_ORDER_RTOL, LATTICE_CONTACT_REL, LATTICE_ROUNDOFF_ULPS)

R = 1.0
C_PP, C_PW = contact_prefactors()
SETTINGS = settings(max_examples=30, deadline=None, derandomize=True)
ALPHA = st.sampled_from([2.5, 3.5])


@st.composite
def clusters(draw):
    """A small box with a few overlapping disks: random centres (some slightly outside the box),
    plus one pair just inside contact (r = 2R - delta, delta in [1e-3, 3e-2]) and one disk just
    into the left or the floor wall (h = R - delta). Every pair and wall is kept at least
    FF_FD_CONTACT_GAP from contact so that central differences are accurate."""
    W = draw(st.floats(3.0, 6.0))
    H = draw(st.floats(3.0, 6.0))
    n_free = draw(st.integers(1, 6))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    pts = [rng.uniform([-0.2, -0.2], [W + 0.2, H + 0.2]) for _ in range(n_free)]
    a = pts[draw(st.integers(0, n_free - 1))]
    theta = draw(st.floats(0.0, 2.0 * math.pi))
    delta = draw(st.floats(1e-3, 3e-2))
    pts.append(a + (2.0 * R - delta) * np.array([math.cos(theta), math.sin(theta)]))
    d_wall = draw(st.floats(1e-3, 3e-2))
    wall = draw(st.sampled_from(["left", "floor"]))
    pts.append(np.array([R - d_wall, 0.5 * H]) if wall == "left" else np.array([0.5 * W, R - d_wall]))
    pos = np.array(pts)
    rng.shuffle(pos)
    r = np.hypot(*(pos[None] - pos[:, None]).transpose(2, 0, 1))[np.triu_indices(len(pos), 1)]
    assume(r.min() > 0.3 and np.abs(r - 2.0 * R).min() > FF_FD_CONTACT_GAP)
    h = np.concatenate([pos[:, 0], W - pos[:, 0], pos[:, 1], H - pos[:, 1]])
    assume(np.abs(h - R).min() > FF_FD_CONTACT_GAP)
    return pos, W, H


def _pairs(pos):
    """Every pair within 2R + 0.5: a list that stays complete under the finite-difference steps."""
    return all_pairs(pos, 2.0 * R + 0.5)


def _eval(pos, W, H, alpha, i_p=None, j_p=None, **flags):
    if i_p is None:
        i_p, j_p = _pairs(pos)
    return evaluate(pos, i_p, j_p, W, H, R, alpha, C_PP, C_PW, **flags)


def _scale(x):
    return max(1.0, float(np.max(np.abs(x))))


# --- derivatives ---------------------------------------------------------------------------------
@SETTINGS
@given(clusters(), ALPHA)
def test_forces_are_minus_gradient(case, alpha):
    """f = -grad U by central differences of the energy (pair list fixed)."""
    pos, W, H = case
    i_p, j_p = _pairs(pos)
    ev = _eval(pos, W, H, alpha, i_p, j_p)
    grad = central_gradient(lambda q: _eval(q.reshape(-1, 2), W, H, alpha, i_p, j_p).energy,
                            pos.ravel(), FF_FD_STEP)
    assert np.max(np.abs(-grad - ev.f_n2.ravel())) <= FF_FD_RTOL * _scale(grad)


@SETTINGS
@given(clusters(), ALPHA)
def test_hessian_is_minus_jacobian_of_forces(case, alpha):
    """Hessian = d(-f)/dq by central differences of the forces; and it is exactly symmetric."""
    pos, W, H = case
    i_p, j_p = _pairs(pos)
    hess = _eval(pos, W, H, alpha, i_p, j_p, hessian=True).hessian
    assert hess.shape == (2 * len(pos), 2 * len(pos))
    dense = hess.toarray()
    jac = central_jacobian(lambda q: -_eval(q.reshape(-1, 2), W, H, alpha, i_p, j_p).f_n2.ravel(),
                           pos.ravel(), FF_FD_STEP)
    assert np.max(np.abs(jac - dense)) <= FF_FD_RTOL * _scale(dense)
    assert np.array_equal(dense, dense.T)
    np.testing.assert_array_equal(hessian_csr(pos, i_p, j_p, W, H, R, alpha, C_PP, C_PW).toarray(),
                                  dense)


@SETTINGS
@given(clusters(), ALPHA)
def test_virial_is_the_strain_derivative_of_energy(case, alpha):
    """sum_i virial_i,yy = dU/d eps for y -> (1 + eps) y, H -> (1 + eps) H, and likewise xx with
    x and W (central differences in eps); the virial is symmetric."""
    pos, W, H = case
    i_p, j_p = _pairs(pos)
    vir = _eval(pos, W, H, alpha, i_p, j_p, virial=True).virial_n22.sum(axis=0)
    for d in range(2):
        def strained(eps):
            p = pos.copy()
            p[:, d] *= 1.0 + eps
            box = (W * (1.0 + eps), H) if d == 0 else (W, H * (1.0 + eps))
            return _eval(p, *box, alpha, i_p, j_p).energy

        dU = (strained(FF_FD_STEP) - strained(-FF_FD_STEP)) / (2.0 * FF_FD_STEP)
        assert abs(vir[d, d] - dU) <= FF_FD_RTOL * _scale(dU)
    assert vir[0, 1] == pytest.approx(vir[1, 0], rel=1e-14, abs=1e-300)


# --- against the independent numpy evaluation and the virial theorem ----------------------------
@SETTINGS
@given(clusters(), ALPHA)
def test_matches_numpy_reference(case, alpha):
    """Energy, forces, e_n, total virial and piston force equal a plain numpy all-pairs evaluation
    of the SCENE.md laws; sum(e_n) == U; the piston force is >= 0."""
    pos, W, H = case
    ev = _eval(pos, W, H, alpha, per_particle=True, virial=True)
    ref = reference_hertz(pos, W, H, R, alpha, C_PP, C_PW)
    tol = dict(rtol=FF_SUM_ORDER_RTOL, atol=FF_SUM_ORDER_RTOL * _scale(ref["f_n2"]))
    assert ev.energy == pytest.approx(ref["energy"], rel=FF_SUM_ORDER_RTOL)
    np.testing.assert_allclose(ev.f_n2, ref["f_n2"], **tol)
    np.testing.assert_allclose(ev.e_n, ref["e_n"], **tol)
    np.testing.assert_allclose(ev.virial_n22.sum(axis=0), ref["virial_22"], **tol)
    assert ev.piston_force == pytest.approx(ref["push"]["piston"], rel=FF_SUM_ORDER_RTOL, abs=1e-300)
    assert ev.e_n.sum() == pytest.approx(ev.energy, rel=FF_SUM_ORDER_RTOL)
    assert ev.piston_force >= 0.0


@SETTINGS
@given(clusters(), ALPHA)
def test_virial_theorem_with_walls(case, alpha):
    """At any configuration, Newton's third law gives sum_i virial_i = sum_walls c_w (x) f_w -
    sum_i x_i (x) f_i (c_w the contact points): so sum virial_yy = -H F_piston - sum y_i f_iy and
    sum virial_xx = -W F_right - sum x_i f_ix. At an equilibrium this is virial_yy = -H F_piston.
    (The off-diagonal parts get wall terms x_i f_iw,y that no output carries; they are checked
    against the numpy reference instead.)"""
    pos, W, H = case
    ev = _eval(pos, W, H, alpha, virial=True)
    vir = ev.virial_n22.sum(axis=0)
    push_right = reference_hertz(pos, W, H, R, alpha, C_PP, C_PW)["push"]["right"]
    moment = pos.T @ ev.f_n2  # sum_i x_i (x) f_i, (2, 2)
    scale = _scale([H * ev.piston_force, W * push_right, *moment.ravel()])
    assert abs(vir[1, 1] + H * ev.piston_force + moment[1, 1]) <= FF_SUM_ORDER_RTOL * scale
    assert abs(vir[0, 0] + W * push_right + moment[0, 0]) <= FF_SUM_ORDER_RTOL * scale


def test_equilibrium_virial_equals_minus_H_times_piston_force():
    """A Newton-polished equilibrium of a small compressed lattice (m = 4, n = 3, 3 % strain): all
    net forces vanish, so sum virial_yy = -H F_piston and sum virial_xx = -W F_right exactly."""
    pos, _, W, H = affine_lattice(4, 3, eps=0.03)
    i_p, j_p = cell_list_pairs(pos, W, H, 2.0 * R + 0.5)
    for _ in range(50):
        ev = evaluate(pos, i_p, j_p, W, H, R, 2.5, C_PP, C_PW, hessian=True)
        if np.max(np.abs(ev.f_n2)) < FF_EQUILIBRIUM_FMAX:
            break
        pos = pos + np.linalg.solve(ev.hessian.toarray(), ev.f_n2.ravel()).reshape(-1, 2)
    ev = evaluate(pos, i_p, j_p, W, H, R, 2.5, C_PP, C_PW, virial=True)
    assert np.max(np.abs(ev.f_n2)) < FF_EQUILIBRIUM_FMAX
    vir = ev.virial_n22.sum(axis=0)
    push_right = reference_hertz(pos, W, H, R, 2.5, C_PP, C_PW)["push"]["right"]
    assert ev.piston_force > 0.0
    assert vir[1, 1] == pytest.approx(-H * ev.piston_force, rel=1e-10)
    assert vir[0, 0] == pytest.approx(-W * push_right, rel=1e-10)


# --- symmetries ----------------------------------------------------------------------------------
@SETTINGS
@given(clusters(), ALPHA, st.integers(0, 2 ** 32 - 1))
def test_permutation_invariance(case, alpha, seed):
    """Relabelling the particles (and rebuilding the list) permutes f and e_n and keeps U."""
    pos, W, H = case
    perm = np.random.default_rng(seed).permutation(len(pos))
    a = _eval(pos, W, H, alpha, per_particle=True)
    b = _eval(pos[perm], W, H, alpha, *cell_list_pairs(pos[perm], W, H, 2.0 * R), per_particle=True)
    assert b.energy == pytest.approx(a.energy, rel=FF_SUM_ORDER_RTOL)
    np.testing.assert_allclose(b.f_n2, a.f_n2[perm], rtol=FF_SUM_ORDER_RTOL,
                               atol=FF_SUM_ORDER_RTOL * _scale(a.f_n2))
    np.testing.assert_allclose(b.e_n, a.e_n[perm], rtol=FF_SUM_ORDER_RTOL, atol=1e-300)
    assert b.piston_force == pytest.approx(a.piston_force, rel=FF_SUM_ORDER_RTOL, abs=1e-300)


@SETTINGS
@given(clusters(), ALPHA)
def test_mirror_invariance(case, alpha):
    """x -> W - x keeps U, e_n and the piston force and flips f_x (same pair list: same indices)."""
    pos, W, H = case
    mirrored = pos.copy()
    mirrored[:, 0] = W - pos[:, 0]
    a = _eval(pos, W, H, alpha, per_particle=True)
    b = _eval(mirrored, W, H, alpha, per_particle=True)
    assert b.energy == pytest.approx(a.energy, rel=FF_SUM_ORDER_RTOL)
    atol = FF_SUM_ORDER_RTOL * _scale(a.f_n2)
    np.testing.assert_allclose(b.f_n2[:, 0], -a.f_n2[:, 0], rtol=FF_SUM_ORDER_RTOL, atol=atol)
    np.testing.assert_allclose(b.f_n2[:, 1], a.f_n2[:, 1], rtol=FF_SUM_ORDER_RTOL, atol=atol)
    np.testing.assert_allclose(b.e_n, a.e_n, rtol=FF_SUM_ORDER_RTOL, atol=1e-300)
    assert b.piston_force == pytest.approx(a.piston_force, rel=FF_SUM_ORDER_RTOL, abs=1e-300)


# --- the perfect lattice -------------------------------------------------------------------------
@pytest.mark.parametrize("alpha", [2.5, 3.5])
@pytest.mark.parametrize("m, n", [(20, 19), (6, 6)])
def test_perfect_lattice_at_H0_is_stress_free(m, n, alpha):
    """At H0 every contact is tangential: U = 0 and f = 0 up to the rounding of sqrt(3)
    (overlaps of at most LATTICE_ROUNDOFF_ULPS ulps of the box size), and no piston force beyond
    that; every interior particle (not in the first or last row or at a row end) has 6 contacts."""
    pos, site = lattice_positions(m, n)
    W, H0 = box_width(m), stress_free_height(n)
    i_p, j_p = cell_list_pairs(pos, W, H0, 2.0 * R + 0.5)
    ev = evaluate(pos, i_p, j_p, W, H0, R, alpha, C_PP, C_PW)
    delta = LATTICE_ROUNDOFF_ULPS * np.spacing(max(W, H0))
    n_terms = len(i_p) + 4 * len(pos)
    assert 0.0 <= ev.energy <= n_terms * C_PW * delta ** alpha
    assert np.max(np.abs(ev.f_n2)) <= 8 * C_PW * alpha * delta ** (alpha - 1.0)
    assert ev.piston_force <= m * C_PW * alpha * delta ** (alpha - 1.0)

    r = np.hypot(*(pos[j_p] - pos[i_p]).T)
    contact = r <= 2.0 * R * (1.0 + LATTICE_CONTACT_REL)
    assert np.min(r) >= 2.0 * R - delta
    degree = np.bincount(np.concatenate([i_p[contact], j_p[contact]]), minlength=len(pos))
    k, j = site[:, 0], site[:, 1]
    interior = (k > 0) & (k < n - 1) & (j > 0) & (j < np.array([row_length(kk, m) for kk in k]) - 1)
    assert interior.sum() > 0
    assert np.all(degree[interior] == 6)


@pytest.mark.parametrize("alpha", [2.5, 3.5])
@pytest.mark.parametrize("eps", [0.002, 0.03])
def test_affinely_compressed_lattice_pushes_piston_and_floor_alike(eps, alpha):
    """y -> y H / H0 (m = 8, n = 7, both outer rows long): the floor and the piston each carry the
    m particles of an outer row at h = R H / H0, so F_piston = m c_pw alpha (R (1 - H/H0))^(alpha-1)
    > 0, the same on the floor; the pair forces cancel in the sum (third law), so sum f_y = 0."""
    m, n = 8, 7
    pos, _, W, H = affine_lattice(m, n, eps=eps)
    i_p, j_p = cell_list_pairs(pos, W, H, 2.0 * R + 0.5)
    ev = evaluate(pos, i_p, j_p, W, H, R, alpha, C_PP, C_PW)
    d = R * eps  # R - R H / H0 with H / H0 = 1 - eps
    expected = m * C_PW * alpha * d ** (alpha - 1.0)
    assert ev.piston_force > 0.0
    assert ev.piston_force == pytest.approx(expected, rel=1e-9)
    push = reference_hertz(pos, W, H, R, alpha, C_PP, C_PW)["push"]
    assert push["floor"] == pytest.approx(ev.piston_force, rel=1e-12)
    # sum f_y cancels the contact forces (each at most ~F_piston) to rounding: N of them per row
    assert abs(ev.f_n2[:, 1].sum()) <= FF_SUM_ORDER_RTOL * len(pos) * 2.0 * ev.piston_force


# --- the API -------------------------------------------------------------------------------------
def test_flags_do_not_change_results():
    """energy_forces, energy_forces_piston and evaluate with any flags give bit-identical U and f."""
    pos, _, W, H = affine_lattice(6, 5, eps=0.02)
    pos = pos + np.random.default_rng(7).normal(0.0, 1e-3, pos.shape)
    i_p, j_p = cell_list_pairs(pos, W, H, 2.3)
    f = np.empty_like(pos)
    e = energy_forces(pos, i_p, j_p, W, H, R, 2.5, C_PP, C_PW, f)
    f2 = np.empty_like(pos)
    e2, piston = energy_forces_piston(pos, i_p, j_p, W, H, R, 2.5, C_PP, C_PW, f2)
    full = evaluate(pos, i_p, j_p, W, H, R, 2.5, C_PP, C_PW, per_particle=True, virial=True,
                    hessian=True)
    bare = evaluate(pos, i_p, j_p, W, H, R, 2.5, C_PP, C_PW)
    assert isinstance(full, Evaluation) and bare.e_n is None and bare.hessian is None
    assert e == e2 == full.energy == bare.energy
    assert piston == full.piston_force == bare.piston_force
    np.testing.assert_array_equal(f, full.f_n2)
    np.testing.assert_array_equal(f2, bare.f_n2)
    assert not full.f_n2.flags.writeable


@njit
def _jitted_caller(pos_n2, W, H, R, alpha, c_pp, c_pw):
    i_p, j_p = cell_list_pairs(pos_n2, W, H, 2.0 * R + 0.3)
    f_n2 = np.empty_like(pos_n2)
    e = energy_forces(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw, f_n2)
    rows, cols, vals = hessian_triplets(pos_n2, i_p, j_p, W, H, R, alpha, c_pp, c_pw)
    trace = 0.0
    for t in range(rows.shape[0]):
        if rows[t] == cols[t]:
            trace += vals[t]
    return e, f_n2, trace


def test_callable_from_jitted_code():
    """energy_forces and hessian_triplets compose inside @njit code (how the minimizers use them)."""
    pos, _, W, H = affine_lattice(5, 4, eps=0.02)
    e, f, trace = _jitted_caller(pos, W, H, R, 3.5, C_PP, C_PW)
    ev = _eval(pos, W, H, 3.5, hessian=True)
    assert e == ev.energy
    np.testing.assert_array_equal(f, ev.f_n2)
    assert trace == pytest.approx(ev.hessian.diagonal().sum(), rel=1e-14)


@pytest.mark.parametrize("change, name", [
    (dict(pos_n2=np.zeros((3, 3))), "pos_n2"),
    (dict(pos_n2=np.full((3, 2), math.nan)), "pos_n2"),
    (dict(i_p=[0, 1]), "i_p and j_p"),
    (dict(i_p=[1], j_p=[1]), "pairs"),
    (dict(i_p=[2], j_p=[1]), "pairs"),
    (dict(i_p=[0], j_p=[3]), "pairs"),
    (dict(W=0.0), "W"),
    (dict(H=math.inf), "H"),
    (dict(R=-1.0), "R"),
    (dict(alpha=2.0), "alpha"),
    (dict(c_pp=-0.1), "c_pp"),
    (dict(c_pw=math.nan), "c_pw"),
])
def test_evaluate_rejects_bad_input(change, name):
    args = dict(pos_n2=np.array([[1.0, 1.0], [2.5, 1.0], [4.0, 1.0]]), i_p=[0], j_p=[1], W=6.0,
                H=6.0, R=R, alpha=2.5, c_pp=C_PP, c_pw=C_PW)
    args.update(change)
    with pytest.raises(ValueError, match=name):
        evaluate(**args)


def test_jitted_paths_reject_bad_pairs_and_coincident_particles():
    """The njit paths check what is O(1) or free in the loop: shapes, index range, alpha, r = 0."""
    pos = np.array([[1.0, 1.0], [1.0, 1.0]])
    f = np.empty_like(pos)
    ok = np.array([0], dtype=np.int64), np.array([1], dtype=np.int64)
    with pytest.raises(ValueError, match="coincide"):
        energy_forces(pos, *ok, 4.0, 4.0, R, 2.5, C_PP, C_PW, f)
    with pytest.raises(ValueError, match="pairs"):
        energy_forces(pos, ok[1], ok[0], 4.0, 4.0, R, 2.5, C_PP, C_PW, f)
    with pytest.raises(ValueError, match="alpha"):
        energy_forces(pos + [[0.0, 0.0], [1.0, 0.0]], *ok, 4.0, 4.0, R, 1.5, C_PP, C_PW, f)
    with pytest.raises(ValueError, match="f_n2"):
        energy_forces(pos, *ok, 4.0, 4.0, R, 2.5, C_PP, C_PW, np.empty((3, 2)))
    small = np.empty(hessian_capacity(2, 1) - 1, dtype=np.int64)
    with pytest.raises(ValueError, match="hessian_capacity"):
        accumulate(pos, *ok, 4.0, 4.0, R, 2.5, C_PP, C_PW, False, False, True, f, np.empty(0),
                   np.empty((0, 2, 2)), small, small, np.empty(small.size))
