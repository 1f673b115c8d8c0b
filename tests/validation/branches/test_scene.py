"""validation.branches at m = 8 (the one-point vacancy in 7 rows: D2): the continuation's special
points against the bisection of the quasi-static protocol, the symmetric branch and its tines,
the diagram's closure (every Morse index change located; the protocol's minima on a tine), the
records' JSON, and refused input."""
import json
import math

import numpy as np
import pytest

from sim.equilibria import Packing
from sim.scene import named_scene
from sim.store.files import json_safe
from sim.symmetry import scene_group
from validation.analysis.scene import analyse_scene
from validation.branches import RESIDUAL_TOL, Branches, scene_branches
from validation.branches.checks import index_changes, unexplained
from validation.branches.diagram import diagram
from validation.branches.scene import branch_end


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
    assert b.pitchfork.error < 1e-9 and b.pitchfork.residual < 1e-10 and b.pitchfork.converged
    # the symmetric branch, a saddle past the pitchfork, ends in its own fold later
    assert b.fold_symmetric.value > b.fold_stable.value > b.pitchfork.value


def test_symmetric_branch_loses_stability_at_its_first_pitchfork(one_point):
    _, b = one_point
    (sym,) = [r for r in b.branches if r.symmetric]
    assert sym.symmetry == ("x-mirror", "y-mirror", "half-turn")
    pf = b.pitchfork.value
    before = [p for p in sym.points if p.strain < pf]
    after = [p for p in sym.points if pf < p.strain < pf + 0.02]
    assert before and after
    assert all(p.morse_index == 0 and p.lowest_eigenvalue > 0 for p in before)
    assert all(p.morse_index == 1 and p.lowest_eigenvalue < 0 for p in after)
    assert set(sym.points[0].blocks) == {"symmetric", "odd under x-mirror and half-turn",
                                         "odd under y-mirror and half-turn",
                                         "odd under x-mirror and y-mirror"}
    assert all(abs(p.order_parameter) < 1e-9 for p in sym.points)


def test_the_primary_pitchfork_is_classified_with_its_tines(one_point):
    """The vacancy's pitchfork breaks both mirrors (the half-turn is kept: the dislocations glide
    in opposite directions); subcritical: its tines leave towards lower strain, as the normal form
    says, and fold back at a contact switch into the stable branch that ends at fold_stable."""
    _, b = one_point
    k = next(i for i, p in enumerate(b.branch_points)
             if p.kind == "pitchfork" and p.value == b.pitchfork.value)
    p = b.branch_points[k]
    assert p.broken_symmetry == ("x-mirror", "y-mirror") and p.morse_index == (0, 1)
    assert p.criticality == "subcritical" and p.normal_form.agrees and p.tines == 2
    assert p.normal_form.cubic < 0 < p.normal_form.predicted_ratio * -1
    tines = [r for r in b.branches if r.from_point == k]
    assert sorted(r.tine for r in tines) == [-1, 1]
    for r in tines:
        assert r.symmetry == ("half-turn",)
        folds = sorted(f.value for f in r.folds)
        assert abs(folds[-1] - b.fold_stable.value) < 1e-9     # the stable tine ends at fold_stable
        assert folds[0] < p.value                               # the subcritical turn
    signs = {np.sign(r.points[5].order_parameter) for r in tines}
    assert signs == {-1.0, 1.0}
    assert 0.1 < p.localisation.participation_ratio < 0.9
    assert p.localisation.mean_distance < p.localisation.box_mean_distance


def test_every_index_change_is_a_located_point(one_point):
    _, b = one_point
    changes = index_changes(b)
    assert len(changes) >= 5 and not unexplained(b)
    kinds = {b.branch_points[c.point].kind for c in changes}
    assert {"fold", "pitchfork"} <= kinds


def test_protocol_minima_lie_on_a_tine_to_the_corrector_tolerance(one_point):
    _, b = one_point
    stable = [p.lowest_eigenvalue for r in b.branches if r.from_point is not None
              for p in r.points if p.morse_index == 0]
    assert b.closure is not None and b.closure < 100 * RESIDUAL_TOL / min(stable)


def test_tines_are_mirror_images():
    scene = named_scene("one-point", m=8)
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    group = scene_group(scene)
    dia = diagram(scene, packing, group, eps0=scene.strain_step, strain_max=0.2, ds=0.004,
                  tol=RESIDUAL_TOL, switch_max=0.09, depth=1)
    pf = dia.primary()
    plus, minus = [c for c in dia.branches if c.parent == (0, dia.symmetric.located.index(pf))]
    g = next(e for e in group.elements if e.name == pf.broken[0])
    for pt in plus.branch.points[::7]:
        x = plus.state(pt)
        near = min(minus.branch.points, key=lambda q: abs(q.p - pt.p) + np.max(np.abs(
            minus.state(q) - g.apply(x, pt.p))))
        assert abs(near.p - pt.p) < 1e-9 or np.max(np.abs(minus.state(near) - g.apply(x, pt.p))) < 1e-6
    fp = [f.p for f in plus.branch.folds]
    fm = [f.p for f in minus.branch.folds]
    assert np.allclose(sorted(fp), sorted(fm), atol=1e-10)


def test_json_keys_and_lossless_round_trip(one_point):
    _, b = one_point
    j = json_safe(b.to_json())
    for k in ("fold_stable", "pitchfork", "fold_symmetric"):
        assert set(j[k]) >= {"value", "error", "energy", "residual", "kind", "converged"}
    assert {"points", "symmetric", "from"} <= set(j["branches"][0])
    assert set(j["branches"][0]["points"][0]) >= {"strain", "energy", "piston_force",
                                                  "lowest_eigenvalue", "morse_index"}
    assert set(j["branch_points"][0]) >= {"value", "kind", "broken_symmetry", "criticality",
                                          "morse_index", "contact_switch", "localisation"}
    back = Branches.from_json(json.loads(json.dumps(j)))
    assert back == Branches.from_json(j) and back.to_json() == j
    assert back.pitchfork.kind == "pitchfork" and back.pitchfork.converged is True
    with pytest.raises(ValueError, match="unknown keys"):
        Branches.from_json(j | {"extra": 1})
    with pytest.raises(ValueError, match="missing keys"):
        Branches.from_json({k: v for k, v in j.items() if k != "fold_stable"})
    # a key added later (a field with a default) may be missing: files written before it
    assert Branches.from_json({k: v for k, v in j.items() if k != "closure_window"}) == \
        Branches.from_json(j | {"closure_window": None})


def test_bad_input_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="symmetric"):
        scene_branches(named_scene("three-point", m=8), symmetric=True)
    with pytest.raises(ValueError, match="ds"):
        scene_branches(named_scene("one-point", m=8), ds=0.0)
    with pytest.raises(ValueError, match="ds"):
        scene_branches(named_scene("one-point", m=8), ds=-1e-3)
    with pytest.raises(ValueError, match="strain_max"):
        scene_branches(named_scene("one-point", m=8), strain_max=0.95)
    with pytest.raises(ValueError, match="strain_max"):
        scene_branches(named_scene("one-point", m=8), strain_max=0.0)


def test_command_line_json_and_refusals(capsys):
    from report.cli import main
    assert main(["branches", "--scene", "one-point", "--m", "8", "--json", "--strain-max",
                 "0.2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"fold_stable", "pitchfork", "fold_symmetric", "folds", "branches",
                        "branch_points"}
    assert out["fold_symmetric"] is None            # beyond 20 % at m = 8
    assert 0.1335 < out["fold_stable"]["value"] < 0.1337
    assert all("from" in br for br in out["branches"])
    assert any(br["from"] is not None for br in out["branches"])
    for argv, word in ((["--ds", "0"], "--ds"), (["--strain-max", "0.95"], "--strain-max"),
                       (["--scene", "two-point", "--seed", "-1"], "seed")):
        assert main(["branches", "--m", "8", *argv]) == 2
        assert word in capsys.readouterr().err


def test_lowest_eigenvalue_vanishes_as_the_square_root_of_the_distance_to_the_fold(one_point):
    _, b = one_point
    sc = b.fold_scaling
    assert sc is not None and sc.n_points >= 4
    assert abs(sc.slope - 0.5) < 0.02 and sc.error < 0.01


def test_bifurcation_figures_draw_every_branch_and_point(one_point):
    from report.figures.branches import distinct_points, fig_bifurcation, fig_null_modes
    _, b = one_point
    fig = fig_bifurcation(b, marks={"bisected": (0.1335, 0.1337), "paper": 0.06})
    ax = fig.axes[0]
    styles = {line.get_linestyle() for line in ax.get_lines() if len(line.get_xdata()) > 1}
    assert {"-", "--"} <= styles
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert sum(1 for t in labels if "pitchfork" in t) >= 1
    assert len([t for t in labels if t[:1].isdigit()]) == len(distinct_points(b))
    assert sum(1 for t in labels if t.startswith("tines of")) >= 1
    # the zoom on the primary pitchfork's cluster: the subcritical turn (a fold just below it)
    zoom = fig.axes[4]
    lo, hi = zoom.get_xlim()
    assert lo < 100 * b.pitchfork.value < hi and hi - lo < 0.2 * 100 * b.fold_stable.value
    turn = [p.value for p in b.branch_points if p.kind == "fold" and p.value < b.pitchfork.value]
    assert turn and lo < 100 * max(turn) < hi
    modes = fig_null_modes(b)
    assert modes is not None and len([a for a in modes.axes if a.get_title()]) >= 2


def test_fold_benchmark_finds_the_fold_inside_the_bisection_bracket():
    from validation.bench.fold import fold_benchmark
    d = fold_benchmark("one-point", 8, repeat=1)
    assert d.fold_in_bracket
    assert d.continuation["error"] < 1e-9 and d.continuation["residual"] < 1e-10
    assert d.bisection["error"] <= 0.5e-4


def test_unchecked_newton_from_the_symmetric_start_leaves_after_the_pitchfork(one_point):
    """Without the minimum check, from the exactly symmetric start, the suite's Newton stays on
    the mirror-symmetric branch past the pitchfork (its states there are saddles of that branch:
    same energies as the continuation's) until round-off asymmetry grows, then falls to the
    stable branch and vanishes at its fold."""
    from validation.branches import unchecked_symmetric_run
    scene, b = one_point
    run = unchecked_symmetric_run(scene, "newton", strain_max=0.15)
    lo, hi = run.left_symmetry
    assert lo >= b.pitchfork.value                  # symmetric as long as the symmetric state is stable
    assert run.first_drop[0] < b.fold_stable.value <= run.first_drop[1]
    from sim.continuation import point_at
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    sym = diagram(scene, packing, scene_group(scene), eps0=scene.strain_step,
                  strain_max=lo + 0.005, ds=0.004, tol=RESIDUAL_TOL, depth=0).symmetric
    saddles = [s for s in run.steps if b.pitchfork.value < s[0] <= lo]
    assert saddles
    for strain, energy, _ in saddles:
        z = point_at(sym.system, sym.branch, strain, tol=RESIDUAL_TOL)
        assert abs(packing.energy_piston(sym.sym.to_x(z, strain), strain)[0] - energy) < 1e-9


def test_perfect_lattice_pitchfork_lies_in_its_bisected_bracket():
    """The perfect lattice's symmetric branch is crossed in one long continuation step; the
    pitchfork is refined on the branch before it is located, so it lands in the bracket."""
    scene = named_scene("perfect", m=8)
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    dia = diagram(scene, packing, scene_group(scene), eps0=scene.strain_step, strain_max=0.05,
                  ds=0.004, tol=RESIDUAL_TOL, depth=0)
    pf = dia.primary()
    lo, hi = analyse_scene(scene, cache_dir=None,
                           events=("symmetry_break",)).eps_symmetry_break.bracket
    assert lo < pf.p <= hi and pf.special.residual < 1e-10


def test_a_small_hysteresis_loop_is_passed_and_a_terminal_fold_ends_the_branch():
    """U'(x; p) = x^3 - 3 c^2 x - (p - p0): the branch p = p0 + x^3 - 3 c^2 x folds at
    x = -c (p0 + 2 c^3) and back at x = c (p0 - 2 c^3), stable again after: a loop, no end.
    With U'(x; p) = x^2 - (p0 - p) the fold at p0 ends the branch of minima."""
    import scipy.sparse as sp

    from sim.continuation import System, continue_branch
    from validation.branches.diagram import FOLD_WINDOW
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
    assert math.isfinite(br.folds[0].p)
