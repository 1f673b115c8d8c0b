"""Critical strains on a scene small enough for the suite (m = 8, n = 7, one-point vacancy):
brackets of the requested width that contain the event, independent of seed and minimizer; the
compressed vacancy reads as a bound pair of 5-7 pairs."""
import pytest

from sim.protocol import run
from sim.scene import named_scene
from validation.analysis.scene import analyse_scene
from validation.analysis.topology import describe_state


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    s = named_scene("one-point", m=8)
    return s, analyse_scene(s, cache_dir=tmp_path_factory.mktemp("c"))


def test_bracket_width_and_order(small):
    s, r = small
    for k in ("eps_split", "eps_vanish", "eps_instability", "eps_symmetry_break"):
        lo, hi = getattr(r, k).bracket
        assert 0 < hi - lo <= 1e-4 + 1e-15
    assert r.eps_symmetry_break.value < r.eps_vanish.value
    assert r.rows_before == 7 and r.rows_after == 6
    assert r.all_minima


def test_bracket_contains_the_vanishing_seen_by_a_fine_sweep(small):
    """An independent sweep in steps of 2e-5 sees the rows drop inside the bisection bracket
    (widened by one fine step)."""
    s, r = small
    lo, hi = r.eps_vanish.bracket
    fine = s.replace(strain_step=2e-5, strain_max=hi + 2e-4, stop="strain_max",
                     observables=("positions",), verify=False)
    st = run(fine)
    from validation.analysis.order import count_rows
    frames = {f.step: f.pos_n2 for f in st.frames}
    first = next(x.strain for x in st.steps if count_rows(frames[x.step]) < 7)
    assert lo - 2e-5 <= first <= hi + 2e-5, (first, lo, hi)


@pytest.mark.parametrize("change", [dict(seed=5), dict(minimizer="fire")])
def test_independent_of_seed_and_minimizer(small, change, tmp_path):
    s, r = small
    r2 = analyse_scene(s.replace(**change), cache_dir=tmp_path)
    for k in ("eps_vanish", "eps_symmetry_break"):
        lo, hi = getattr(r, k).bracket
        lo2, hi2 = getattr(r2, k).bracket
        assert max(lo, lo2) <= min(hi, hi2) + 1e-4, (k, getattr(r, k), getattr(r2, k))


def test_compressed_vacancy_is_a_bound_pair():
    """At 1 % strain (relaxed), the 20 x 19 centre vacancy shows two 5-7 pairs next to it, total
    interior charge zero, no other defect."""
    s = named_scene("one-point", strain_step=5e-3, strain_max=0.01, stop="strain_max",
                    observables=("positions",))
    st = run(s)
    d = describe_state(s, st.frames[-1].pos_n2, st.steps[-1].H)
    assert d["n_pairs57"] == 2 and d["n_fivefold"] == 2 and d["n_sevenfold"] == 2
    assert d["n_boundary_defects"] == 0 and d["n_unpaired"] == 0
    assert d["max_dislocation_separation"] < 6.0
