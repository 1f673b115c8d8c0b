"""The first push is scale free: every contact of the built lattice is tangential at H0, so the
Hertz energy is homogeneous of degree alpha in the displacement, and the relaxed first push at
strain eps is eps times one field u_hat (U = eps^alpha U_hat) up to the geometric nonlinearity,
a first-order correction in eps. This is why the first push of a sweep costs Newton the same
iterations whatever its size (a smaller first push would not make it easier): its relaxation
moves are of the order of the contact overlaps it creates."""
import numpy as np
import pytest

from sim.protocol import initial_state, run
from sim.scene import named_scene

STRAINS = (4e-3, 1e-3, 2.5e-4)  # each a quarter of the one before


def _first_push(eps, alpha):
    scene = named_scene("one-point", m=8, strain_step=eps, strain_max=eps, stop="strain_max",
                        jitter=0.0, alpha=alpha, tol_abs=1e-13)
    x0 = initial_state(scene).pos_n2
    state = run(scene)
    step = state.steps[0]
    assert step.converged and step.is_minimum
    return step.energy / eps ** alpha, (state.pos_n2 - x0) / eps


@pytest.mark.parametrize("alpha", [2.5, 3.5])
def test_relaxed_first_push_is_homogeneous_to_first_order(alpha):
    energies, fields = zip(*(_first_push(eps, alpha) for eps in STRAINS))
    de = np.diff(energies)
    du = [np.max(np.abs(b - a)) for a, b in zip(fields, fields[1:])]
    # U / eps^alpha and u / eps converge as eps -> 0 with errors linear in eps: each difference a
    # quarter of the one before (measured 4.03 for the energy at either exponent)
    assert de[0] / de[1] == pytest.approx(4.0, rel=0.05)
    assert du[0] / du[1] == pytest.approx(4.0, rel=0.1)
    # and the limit is not trivial: the relaxation moves are of the order of the overlaps
    # (sqrt(3) eps R per row), not a small correction to the affine squeeze
    assert abs(de[1]) < 1e-3 * abs(energies[-1])
    assert 0.1 < np.max(np.abs(fields[-1][:, 0])) < 10.0  # lateral: 1.03 at alpha 2.5, 1.19 at 3.5
