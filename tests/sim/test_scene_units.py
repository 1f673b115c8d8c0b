"""Results in the scene's units do not depend on E and R: the max-force tolerance is in units of
the contact force scale E R^(alpha - 1/2) (Scene.force_unit), the steepest descent's step and the
Verlet skin in R, so energy / (E R^(alpha + 1/2)), piston force / (E R^(alpha - 1/2)) and
positions / R are the same numbers to round-off (for Hertz, alpha = 5/2: E R^3 and E R^2; the
paper's law carries sqrt(R) in its prefactor, so energies are not E R^2)."""
import numpy as np
import pytest

from tests import tolerances as tol
from sim.protocol import run
from sim.scene import named_scene

BASE = dict(m=8, strain_step=2e-3, strain_max=0.03, stop="strain_max", observables=("positions",))


def _reduced(s, st):
    """(energy, piston force, final positions, iterations) in units E R^(alpha + 1/2), force_unit, R."""
    U0 = s.E * s.R ** (s.alpha + 0.5)
    return (np.array([x.energy for x in st.steps]) / U0,
            np.array([x.piston_force for x in st.steps]) / s.force_unit,
            st.pos_n2 / s.R, [x.n_iter for x in st.steps])


@pytest.fixture(scope="module")
def reference():
    s = named_scene("one-point", **BASE)
    return _reduced(s, run(s))


@pytest.mark.parametrize("E", [1e-6, 1.0, 1e6])
@pytest.mark.parametrize("R", [0.5, 1.0, 2.0])
def test_energy_and_piston_force_scale_with_the_units(reference, E, R):
    s = named_scene("one-point", E=E, R=R, **BASE)
    e, p, x, it = _reduced(s, run(s))
    e1, p1, x1, it1 = reference
    assert it == it1 and min(it) > 0  # the same path; no push accepted unrelaxed
    assert np.max(np.abs(e / e1 - 1)) <= tol.UNITS_SCALE_RTOL
    assert np.max(np.abs(p / p1 - 1)) <= tol.UNITS_SCALE_RTOL
    assert np.max(np.abs(x - x1)) <= tol.UNITS_SCALE_RTOL * s.m


@pytest.mark.parametrize("minimizer", ["newton", "fire", "sd"])
@pytest.mark.parametrize("E, R, alpha", [(1e-12, 1e-6, 2.5), (1e12, 1e6, 2.5), (1e12, 1e-6, 3.5)])
def test_the_corners_of_the_accepted_ranges(minimizer, E, R, alpha):
    kw = dict(BASE, minimizer=minimizer, alpha=alpha, strain_max=0.02, observables=())
    if minimizer == "sd":  # the paper's settings: tau = 1e-3, s = 1e-3 R
        kw.update(tol_abs=None, tol_rel=1e-3, strain_step=1e-2)
    s1 = named_scene("one-point", **kw)
    s = named_scene("one-point", E=E, R=R, **kw)
    e, p, _, it = _reduced(s, run(s))
    e1, p1, _, it1 = _reduced(s1, run(s1))
    assert it == it1
    assert np.max(np.abs(e / e1 - 1)) <= tol.UNITS_RANGE_RTOL
    assert np.max(np.abs(p / p1 - 1)) <= tol.UNITS_RANGE_RTOL


def test_force_unit_is_exactly_one_in_the_default_units():
    s = named_scene("one-point")
    assert s.force_unit == 1.0 and s.force_tol_abs == s.tol_abs and s.skin_length == s.skin
    assert named_scene("one-point", R=2.0).force_unit == 4.0  # Hertz: E R^2
