"""The symmetry-breaking jitter (1e-6 R) and the critical strains: the one-point vacancy splits
at the same strain for every seed, the three-point vacancy is bistable from the flat start (two
branches a percent of strain apart, both reached by some of 8 seeds). Slow (16 bisected sweeps):
run by `make bench`."""
import pytest

from sim.scene import named_scene
from validation.analysis.scene import analyse_scene

SEEDS = range(8)


def _splits(name):
    out = []
    for seed in SEEDS:
        r = analyse_scene(named_scene(name, seed=seed), cache_dir=None)
        assert r.all_minima, (name, seed)
        out.append((seed, r.eps_split.value, r.eps_split.bracket))
    return out


@pytest.mark.slow
def test_one_point_split_does_not_depend_on_the_seed():
    s = _splits("one-point")
    lo = max(b[0] for _, _, b in s)
    hi = min(b[1] for _, _, b in s)
    assert lo <= hi, s  # one strain inside every seed's bisection bracket


@pytest.mark.slow
def test_three_point_vacancy_has_two_branches():
    s = sorted(v for _, v, _ in _splits("three-point"))
    gaps = [b - a for a, b in zip(s, s[1:])]
    big = [g for g in gaps if g > 2e-3]  # brackets are 6e-5 wide: 2e-3 separates branches
    assert len(big) == 1, s  # exactly two clusters
    assert big[0] > 5e-3, s  # about 1 % of strain apart (4.3 % and 5.3 % here)
