"""sim.symmetry: the scenes' symmetry groups found from their lattices, the isotypic bases on the
packing's coordinates, the block-diagonal Hessian of a symmetric state and the problem restricted
to the symmetric states (with the y-mirror's offset moving with the strain)."""
import numpy as np
import pytest

from sim.continuation import newton_fixed
from sim.continuation.symmetry import Symmetric
from sim.equilibria import Packing
from sim.lattice import lattice_positions
from sim.minimizers.minimize import relax
from sim.scene import named_scene
from sim.symmetry import mirror_partner, scene_group


@pytest.mark.parametrize("name, m, elements", [
    ("one-point", 8, ["x-mirror", "y-mirror", "half-turn"]),   # 7 rows, the vacancy in row 3
    ("one-point", 10, ["x-mirror"]),                           # the vacancy below the middle row
    ("two-point", 8, ["y-mirror"]), ("three-point", 8, []),
    ("perfect", 10, ["x-mirror", "y-mirror", "half-turn"])])
def test_the_group_is_found_from_the_lattice(name, m, elements):
    assert [g.name for g in scene_group(named_scene(name, m=m)).elements] == elements


def test_mirror_partner_is_an_involution_and_refuses_an_asymmetric_lattice():
    sc = named_scene("one-point", m=8)
    pos, _ = lattice_positions(sc.m, sc.n, sc.vacancies, sc.R)
    sigma = mirror_partner(pos, sc.W)
    assert sigma[sigma].tolist() == list(range(len(pos)))
    assert np.allclose(pos[sigma, 0], sc.W - pos[:, 0]) and np.allclose(pos[sigma, 1], pos[:, 1])
    two = named_scene("two-point", m=8)
    assert mirror_partner(lattice_positions(two.m, two.n, two.vacancies, two.R)[0], two.W) is None


@pytest.fixture(scope="module")
def d2_state():
    sc = named_scene("one-point", m=8)
    pk = Packing.from_scene(sc, force_tol=1e-11)
    pos, _ = lattice_positions(sc.m, sc.n, sc.vacancies, sc.R)
    eps = 0.03
    H = pk.height(eps)
    start = pos.copy()
    start[:, 1] *= H / sc.H0
    x0 = relax(start, sc.W, H, pk.law, method="newton", tol_abs=1e-10, skin=sc.skin).pos_n2.ravel()
    sym = Symmetric(pk.system(x0), scene_group(sc), lambda x, p: pk.floor(pk.hessian(x, p)))
    system = sym.system()
    z, _, _ = newton_fixed(system, sym.to_z(x0, eps), eps, tol=1e-11)
    return sc, pk, sym, system, z, eps


def test_bases_are_orthonormal_and_the_hessian_block_diagonal(d2_state):
    sc, pk, sym, _, z, eps = d2_state
    bases = [sym.S] + list(sym.blocks.values())
    full = np.hstack([b.toarray() for b in bases])
    assert full.shape == (2 * sc.n_particles, 2 * sc.n_particles)
    assert np.allclose(full.T @ full, np.eye(full.shape[1]), atol=1e-14)
    x = sym.to_x(z, eps)
    assert sym.group.asymmetry(x, eps) < 1e-12
    h = pk.jacobian(x, eps).toarray()
    scale = np.max(np.abs(h))
    for i, a in enumerate(bases):
        for k, b in enumerate(bases):
            if i != k:
                assert np.max(np.abs(a.T.toarray() @ h @ b.toarray())) < 1e-12 * scale


def test_restricted_problem_moves_its_centre_with_the_strain(d2_state):
    """dF/deps of the restricted problem includes J dx_c/deps (the y-mirror's centre H / 2
    follows the piston): central differences of the restricted residual agree."""
    _, _, sym, system, z, eps = d2_state
    h = 1e-6
    fd = (system.residual(z, eps + h) - system.residual(z, eps - h)) / (2 * h)
    exact = system.dfdp(z, eps)
    assert np.max(np.abs(fd - exact)) < 1e-6 * np.max(np.abs(exact))
    x = sym.to_x(z, eps + 0.01)
    assert sym.group.asymmetry(x, eps + 0.01) < 1e-12
