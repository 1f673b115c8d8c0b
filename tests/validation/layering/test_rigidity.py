"""Stiffness from the piston force (validation.layering.rigidity) on manufactured branches: a Hertz
branch, a branch ending at a fold, and the runs of one branch."""
from __future__ import annotations

import numpy as np
import pytest

from validation.layering.hysteresis import PathPoint
from validation.layering.rigidity import centred_slope, end_slope, regular_slope, smooth_run


def test_end_slope_of_a_hertz_branch_is_its_derivative():
    eps = np.arange(40, 70) * 1e-3
    P = 3.0 * eps ** 1.5  # homogeneous Hertz compression: P ~ eps^(3/2)
    k = end_slope(eps, P, 0.07, side="before")  # one push past the last point
    assert k.value == pytest.approx(4.5 * 0.07 ** 0.5, rel=1e-3)
    assert k.error < 1e-3 * k.value  # the windows agree on a smooth branch
    k_after = end_slope(eps, P, 0.04, side="after")
    assert k_after.value == pytest.approx(4.5 * 0.04 ** 0.5, rel=1e-3)
    c = centred_slope(eps, P, 0.055)
    assert c.value == pytest.approx(4.5 * 0.055 ** 0.5, rel=1e-3)


def test_a_fold_makes_the_end_slope_window_dependent_and_the_regular_slope_recovers_a():
    eps_f = 0.0656
    eps = np.arange(40, 66) * 1e-3
    a, c = 9.0, 0.6
    P = 0.4 + a * (eps - eps_f) + c * np.sqrt(eps_f - eps)  # square-root softening at the fold
    naive = end_slope(eps, P, 0.066, side="before")
    assert naive.error > 0.2 * abs(naive.value)  # no limit: the windows disagree
    reg = regular_slope(eps, P, eps_f)
    assert reg.value == pytest.approx(a, rel=1e-8) and reg.error < 1e-8
    with pytest.raises(ValueError, match="below the fold"):
        regular_slope(eps, P, 0.05)


def test_smooth_run_keeps_one_branch():
    pts = [PathPoint(0.001 * k, 0.0, 0.0, 19, True, 0.5 if k in (3, 8) else 0.01)
           for k in range(12)]
    assert smooth_run(pts, 0.005) == (3, 8)  # jumped points open a new branch
    assert smooth_run(pts, 0.0005) == (0, 3)
    assert smooth_run(pts, 0.011) == (8, 12)
