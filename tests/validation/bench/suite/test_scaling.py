"""validation.bench.suite.scaling: the quasi-static push record (the single relaxation at 2 % as
the protocol performs it) is the protocol's own step, reuses its cached preparation and is
deterministic; Newton on the supernodal sparse path reaches the banded path's minimum."""
import numpy as np
import pytest

import sim.linalg.factor as nw
from sim.contact import Law
from sim.minimizers.minimize import relax
from sim.protocol import run
from sim.scene import named_scene
from dataclasses import replace

from validation.bench.records import SweepSet
from validation.bench.suite.scaling import compressed_start, quasi_static_push_record

from tests.reference import committed_bench


def test_push_record_is_the_protocols_step_and_reuses_its_preparation(tmp_path):
    r1 = quasi_static_push_record(8, strain=0.004, step=1e-3, cache_dir=tmp_path)
    assert r1["N"] == named_scene("one-point", m=8).n_particles
    assert r1["preparation"]["steps"] == 3 and not r1["preparation"]["cached"]
    assert r1["converged"] and r1["is_minimum"] and r1["preparation"]["all_minima"]
    # the same state as an uninterrupted sweep to 0.4 %
    ref = run(named_scene("one-point", m=8, strain_max=0.004, stop="strain_max"))
    assert r1["energy"] == ref.steps[-1].energy
    assert r1["strain"] == pytest.approx(0.004)
    r2 = quasi_static_push_record(8, strain=0.004, step=1e-3, cache_dir=tmp_path)
    assert r2["preparation"]["cached"]
    assert r2["energy"] == r1["energy"] and r2["n_iter"] == r1["n_iter"]
    assert r2["preparation"]["wall_s"] == r1["preparation"]["wall_s"]  # read, not recomputed
    assert r1["meets_target"] == (r1["wall_s"] < 30.0)
    re = r1["rearrangement"]  # m = 8 at 0.4 %: no row lost, nothing moves far
    assert re["rows_before"] == re["rows_after"] == re["rows_at_start"] == 7
    assert re["moved_over_half_R"] == 0 and 0.0 < re["max_move_R"] < 0.1
    assert re["energy_before_push"] == ref.steps[-2].energy


def test_push_record_refuses_a_push_without_a_relaxed_start():
    with pytest.raises(ValueError, match="strain / step"):
        quasi_static_push_record(8, strain=0.001, step=1e-3)


def test_newton_on_the_sparse_path_reaches_the_banded_minimum(monkeypatch):
    """The same relaxation with the Hessian factorized by CHOLMOD instead of LAPACK's banded
    Cholesky: the same minimum (energy to 1e-12 relative, positions to 1e-8 R)."""
    sc, pos, H = compressed_start(12, 0.03)
    law = Law.from_scene(sc)
    a = relax(pos, sc.W, H, law, tol_abs=1e-11)
    monkeypatch.setattr(nw, "BANDED_MAX_KD", -1)
    b = relax(pos, sc.W, H, law, tol_abs=1e-11)
    assert a.converged and b.converged
    assert abs(a.energy - b.energy) <= 1e-12 * abs(a.energy)
    assert np.max(np.abs(a.pos_n2 - b.pos_n2)) <= 1e-8


def test_push_record_is_reported(tmp_path):
    """Section 9 and `vacfrac bench scaling` state the push's time, its target and its sweep."""
    from report.cli.bench_tables import scaling_table
    from report.sections.peers import push_markdown
    r = quasi_static_push_record(8, strain=0.004, step=1e-3, cache_dir=tmp_path)
    text = "\n".join(push_markdown(r))
    assert f"N = {r['N']}" in text and "target 30 s: met" in text
    assert "0.3 %" in text  # where the sweep's pushes were
    assert "rows 7 → 7 (7 in the built lattice)" in text and "0 move more than R/2" in text
    d = replace(committed_bench("scaling"), rows=[], fits={}, big_relaxation=dict(
        N=1, strain=0.02, minimizer="fire", wall_s=1.0, n_iter=1, reason="tol_abs", target_s=30.0,
        meets_target=True, fmax=1e-10, fmax_initial=1.0), big_push=r)
    line = scaling_table(d).splitlines()[-1]
    assert line.startswith(f"N = {r['N']} push to 0.4 %") and "target < 30 s: met" in line


def test_sweep_section_states_the_target_and_whether_it_is_met():
    from report.sections.bench import SWEEP_TARGET_S, bench_markdown
    row = replace(committed_bench("sweep").runs["verify_blas_1"], wall_s_median=0.5 * SWEEP_TARGET_S,
                  all_minima=True, steps=100)

    def section(run):
        return "\n".join(bench_markdown({"sweep": SweepSet({"verify_blas_1": run})}))
    text = section(row)
    assert f"under {SWEEP_TARGET_S:g} s" in text and ": 0.045 s, met." in text
    assert "not met" in section(replace(row, wall_s_median=2 * SWEEP_TARGET_S))
    # fast but not every state a minimum: not met
    assert "not met" in section(replace(row, all_minima=False))


def test_a_sweep_timed_once_is_the_reference_run():
    """repeat = 0 (sizes where one sweep takes minutes): one timed run after the kernels warm up on
    a tiny scene, its state returned, the same numbers as an untimed run of the scene."""
    from sim.protocol import run
    from sim.scene import named_scene
    from validation.bench.suite.sweep import time_sweep
    sc = named_scene("one-point", m=6, strain_step=5e-3, strain_max=0.02,
                     observables=("positions",))
    out, state = time_sweep(sc, repeat=0, keep_state=True)
    assert out["repeat"] == 0 and len(out["wall_s_all"]) == 1 and out["warmup"] is False
    ref = run(sc)
    assert [s.energy for s in state.steps] == [s.energy for s in ref.steps]
    assert out["steps"] == len(ref.steps) and len(state.frames) == len(ref.frames)
    with pytest.raises(ValueError, match="repeat"):
        time_sweep(sc, repeat=-1)
