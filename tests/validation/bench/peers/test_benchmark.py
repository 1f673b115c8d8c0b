"""The peers benchmark (validation.bench.peers.benchmark, validation.bench.peers.worker): the scene as the peers see it
equals sim's, a missing peer says so, and (slow, only where the peers are installed) one
relaxation of LAMMPS and of JAX-MD lands on the suite's minimum."""
import math
import sys

import numpy as np
import pytest

from sim.contact import contact_prefactors, pair_potential, wall_potential
from sim.evaluation import evaluate
from sim.contact import Law
from sim.neighbours import cell_list_pairs
from sim.protocol import advance, initial_state
from report.cli.bench_tables import peers_table
from report.paths import peers_python
from validation.bench.peers import law as pw
from validation.bench.peers import worker as peer_worker, benchmark as peers, sizes as peer_sizes

TRANSLATION_RTOL = 1e-12  # the peers' law is the same formula: only round-off may differ


def _scene():
    from validation.bench.suite.sweep import sweep_scene
    return sweep_scene("one-point")


def _random_configuration(seed=3, strain=0.03, shake=0.02):
    """The suite's jittered lattice compressed affinely by ``strain`` and shaken by up to
    ``shake`` R: overlaps of the order of those met in the sweep, walls in contact."""
    sc = _scene()
    rng = np.random.default_rng(seed)
    pos = initial_state(sc).pos_n2.copy()
    H = sc.height(strain)
    pos[:, 1] *= H / sc.H0
    pos += shake * rng.uniform(-1.0, 1.0, size=pos.shape)
    return sc, pos, H


def _sim_energy(sc, pos, H):
    law = Law.from_scene(sc)
    i_p, j_p = cell_list_pairs(pos, sc.W, H, 2.0 * sc.R + sc.skin)
    return evaluate(pos, i_p, j_p, sc.W, H, *law.args()).energy, law


@pytest.mark.parametrize("pair", ["table", "soft_sphere"])
def test_peer_energy_equals_sim(pair):
    sc, pos, H = _random_configuration()
    e_sim, law = _sim_energy(sc, pos, H)
    e_peer = pw.total_energy(pos, sc.W, H, law.c_pp, law.c_pw, sc.R, sc.alpha, pair=pair)
    # many real contacts, with the walls too
    assert e_sim > 0.05 and pw.walls_energy(pos, sc.W, H, law.c_pw, sc.R, sc.alpha) > 1e-3
    assert abs(e_peer - e_sim) <= TRANSLATION_RTOL * e_sim


def test_soft_sphere_parameters_give_hertz():
    c_pp, _ = contact_prefactors()
    sigma, eps = pw.soft_sphere_params(c_pp, 1.0, 2.5)
    r = np.linspace(1.5, 2.2, 57)
    want = np.array([pair_potential(x, 1.0, 2.5, c_pp)[0] for x in r])
    got = pw.soft_sphere(r, sigma, eps, 2.5)
    np.testing.assert_allclose(got, want, rtol=TRANSLATION_RTOL, atol=0.0)


def _rows(text):
    return np.array([[float(v) for v in line.split()[1:]] for line in text.splitlines()
                     if line[:1].isdigit()])


def test_lammps_tables_hold_sims_law():
    c_pp, c_pw = contact_prefactors()
    t = _rows(pw.pair_table_text(2001, 1.5, c_pp, 1.0, 2.5))
    assert len(t) == 2001 and t[0, 0] == 1.5 and t[-1, 0] == 2.0
    # the nodes are where LAMMPS puts them (RSQ spacing), the values sim's V_pp and -V_pp'
    np.testing.assert_array_equal(t[:, 0], pw.pair_table_nodes(2001, 1.5, 1.0))
    want = np.array([pair_potential(r, 1.0, 2.5, c_pp)[:2] for r in t[:, 0]])
    np.testing.assert_allclose(t[:, 1], want[:, 0], rtol=TRANSLATION_RTOL, atol=1e-300)
    np.testing.assert_allclose(t[:, 2], -want[:, 1], rtol=TRANSLATION_RTOL, atol=1e-300)
    w = _rows(pw.wall_table_text(1001, 0.5, c_pw, 1.0, 2.5))
    assert w[0, 0] == 0.5 and w[-1, 0] == 1.0
    want = np.array([wall_potential(h, 1.0, 2.5, c_pw)[:2] for h in w[:, 0]])
    np.testing.assert_allclose(w[:, 1], want[:, 0], rtol=TRANSLATION_RTOL, atol=1e-300)
    np.testing.assert_allclose(w[:, 2], -want[:, 1], rtol=TRANSLATION_RTOL, atol=1e-300)


def test_missing_interpreter_says_how_to_install():
    sc = _scene()
    req = peers.build_request("lammps", sc, peers.default_settings(sc, 1), n_push=1)
    res = peers.run_worker(req, python="/nonexistent/python-for-peers")
    assert res["status"] == "missing"
    assert "make peers" in res["install"] and "pip install -e '.[peers]'" in res["install"]


@pytest.mark.parametrize("peer,module", [("lammps", "lammps"), ("jax-md", "jax")])
def test_missing_peer_module_is_reported(monkeypatch, peer, module):
    monkeypatch.setitem(sys.modules, module, None)  # import fails as if not installed
    sc = _scene()
    req = peers.build_request(peer, sc, peers.default_settings(sc, 1), n_push=1)
    res = peer_worker.RUNNERS[peer](req, lambda msg: None)
    assert res["status"] == "missing"
    assert module in res["error"] and res["install"] == peers.INSTALL_HINT[peer]


def test_benchmark_with_missing_peers_renders(monkeypatch):
    monkeypatch.setattr(peers, "CHECK_STEPS", ())
    d = peers.peers_benchmark(repeat=1, python="/nonexistent/python-for-peers")
    assert d.benchmark == "peers" and d.suite["steps"] == 100
    assert [r["status"] for r in d.rows] == ["missing", "missing"]
    assert all(d.peers[p]["status"] == "missing" for p in peers.PEERS)
    assert d.fastest_peer is None
    from report.sections.bench import bench_markdown
    md = "\n".join(bench_markdown({"peers": d}))
    assert "Peers on the identical scene" in md and md.count("| missing |") == 2
    assert "missing" in peers_table(d)


def test_peers_are_tried_at_every_setting():
    """Each peer at its best: LAMMPS FIRE at every time step, CG with forcezero and the default
    line search, JAX-MD at every dt_start; the fastest setting is chosen among converged ones."""
    from validation.bench.peers.run_lammps import lammps_settings, setting_label
    st = peers.default_settings(_scene(), 1)
    labels = [setting_label(s) for s in lammps_settings(st["lammps"])]
    assert labels == [f"fire dt={dt:g}" for dt in peers.LAMMPS_TIMESTEPS] + ["cg line=forcezero", "cg"]
    assert [v["dt_start"] for v in st["jax"]["variants"]] == list(peers.JAX_DT_STARTS)
    assert all(v["dt_max"] == 4 * v["dt_start"] for v in st["jax"]["variants"])
    # the old form (one run per min_style at one time step) still reads
    old = dict(st["lammps"], runs=None)
    assert [setting_label(s) for s in lammps_settings(old)] == ["fire dt=" + format(st["lammps"]["timestep"], "g"), "cg"]
    rows = [dict(status="ok", label="a", wall_s_median=1.0, all_converged=False),
            dict(status="ok", label="b", wall_s_median=2.0, all_converged=True),
            dict(status="ok", label="c", wall_s_median=3.0, all_converged=True),
            dict(status="missing", label="d")]
    assert peers.fastest_converging(rows)["label"] == "b"
    assert peers.fastest_converging(rows[:1]) is None


def test_peer_scene_size_and_sweep():
    sc = peers.sweep_scene("one-point", 30, strain_max=0.03)
    req = peers.build_request("lammps", sc, peers.default_settings(sc, 1))
    assert sc.m == 30 and len(req["scene"]["heights"]) == 31
    assert req["settings"]["jax"]["neighbor_list"]["disable_cell_list"] is True  # 845 particles


def _one_push(peer):
    """The first push 0 -> 0.1 % by the peer (FIRE) and by the suite, from the same start."""
    sc = _scene()
    dt0 = peers.default_settings(sc, 1)["lammps"]["timestep"]  # the suite's FIRE time step
    st = peers.default_settings(sc, 1, peers.PeerGrid(min_styles=("fire",), timesteps=(dt0,),
                                                   jax_dt_starts=(0.1,)))
    suite = advance(sc, initial_state(sc))
    check = [dict(step=1, H=suite.steps[0].H, pos=suite.pos_n2.tolist())]
    res = peers.run_worker(peers.build_request(peer, sc, st, check, n_push=1), peers_python())
    if res.get("status") == "missing":
        pytest.skip(f"{peer} not installed ({res.get('error')}): {res.get('install')}")
    assert res["status"] == "ok", res
    return sc, suite, res


@pytest.mark.slow
@pytest.mark.parametrize("peer", peers.PEERS)
def test_one_relaxation_agrees_with_suite(peer):
    sc, suite, res = _one_push(peer)
    e_suite = suite.steps[0].energy
    (run,) = res["runs"]
    assert run["status"] == "ok" and run["steps"][0]["converged"]
    assert abs(run["steps"][0]["energy"] - e_suite) <= peers.AGREE_REL * e_suite
    # the peer's force field at the suite's minimum: the same energy to round-off (the LAMMPS
    # table: to its measured tabulation error)
    (chk,) = res["check_states"].values()
    assert math.isclose(chk[0]["energy"], e_suite, rel_tol=1e-12 if peer == "jax-md" else 1e-10)


def test_size_summary_ratios_and_exponents():
    """Two sizes whose per-push costs grow as N^2 (suite) and N^1.5 (peer): the exponents come
    back, the ratio and whether it meets the 10x target per size."""
    from dataclasses import replace

    from tests.reference import committed_bench
    base = committed_bench("peers")

    def rec(m, n, pushes, suite_s, peer_s):
        return replace(base, scene=dict(m=m, strain_max=0.01 * pushes), n_particles=n,
                       suite=dict(steps=pushes, wall_s_median=suite_s),
                       fastest_peer=dict(label="lammps table fire dt=0.1", wall_s_median=peer_s),
                       machine=dict(load_average=[1.0, 1.0, 1.0]))
    d = peer_sizes.size_summary([rec(100, 10000, 30, 30 * 1e-8 * 1e8, 30 * 1e-6 * 1e6),
                            rec(20, 400, 100, 100 * 1e-8 * 1.6e5, 100 * 1e-6 * 8e3)])
    assert [r["m"] for r in d.rows] == [20, 100]
    assert math.isclose(d.fits["suite_per_push"]["exponent"], 2.0, rel_tol=1e-9)
    assert math.isclose(d.fits["peer_per_push"]["exponent"], 1.5, rel_tol=1e-9)
    r20, r100 = d.rows
    assert math.isclose(r20["ratio"], 8e-3 / 1.6e-3) and r20["met"] is False
    assert math.isclose(r100["ratio"], 1.0 / 1.0) and r100["met"] is False


def test_size_comparison_reads_the_size_sweeps_files(tmp_path):
    """``vacfrac bench sizes`` reads the peers file of each size sweep under the name ``vacfrac
    bench peers`` gives it, says which are missing, and writes peers-sizes.json with one row per
    file found (the committed main-scene comparison: its ratio as in peers.json)."""
    import json

    from report.cli import main
    from tests.reference import committed_bench
    assert peer_sizes.peers_file_name(20, 0.10) == "peers.json"
    assert peer_sizes.peers_file_name(100, 0.03) == "peers-m100-3pct.json"
    assert peer_sizes.peers_file_name(317, 0.01) == "peers-m317-1pct.json"
    assert main(["bench", "sizes", "--out", str(tmp_path)]) == 2  # nothing to compare: refused
    main_scene = committed_bench("peers")
    (tmp_path / "peers.json").write_text(json.dumps(main_scene.to_json()))
    assert main(["bench", "sizes", "--out", str(tmp_path)]) == 0
    d = json.loads((tmp_path / "peers-sizes.json").read_text())
    (row,) = d["rows"]
    assert row["m"] == 20 and math.isclose(
        row["ratio"], main_scene.fastest_peer["wall_s_median"] / main_scene.suite["wall_s_median"])
    assert d["fits"] == {}  # one size: no exponent


def test_section_9_shows_the_sizes_and_each_size_s_peers():
    """The size comparison renders as a table with each size's ratio, whether it meets the
    target, and the cost exponents; a peers file of another size gets its own table, named."""
    from report.sections.bench import bench_markdown
    from tests.reference import committed_bench
    sizes, big = committed_bench("peers-sizes"), committed_bench("peers-m100-3pct")
    md = "\n".join(bench_markdown({"peers-sizes": sizes, "peers-m100-3pct": big}))
    assert "### The peers across sizes (`peers-sizes.json`)" in md
    for r in sizes.rows:
        assert f"| {r['m']} | {r['N']} |" in md and f"{r['ratio']:.1f}x" in md
    for k, v in sizes.fits.items():
        assert f"N^{v['exponent']:.2f}" in md
    assert f"(`peers-m100-3pct.json`: m = {big.m}, N = {big.n_particles})" in md
    assert f"(0 to {100 * big.strain_max:g} %)" in md


def test_the_suite_timed_before_and_after_the_peers_is_pooled():
    """The suite's median over its runs before and after the peers (the machine drifts), each set
    kept; bit-identical only if both sets were and reached the same sweep."""
    suite = dict(wall_s_all=[0.10, 0.11, 0.30], wall_s_median=0.11, wall_s_min=0.10, repeat=3,
                 bit_identical_repeats=True, final_energy=1.5)
    after = dict(wall_s_all=[0.12, 0.13, 0.14], bit_identical_repeats=True, final_energy=1.5)
    peers._pool_suite_timing(suite, after)
    assert suite["wall_s_all_before"] == [0.10, 0.11, 0.30]
    assert suite["wall_s_all_after"] == [0.12, 0.13, 0.14]
    assert suite["wall_s_median"] == pytest.approx(0.125) and suite["wall_s_min"] == 0.10
    assert suite["repeat"] == 6 and suite["bit_identical_repeats"] is True
    other = dict(after, final_energy=1.25)
    peers._pool_suite_timing(suite, other)
    assert suite["bit_identical_repeats"] is False
