"""Sectors centred on the lattice's directions (validation.stress.sectors): the folding of the
angle, the bins against validation.stress.particles's for its own edges, and zero residuals of a
field against itself."""
from __future__ import annotations

import numpy as np
import pytest

from validation.stress.particles import ring_profiles
from validation.stress.sectors import EDGES_30, EDGES_45, sector_bins, sector_deviations, sector_index


def test_sector_index_folds_the_angle_by_the_box_mirrors():
    th = np.radians([0.0, 10.0, 30.0, 50.0, 60.0, 80.0, 90.0, 120.0, 150.0, 180.0, -60.0, -170.0])
    idx = sector_index(th, EDGES_30)
    # folded: 0, 10, 30, 50, 60, 80, 90, 60, 30, 0, 60, 10
    assert idx.tolist() == [0, 0, 1, 2, 2, 3, 3, 2, 1, 0, 2, 0]


@pytest.fixture()
def cloud():
    rng = np.random.default_rng(5)
    W, H = 40.0, 33.0
    pos = np.column_stack([rng.uniform(0.5, W - 0.5, 600), rng.uniform(0.5, H - 0.5, 600)])
    a = rng.normal(size=(600, 2, 2))
    vir = a + np.transpose(a, (0, 2, 1))
    area = rng.uniform(2.5, 4.0, 600)
    return pos, vir, area, np.array([20.0, 16.5]), W, H


def test_bins_with_the_45_degree_edges_are_particle_stress_bins(cloud):
    pos, vir, area, c, W, H = cloud
    mine = sector_bins(pos, vir, area, c, W, H, EDGES_45)
    ref = ring_profiles(pos, vir, area, c, W, H)
    for k in ("ring", "sector", "n", "wall"):
        assert np.array_equal(mine[k], ref[k])
    assert np.allclose(mine["sim"], ref["sim"], rtol=1e-14, atol=0)
    assert all(np.array_equal(a, b) for a, b in zip(mine["members"], ref["members"]))


def test_a_field_against_itself_leaves_no_residual(cloud):
    pos, vir, area, c, W, H = cloud
    bins = sector_bins(pos, vir, area, c, W, H, EDGES_30)
    dev = sector_deviations(bins, bins["sim"].copy(), 1.0, len(EDGES_30) - 1)
    assert len(dev["mean"]) == 4 and sum(dev["n_bins"]) > 0
    for mean, rms in zip(dev["mean"], dev["rms"]):
        if mean is not None:
            assert np.allclose(mean, 0.0) and np.allclose(rms, 0.0)
