"""validation.branches at m = 8: the continuation's special points against the bisection of the
quasi-static protocol, the symmetric branch, and refused input."""
import math

import pytest

from sim.equilibria import Packing
from sim.scene import named_scene
from validation.analysis.scene import analyse_scene
from validation.branches import RESIDUAL_TOL, scene_branches, symmetric_branch


@pytest.fixture(scope="module")
def one_point():
    scene = named_scene("one-point", m=8)
    return scene, scene_branches(scene)


@pytest.fixture(scope="module")
def bisected():
    scene = named_scene("one-point", m=8)
    return analyse_scene(scene, cache_dir=None, events=("symmetry_break", "vanish"))


def test_fold_lies_in_the_bisected_vanish_bracket(one_point, bisected):
    _, b = one_point
    lo, hi = bisected.eps_vanish.bracket
    assert lo < b.fold_stable.value <= hi
    assert b.fold_stable.error < 1e-9 and b.fold_stable.residual < 1e-10
    assert b.folds and b.folds[-1] == b.fold_stable
    assert b.vanish_pushes[0] < b.fold_stable.value <= b.vanish_pushes[1]


def test_pitchfork_lies_in_the_bisected_symmetry_break_bracket(one_point, bisected):
    _, b = one_point
    lo, hi = bisected.eps_symmetry_break.bracket
    assert lo < b.pitchfork.value <= hi
    assert b.pitchfork.error < 1e-9 and b.pitchfork.residual < 1e-10
    # the symmetric branch, a saddle past the pitchfork, ends in its own fold later
    assert b.fold_symmetric.value > b.fold_stable.value > b.pitchfork.value


def test_symmetric_branch_is_mirror_symmetric_and_loses_stability_at_the_pitchfork(one_point):
    scene, b = one_point
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    rec, pf, _, mirror, br = symmetric_branch(scene, packing, strain_max=0.12, eigenvalues=True)
    for pt in br.points:
        assert mirror.asymmetry(mirror.to_x(pt.x)) < 1e-12
    assert abs(pf.value - b.pitchfork.value) < 1e-9
    before = [p for p in rec.points if p.strain < pf.value]
    after = [p for p in rec.points if pf.value < p.strain < pf.value + 0.02]
    assert before and after
    assert all(p.morse_index == 0 and p.lowest_eigenvalue > 0 for p in before)
    assert all(p.morse_index == 1 and p.lowest_eigenvalue < 0 for p in after)


def test_stable_branches_are_minima_up_to_their_folds(one_point):
    _, b = one_point
    for rec in b.branches:
        if rec.symmetric or not rec.folds:
            continue
        strains = [p.strain for p in rec.points]
        turn = strains.index(max(strains))          # the last point before the fold
        assert all(p.morse_index == 0 for p in rec.points[:turn])
        assert all(p.morse_index == 1 for p in rec.points[turn + 1:])


def test_json_has_the_keys_of_the_command_line(one_point):
    _, b = one_point
    j = b.to_json()
    for k in ("fold_stable", "pitchfork", "fold_symmetric"):
        assert set(j[k]) >= {"value", "error", "energy", "residual"}
        assert math.isfinite(j[k]["value"])
    assert isinstance(j["folds"], list) and j["branches"]
    assert {"points", "symmetric"} <= set(j["branches"][0])
    assert set(j["branches"][0]["points"][0]) == {"strain", "energy", "piston_force",
                                                  "lowest_eigenvalue", "morse_index"}

    from sim.store.files import json_safe
    from validation.branch_records import Branches
    data = json_safe(j)
    assert Branches.from_json(data).to_json() == data     # the cache entry reads back unchanged
    back = Branches.from_json(data)
    assert back.pitchfork.kind == "pitchfork" and back.fold_scaling.slope == b.fold_scaling.slope


def test_bad_input_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="symmetric"):
        scene_branches(named_scene("two-point", m=8), symmetric=True)
    with pytest.raises(ValueError, match="ds"):
        scene_branches(named_scene("one-point", m=8), ds=0.0)
    with pytest.raises(ValueError, match="ds"):
        scene_branches(named_scene("one-point", m=8), ds=-1e-3)
    with pytest.raises(ValueError, match="strain_max"):
        scene_branches(named_scene("one-point", m=8), strain_max=0.95)
    with pytest.raises(ValueError, match="strain_max"):
        scene_branches(named_scene("one-point", m=8), strain_max=0.0)


def test_command_line_json_and_refusals(capsys):
    import json

    from report.cli import main
    assert main(["branches", "--scene", "one-point", "--m", "8", "--json", "--strain-max",
                 "0.2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"fold_stable", "pitchfork", "fold_symmetric", "folds", "branches"}
    assert out["fold_symmetric"] is None            # beyond 20 % at m = 8
    assert 0.1335 < out["fold_stable"]["value"] < 0.1337
    for argv, word in ((["--ds", "0"], "--ds"), (["--strain-max", "0.95"], "--strain-max"),
                       (["--scene", "two-point", "--seed", "-1"], "seed")):
        assert main(["branches", "--m", "8", *argv]) == 2
        assert word in capsys.readouterr().err


def test_lowest_eigenvalue_vanishes_as_the_square_root_of_the_distance_to_the_fold(one_point):
    _, b = one_point
    sc = b.fold_scaling
    assert sc is not None and sc.n_points >= 4
    assert abs(sc.slope - 0.5) < 0.02 and sc.error < 0.01


def test_bifurcation_figure_draws_minima_solid_and_saddles_dashed(one_point):
    from report.branch_figures import fig_bifurcation
    _, b = one_point
    fig = fig_bifurcation(b, marks={"bisected": (0.1335, 0.1337), "paper": 0.06})
    ax = fig.axes[0]
    styles = {line.get_linestyle() for line in ax.get_lines() if len(line.get_xdata()) > 1}
    assert {"-", "--"} <= styles
    assert len(fig.axes) == 3                     # with the sqrt scaling panel


def test_fold_benchmark_finds_the_fold_inside_the_bisection_bracket():
    from validation.bench.fold import fold_benchmark
    d = fold_benchmark("one-point", 8, repeat=1)
    assert d.fold_in_bracket
    assert d.continuation["error"] < 1e-9 and d.continuation["residual"] < 1e-10
    assert d.bisection["error"] <= 0.5e-4


def test_unchecked_newton_from_the_symmetric_start_rides_the_saddle_branch(one_point):
    """Without the minimum check, from the exactly symmetric start, the suite's Newton stays on
    the mirror-symmetric branch past the pitchfork (its states there are saddles of that branch:
    same energies as the continuation's) until round-off asymmetry grows, then falls to the
    stable branch and vanishes at its fold."""
    from sim.continuation import point_at
    from validation.branches import unchecked_symmetric_run
    scene, b = one_point
    run = unchecked_symmetric_run(scene, "newton", strain_max=0.15)
    lo, hi = run.left_symmetry
    assert lo >= b.pitchfork.value                  # symmetric as long as the symmetric state is stable
    assert run.first_drop[0] < b.fold_stable.value <= run.first_drop[1]
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    _, _, _, mirror, br = symmetric_branch(scene, packing, strain_max=lo + 0.005,
                                           eigenvalues=False)
    sysm = mirror.system(packing, br.points[0].x)
    saddles = [s for s in run.steps if b.pitchfork.value < s[0] <= lo]
    assert saddles
    for strain, energy, asym in saddles:
        z = point_at(sysm, br, strain, tol=RESIDUAL_TOL)
        assert abs(packing.energy_piston(mirror.to_x(z), strain)[0] - energy) < 1e-9


def test_perfect_lattice_pitchfork_lies_in_its_bisected_bracket():
    """The perfect lattice's symmetric branch is crossed in one long continuation step; the
    pitchfork is refined on the branch before it is located, so it lands in the bracket."""
    scene = named_scene("perfect", m=8)
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    _, pf, _, _, _ = symmetric_branch(scene, packing, strain_max=0.05, eigenvalues=False)
    lo, hi = analyse_scene(scene, cache_dir=None,
                           events=("symmetry_break",)).eps_symmetry_break.bracket
    assert lo < pf.value <= hi and pf.residual < 1e-10


def test_a_small_hysteresis_loop_is_passed_and_a_terminal_fold_ends_the_branch():
    """U'(x; p) = x^3 - 3 c^2 x - (p - p0): the branch p = p0 + x^3 - 3 c^2 x folds at
    x = -c (p0 + 2 c^3) and back at x = c (p0 - 2 c^3), stable again after: a loop, no end.
    With U'(x; p) = x^2 - (p0 - p) the fold at p0 ends the branch of minima."""
    import numpy as np
    import scipy.sparse as sp

    from sim.continuation import System, continue_branch
    from validation.branches import FOLD_WINDOW, branch_end
    c, p0 = 0.1, 0.5
    loop = System(lambda x, p: np.array([x[0] ** 3 - 3 * c * c * x[0] - (p - p0)]),
                  lambda x, p: sp.csr_matrix([[3 * x[0] ** 2 - 3 * c * c]]),
                  lambda x, p: np.array([-1.0]))
    x0 = np.array([-0.5])
    br = continue_branch(loop, x0, p0 + x0[0] ** 3 - 3 * c * c * x0[0], ds=0.02, p_max=1.0,
                         max_folds=4, fold_window=FOLD_WINDOW)
    assert [round(f.p, 9) for f in br.folds] == [round(p0 + 2 * c ** 3, 9), round(p0 - 2 * c ** 3, 9)]
    assert branch_end(br) is None and br.points[-1].n_negative == 0
    end = System(lambda x, p: np.array([x[0] ** 2 - (p0 - p)]),
                 lambda x, p: sp.csr_matrix([[2 * x[0]]]), lambda x, p: np.array([1.0]))
    br = continue_branch(end, np.array([0.5]), p0 - 0.25, ds=0.02, max_folds=4,
                         fold_window=FOLD_WINDOW)
    assert branch_end(br) == 0 and abs(br.folds[0].p - p0) < 1e-12
