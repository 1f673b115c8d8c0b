"""Peers on the identical scene: LAMMPS and JAX-MD timed beside the suite and checked to reach
the same minima.

The scene is the sweep benchmark's (:func:`validation.bench.suite.sweep.sweep_scene`: one-point vacancy,
m = 20, n = 19, 0 to 10 % in pushes of 0.1 %). Every code starts from the suite's own jittered
lattice (:func:`sim.protocol.initial_state`, bit for bit), pushes with the same predictor (every y
scaled by H_new / H_old, the heights computed by ``Scene.height``) and relaxes to a max per-particle
force of ``ftol`` = the scene's tol_abs (1e-9 E R). The peers run in their own interpreter
(:mod:`validation.bench.peers.worker`, started as a subprocess with the request as JSON), because
JAX-MD and LAMMPS bring ~80 packages the suite does not need; the subprocess is pinned to one
thread (XLA_FLAGS, OMP_NUM_THREADS), as the suite's sweep runs on one core.

Which interpreter: the caller's (the command line's is report.paths.peers_python:
``$VACFRAC_PEERS_PYTHON``, else ``<repo>/.venv-peers/bin/python`` (``make peers``), else this
interpreter). A peer that
is not importable there is reported with ``status = "missing"`` and the install hint
(``vacfrac bench`` asks :func:`unavailable` first and refuses before any work instead); nothing
here is needed by the test suite.

Definitions (per peer run, i.e. per peer and min_style)

rel_diff_k
    |U_peer,k - U_suite,k| / |U_suite,k| at push k, U the energy each code reports for its own
    relaxed state (the LAMMPS energy includes its tabulation error, measured separately);
    ``exact_rel_diff_k`` the same with U_peer replaced by the suite's force field at the peer's
    positions (tabulation error removed).
agree
    rel_diff_k <= AGREE_REL (1e-9).
first_disagreement
    the first push k with rel_diff_k > AGREE_REL; ``split`` the first push from which every later
    push disagrees (the peer left on another branch); ``disagreeing_runs`` every maximal run of
    disagreeing pushes, with the lowest Hessian eigenvalue (sim.linalg.factor) of the peer's state at its
    first push (negative: the peer sits on a saddle, which the suite left) and whether the suite
    escaped a saddle there.
ratio_to_suite
    the peer's median wall time of the whole sweep over the suite's (validation.bench.suite.sweep.
    time_sweep of the same scene, in the same run, the suite's default minimizer). With repeats,
    the suite is timed both before and after the peers (``wall_s_all_before``,
    ``wall_s_all_after``) and its median is over both sets: this shared machine's speed drifts by
    up to 1.5x over minutes, and the peers run in between.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import statistics
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.contact import Law
from sim.protocol import initial_state, run

from . import worker
from .compare import AGREE_REL, check_state_errors, compare_run
from ..machine import header
from ..records import PeersResult
from ..suite.sweep import sweep_scene, time_sweep

PEERS = worker.PEERS
INSTALL_HINT = worker.INSTALL_HINT
#: Pushes whose suite minima are sent to the peers to measure their energy/force error there.
CHECK_STEPS = (1, 2, 5, 10, 15, 20, 22, 23, 25, 30, 40, 50, 60, 66, 70, 80, 90, 100)
#: LAMMPS pair and wall table lengths (pair_style table spline N, fix wall/table spline N): the
#: pair force error measured by pair_write is 2.4e-10 at N = 1e5 and 8e-12 at 3e5 (ftol 1e-9).
TABLE_N = 300_000
#: the folder that holds the validation package, on the worker's path (it runs as its module)
SOURCE_ROOT = Path(__file__).resolve().parents[3]


def _missing(peer, why):
    return dict(status="missing", error=why, install=INSTALL_HINT[peer])


#: LAMMPS FIRE time steps tried (lj units, unit masses), CG line searches (None: LAMMPS's
#: default, quadratic) and JAX-MD dt_start values (dt_max = 4 dt_start, its default ratio)
LAMMPS_TIMESTEPS = (0.05, 0.1, 0.2, 0.5)
CG_LINES = ("forcezero", None)
JAX_DT_STARTS = (0.05, 0.1, 0.2, 0.5)


@dataclass(frozen=True)
class PeerGrid:
    """The peers' settings a benchmark scans, each peer timed at its best: LAMMPS's minimizers
    ``min_styles`` ("fire", "cg"), ``pair_styles`` ("table", "lepton") with ``table_n`` table
    points, FIRE at every time step of ``timesteps`` and CG with every line search of
    ``cg_lines``; JAX-MD's ``jax_pairs`` ("neighbor_list", "dense") and fire_descent at every
    dt_start of ``jax_dt_starts``; ``budget_s``: a setting's sweep that takes longer stops at that
    push and is reported so (None: no limit)."""
    min_styles: tuple = ("fire", "cg")
    pair_styles: tuple = ("table",)
    table_n: int = TABLE_N
    jax_pairs: tuple = ("neighbor_list",)
    timesteps: tuple = LAMMPS_TIMESTEPS
    cg_lines: tuple = CG_LINES
    jax_dt_starts: tuple = JAX_DT_STARTS
    budget_s: float | None = None


def default_settings(scene, repeat=3, grid: PeerGrid = PeerGrid()) -> dict:
    """The peers' settings for ``scene`` over the :class:`PeerGrid` ``grid``, each peer at its
    best: its tol_abs as ftol; LAMMPS FIRE at every time step and CG with every line search of
    the grid; JAX-MD's fire_descent at every dt_start (dt_max = 4 dt_start, its default ratio
    0.4 / 0.1; the suite's own dt0 = 0.1 sqrt(m / k0) with dt_max = 10 dt0 did not survive:
    no convergence in 2e5 steps at 2.4 %, NaN at 2.5 %)."""
    law = Law.from_scene(scene)
    dt0 = 0.1 * math.sqrt(1.0 / (law.c_pp * scene.R ** (scene.alpha - 2.0)))
    runs = []
    for ms in grid.min_styles:
        if ms == "fire":
            runs += [dict(min_style="fire", timestep=float(dt)) for dt in grid.timesteps]
        else:
            runs += [dict(min_style=ms, timestep=float(dt0), line=ln) for ln in grid.cg_lines]
    # JAX-MD's cell list needs no N^2 distance matrix; below ~2000 particles the dense build is faster
    dense_build = scene.n_particles < 2000
    return dict(
        ftol=float(scene.tol_abs), repeat=int(repeat),
        lammps=dict(pair_styles=list(grid.pair_styles), min_styles=list(grid.min_styles), runs=runs,
                    maxiter=100000, maxeval=1000000, timestep=float(dt0), skin=float(scene.skin),
                    pair_table_n=int(grid.table_n), pair_rlo=1.5 * scene.R, wall_table_n=int(grid.table_n),
                    wall_hlo=0.5 * scene.R, budget_s=grid.budget_s),
        jax=dict(max_steps=int(scene.max_iter), skin=float(scene.skin), budget_s=grid.budget_s,
                 neighbor_list=dict(disable_cell_list=dense_build, capacity_multiplier=1.25),
                 variants=[dict(dt_start=float(dt), dt_max=4.0 * float(dt), pairs=p,
                                note="JAX-MD's default time steps" if dt == 0.1 else "")
                           for p in grid.jax_pairs for dt in grid.jax_dt_starts]),
    )


def build_request(peer, scene, settings, check_states=(), n_push=None) -> dict:
    """The JSON request for :mod:`validation.bench.peers.worker`: the scene's numbers, the piston heights
    H_0..H_K (``Scene.height``; K = n_push, default the whole sweep), the suite's start
    coordinates and the check states."""
    law = Law.from_scene(scene)
    if n_push is None:
        n_push = int(round(scene.strain_max / scene.strain_step))
    heights = [scene.height(k * scene.strain_step) for k in range(n_push + 1)]
    return dict(peer=peer,
                scene=dict(R=scene.R, alpha=scene.alpha, c_pp=law.c_pp, c_pw=law.c_pw, W=scene.W,
                           H0=scene.H0, heights=heights, n_particles=scene.n_particles),
                pos0=initial_state(scene).pos_n2.tolist(), check_states=list(check_states),
                settings=settings)


def _is_interpreter(python) -> bool:
    return (os.path.isfile(python) and os.access(python, os.X_OK)) or shutil.which(python) is not None


def _worker_env(python) -> tuple[dict, str]:
    """The peers' worker's environment for ``python`` and the lib/ folder it adds."""
    env = dict(os.environ)
    lib = str(Path(python).parent.parent / "lib")  # a venv's lib/ (mpich's libmpi.so.12)
    env["LD_LIBRARY_PATH"] = lib + (os.pathsep + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env["XLA_FLAGS"] = (env.get("XLA_FLAGS", "") + " --xla_cpu_multi_thread_eigen=false "
                        "intra_op_parallelism_threads=1").strip()
    env["OMP_NUM_THREADS"] = "1"
    env.setdefault("JAX_PLATFORMS", "cpu")
    # the worker runs as a module of this source's validation.bench.peers package
    env["PYTHONPATH"] = str(SOURCE_ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env, lib


def unavailable(peers, python: str, timeout=300) -> dict:
    """peer -> why it cannot run in the interpreter ``python``, for those of
    ``peers`` that cannot ({} when all can): the peers' worker imports each peer and answers
    (``peer_worker --probe``, a few seconds). Asked before any work, so that a benchmark with
    a peer missing refuses instead of writing a result without it."""
    if not _is_interpreter(python):
        return {p: f"no interpreter at {python}" for p in peers}
    env, _ = _worker_env(python)
    try:
        proc = subprocess.run([python, "-m", worker.__name__, "--probe"], capture_output=True,
                              text=True, env=env, timeout=timeout)
        found = json.loads(proc.stdout.strip().splitlines()[-1]) if proc.returncode == 0 else None
    except (OSError, subprocess.TimeoutExpired, ValueError, IndexError):
        found = None
    if not isinstance(found, dict):
        return {p: f"the peers' worker does not run in {python}" for p in peers}
    return {p: str(found.get(p, "not known to the worker")) for p in peers if found.get(p, "") is not None}


def run_worker(req, python: str, progress=None, timeout=3600) -> dict:
    """Run one peer in the interpreter ``python``; returns its result dict, or
    status "missing" (no such interpreter, or the peer is not importable there) / "error"."""
    say = progress or (lambda msg: None)
    peer = req["peer"]
    if not _is_interpreter(python):
        return _missing(peer, f"no interpreter at {python}")
    env, lib = _worker_env(python)
    with tempfile.TemporaryDirectory(prefix="vacfrac-peers-") as d:
        rq, rs = Path(d) / "request.json", Path(d) / "result.json"
        rq.write_text(json.dumps(req))
        t0 = time.perf_counter()
        proc = subprocess.Popen([python, "-m", worker.__name__, str(rq), str(rs)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
        tail = []
        for line in proc.stderr:
            line = line.rstrip()
            if "FutureWarning" in line or line.startswith("  warnings.warn"):
                continue
            tail = (tail + [line])[-30:]
            say(f"  [{peer}] {line}")
        rc = proc.wait(timeout=timeout)
        wall = time.perf_counter() - t0
        if rc != 0 or not rs.exists():
            return dict(status="error", error=f"peer worker exited with {rc}", stderr_tail=tail,
                        python=python)
        out = json.loads(rs.read_text())
    out["worker_wall_s"] = float(wall)
    out["worker_env"] = dict(XLA_FLAGS=env["XLA_FLAGS"], OMP_NUM_THREADS="1",
                             LD_LIBRARY_PATH_added=lib)
    return out


def fastest_converging(rows):
    """The row of the fastest peer setting (median wall time) whose every push converged, or None."""
    ok = [r for r in rows if r.get("status") == "ok" and r.get("all_converged")]
    return min(ok, key=lambda r: r["wall_s_median"]) if ok else None


def _nanmax(v):
    a = np.asarray(v, dtype=float)
    return float(np.nanmax(a)) if a.size and not np.all(np.isnan(a)) else None


# -- the benchmark -------------------------------------------------------------------------------
def peers_benchmark(repeat=3, peers=PEERS, *, m=None, strain_max=0.10, grid: PeerGrid = PeerGrid(),
                    python: str, progress=None) -> PeersResult:
    """``vacfrac bench peers``: the suite's sweep (time_sweep, ``repeat`` runs) and each peer's at
    every setting of ``grid`` (:func:`default_settings`), in one run, on the one-point scene of size ``m``
    (None: 20) from 0 to ``strain_max``; one :class:`~validation.bench.records.PeersResult`
    (header, suite, per peer: status, version, settings, tabulation error, and per run
    wall_s_median/min, repeats, force_evaluations, steps, agreement, ratio; ``fastest_peer`` the
    fastest setting whose every push converged)."""
    say = progress or (lambda msg: None)
    head = header()
    scene = sweep_scene("one-point", m, strain_max=strain_max)
    law = Law.from_scene(scene)
    suite, ref = _suite_sweep(scene, repeat, say)
    suite_steps, suite_frames = ref.steps, ref.frames
    n_push = len(suite_steps)
    check_steps = sorted({k for k in CHECK_STEPS if k <= n_push} | {n_push})
    checks = [dict(step=s.step, H=s.H, pos=f.pos_n2.tolist())
              for s, f in zip(suite_steps, suite_frames) if s.step in check_steps]
    settings = default_settings(scene, repeat, grid)
    out_peers = {}
    rows = []
    for peer in PEERS:
        if peer not in peers:
            continue
        say(f"{peer}: running in {python}")
        res = run_worker(build_request(peer, scene, settings, checks), python, say)
        entry = {k: v for k, v in res.items() if k not in ("runs", "check_states")}
        if res.get("status") != "ok":
            out_peers[peer] = entry
            rows.append(dict(peer=peer, label=peer, min_style="—", status=res.get("status"),
                             note=res.get("install") or res.get("error")))
            say(f"{peer}: {res.get('status')}: {res.get('error')}; install: {res.get('install', '-')}")
            continue
        entry["settings"] = settings["lammps" if peer == "lammps" else "jax"] | dict(ftol=settings["ftol"])
        entry["tabulation_error"] = check_state_errors(scene, law, checks, res.get("check_states"))
        if peer == "lammps":
            scan = res.get("table_scan") or {}
            entry["tabulation_error"]["table_pair_write_scan"] = scan
            tab = entry["tabulation_error"].get("table")
            if tab:
                entry["tabulation_error"]["below_tolerance"] = bool(
                    tab["force_abs_error_max"] < settings["ftol"]
                    and scan.get("pair_force_abs_error_max", math.inf) < settings["ftol"]
                    and tab["energy_rel_error_max"] < AGREE_REL)
        entry["runs"] = []
        for r in res["runs"]:
            if r.get("status") != "ok":
                entry["runs"].append(r)
                rows.append(dict(peer=peer, label=r["label"], min_style=r.get("min_style"),
                                 status=r.get("status"), note=r.get("error")))
                continue
            item, row = _peer_run(peer, r, scene, law, ref, suite, n_push)
            entry["runs"].append(item)
            rows.append(row)
            cmp_, ratio = item["agreement"], item["ratio_to_suite"]
            sp = cmp_["split"]
            say(f"{r['label']}: {item['wall_s_median']:.3f} s (x{ratio:.1f} the suite), "
                f"{item['force_evaluations']} force evaluations, agree on {cmp_['n_agree']}/{cmp_['n_steps']} "
                f"pushes, split at {None if sp is None else sp['strain']}")
        out_peers[peer] = entry
    if repeat > 0 and any(e.get("runs") for e in out_peers.values()):  # a peer ran
        _time_suite_again(scene, repeat, suite, out_peers, rows, say)
    fastest = fastest_converging(rows)
    return PeersResult.from_json(head | dict(
        benchmark="peers", scene=scene.to_dict(), scene_key=scene.key(), n_particles=scene.n_particles,
        m=scene.m, strain_max=scene.strain_max, budget_s=grid.budget_s,
        agree_rel=AGREE_REL, check_steps=check_steps, peers_python=python,
        suite=suite, peers=out_peers, rows=rows,
        fastest_peer=None if fastest is None else dict(label=fastest["label"],
                                                       wall_s_median=fastest["wall_s_median"],
                                                       ratio_to_suite=fastest["ratio_to_suite"]),
        definitions=__doc__[__doc__.index("Definitions"):].strip(),
    ))


def _suite_sweep(scene, repeat, say) -> tuple:
    """The suite's timing (a time_sweep result, with the reference run's energies, strains and
    minimum checks) and its reference run (positions kept) of ``scene``; ``repeat`` 0: one timed
    run, which is also the reference."""
    if repeat == 0:  # one timed run, which is also the reference (positions kept)
        say(f"suite: one timed sweep of {scene.name} m={scene.m} ({scene.minimizer})")
        suite, ref = time_sweep(scene.replace(observables=("positions",)), repeat=0,
                                progress=lambda m: say(f"  [suite] {m}"), keep_state=True)
    else:
        say(f"suite: reference sweep of {scene.name} m={scene.m} ({scene.minimizer}, "
            f"tol_abs {scene.tol_abs:g})")
        ref = run(scene.replace(observables=("positions",)))
        say("suite: timing")
        suite = time_sweep(scene, repeat=repeat, progress=lambda m: say(f"  [suite] {m}"))
    suite.update(energies=[s.energy for s in ref.steps], strains=[s.strain for s in ref.steps],
                 all_minima_verified=bool(all(s.is_minimum for s in ref.steps)),
                 saddle_escape_steps=[s.step for s in ref.steps if s.saddle_escapes])
    return suite, ref


def _peer_run(peer, r, scene, law, ref, suite, n_push) -> tuple:
    """One run ``r`` of ``peer`` whose status is ok, against the suite's reference run
    ``ref`` and timing ``suite``: its entry (the run without its steps, with the agreement and the
    ratio to the suite) and its table row."""
    cmp_ = compare_run(scene, law, r, ref.steps, ref.frames)
    ratio = r["wall_s_median"] / suite["wall_s_median"]  # final after the suite's 2nd timing
    item = {k: v for k, v in r.items() if k != "steps"}
    converged = bool(len(r["steps"]) == n_push and all(s["converged"] for s in r["steps"]))
    item.update(
        steps=len(r["steps"]), ratio_to_suite=float(ratio),
        all_converged=converged,
        n_unconverged=int(sum(not s["converged"] for s in r["steps"])),
        max_fmax=float(max(s["fmax"] for s in r["steps"])),
        energies=[s["energy"] for s in r["steps"]],
        iterations_per_step=[s["n_iter"] for s in r["steps"]],
        force_evaluations_per_step=[s["n_force_evals"] for s in r["steps"]],
        agreement=cmp_)
    fd, sp = cmp_["first_disagreement"], cmp_["split"]
    row = dict(
        peer=peer, label=r["label"], min_style=r["min_style"], status="ok",
        wall_s_median=item["wall_s_median"], wall_s_min=item["wall_s_min"],
        repeats=item["repeats"], force_evaluations=item["force_evaluations"],
        ratio_to_suite=item["ratio_to_suite"], all_converged=item["all_converged"],
        over_budget=bool(r.get("over_budget")), pushes_done=len(r["steps"]),
        rel_energy_deviation_max=_nanmax(cmp_["rel_diff"]),
        n_agree=cmp_["n_agree"], n_steps=cmp_["n_steps"],
        first_push_rel_diff=cmp_["first_push"]["rel_diff"],
        first_disagreement_strain=None if fd is None else fd["strain"],
        first_disagreement_rel_diff=None if fd is None else fd["rel_diff"],
        split_strain=None if sp is None else sp["strain"],
        split_rel_diff=None if sp is None else sp["rel_diff"],
        rel_diff_max_before_split=cmp_["rel_diff_max_before_split"],
        eps_vanish_peer=cmp_["eps_vanish_peer"])
    return item, row


def _time_suite_again(scene, repeat, suite, out_peers, rows, say) -> None:
    """Time the suite again after the peers, pool both timings into ``suite`` and update every
    ratio to the suite in ``out_peers`` and ``rows``."""
    say("suite: timing again, after the peers")
    _pool_suite_timing(suite, time_sweep(scene, repeat=repeat,
                                         progress=lambda m: say(f"  [suite] {m}")))
    for entry in out_peers.values():
        for item in entry.get("runs", []):
            if "ratio_to_suite" in item:
                item["ratio_to_suite"] = float(item["wall_s_median"] / suite["wall_s_median"])
    for row in rows:
        if "ratio_to_suite" in row:
            row["ratio_to_suite"] = float(row["wall_s_median"] / suite["wall_s_median"])


def _pool_suite_timing(suite, after) -> None:
    """Pool the suite's timed runs from before (``suite``) and after the peers (``after``, a
    time_sweep result) into ``suite``: every run kept, median and minimum over both, the repeats
    bit-identical only if both sets were and gave the same sweep."""
    before = list(suite["wall_s_all"])
    pooled = before + list(after["wall_s_all"])
    suite.update(wall_s_all_before=before, wall_s_all_after=list(after["wall_s_all"]),
                 wall_s_all=pooled, wall_s_median=float(statistics.median(pooled)),
                 wall_s_min=float(min(pooled)), repeat=len(pooled),
                 bit_identical_repeats=bool(suite["bit_identical_repeats"]
                                            and after["bit_identical_repeats"]
                                            and after["final_energy"] == suite["final_energy"]))
