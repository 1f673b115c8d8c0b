"""FIRE through rearrangements against Newton alone (``vacfrac bench slide`` -> slide.json).

The same sweeps as the peers' comparison (``validation.bench.peers.sizes.SIZE_SWEEPS``: one-point,
m = 20 / 100 / 317, 0-10 / 0-3 / 0-1 %), each run with the suite's default (Newton alone) and with
``Scene.fire_through`` = ``tau`` (FIRE slides through the first indefinite Hessian of each
relaxation down to a max force tau, Newton finishes, every minimum verified), alternately in one
process after a warm-up, so the machine's drift falls on both.

Definitions

speedup
    the default sweep's median wall time over the fire_through sweep's (same run).
agreement
    per push |U_slide - U_default| / |U_default|; ``pushes_apart``: pushes above AGREE_REL
    (1e-9, as the peers' comparison), ``slide_lower``: of those, where fire_through's minimum is
    the lower one. After an instability the minimum a relaxation reaches depends on its path:
    FIRE is inertial, Newton's steps descend; both are certified minima.
ratio_*
    against the fastest converging peer setting of that sweep's committed peers file: its time
    (``peer["wall_s"]``) over this run's suite time (``ratio_default``, ``ratio_slide``; the
    peer was timed in another run), and ``ratio_slide_in_peers_run`` = the peers file's own
    ratio (suite and peer in one run) times ``speedup``.
peer_in_run, ratio_*_in_run
    (the default of ``vacfrac bench slide``): that same fastest setting (a
    LAMMPS one) timed again in this run, between the suite's two halves (``repeat`` pairs of
    sweeps before it and ``repeat`` after, the medians over all), and its median over each
    kind's median (``ratio_default_in_run``, ``ratio_slide_in_run``): the suite's two settings and
    the peer at its best on the same scene, start, pushes and tolerance, in one run.
"""
from __future__ import annotations

import statistics
import time

from sim.protocol import run

from .costs import peers_file_row
from ..machine import header
from .benchmark import PeerGrid, build_request, default_settings, run_worker
from .compare import AGREE_REL
from ..records import SlideResult
from .sizes import SIZE_SWEEPS
from ..suite.sweep import sweep_scene, warm_up, warm_up_kernels

#: fire_through's max force (units of the force unit): where the slides of the comparison sweeps
#: were measured to end in a convex basin (1e-5 stopped some before the slide began)
SLIDE_TAU = 1e-7


def _timed(scene):
    t0 = time.perf_counter()
    state = run(scene)
    return time.perf_counter() - t0, state


def lammps_settings(scene, setting, repeat) -> dict | None:
    """:func:`validation.bench.peers.benchmark.default_settings` of ``scene`` narrowed to the one LAMMPS
    setting ``setting`` (a peers file's run record: peer, pair_style, min_style, timestep, line;
    as :func:`validation.bench.peers.costs.peer_row` gives it), or None when it is not a LAMMPS one."""
    if not setting or setting.get("peer") != "lammps":
        return None
    ms = setting["min_style"]
    kw = (dict(timesteps=(setting["timestep"],)) if ms == "fire" else
          dict(cg_lines=(setting.get("line"),)))
    return default_settings(scene, repeat, PeerGrid(min_styles=(ms,), pair_styles=(setting["pair_style"],),
                                                    **kw))


def peer_in_run(scene, label, setting, repeat, python: str, progress=None) -> dict | None:
    """The peers file's setting ``label`` (run record ``setting``) on ``scene``'s sweep,
    ``repeat`` timed runs (0: one, as ``vacfrac bench peers --repeat 0``), through the peers'
    worker (validation.bench.peers.benchmark): label, status, wall_s_median, repeats, force_evaluations,
    all_converged, per_push_s (each push's median wall time over the timed runs) and
    per_push_force_evaluations (of the logged run); None when it is not a LAMMPS setting."""
    settings = lammps_settings(scene, setting, repeat)
    if settings is None:
        return None
    res = run_worker(build_request("lammps", scene, settings), python, progress)
    if res.get("status") != "ok" or not res.get("runs") or res["runs"][0].get("status") != "ok":
        return dict(label=label, status=res.get("status", "error"), note=res.get("error"))
    r = res["runs"][0]
    n_push = int(round(scene.strain_max / scene.strain_step))
    return dict(label=r["label"], status="ok", wall_s_median=float(r["wall_s_median"]),
                repeats=r.get("repeats"), force_evaluations=r["force_evaluations"],
                all_converged=bool(len(r["steps"]) == n_push
                                   and all(st["converged"] for st in r["steps"])),
                per_push_s=r.get("per_push_s"),
                per_push_force_evaluations=[int(st["n_force_evals"]) for st in r["steps"]])


def slide_row(m, strain_max, tau=SLIDE_TAU, repeat=1, progress=None, peer=None,
              peer_repeat=0, python=None) -> dict:
    """Both sweeps of size ``m`` to ``strain_max``, ``repeat`` times each, alternating (default
    first); with ``peer`` (a peers file's fastest setting, :func:`validation.bench.peers.costs.peer_row`)
    that setting, if a LAMMPS one, is timed between them and the same number of alternating pairs
    after it, in the interpreter ``python``. Returns the row of slide.json (module docstring)."""
    say = progress or (lambda msg: None)
    base = sweep_scene("one-point", m, strain_max=strain_max)
    slid = base.replace(fire_through=tau)
    walls = {"default": [], "slide": []}
    states = {}
    in_run = None

    def pairs(k0):
        for k in range(k0, k0 + repeat):
            for name, sc in (("default", base), ("slide", slid)):
                w, st = _timed(sc)
                walls[name].append(w)
                states.setdefault(name, st)
                say(f"m={m} {name} run {k + 1}: {w:.2f} s")
    pairs(0)
    if peer is not None:
        say(f"m={m}: {peer['label']} in this run")
        in_run = peer_in_run(base, peer["label"], peer.get("setting"), peer_repeat, python=python,
                             progress=say)
        if in_run is not None:
            pairs(repeat)
    a, b = states["default"].steps, states["slide"].steps
    rel = [abs(y.energy - x.energy) / abs(x.energy) for x, y in zip(a, b)]
    apart = [i for i, r in enumerate(rel) if r > AGREE_REL]
    med = {k: statistics.median(v) for k, v in walls.items()}
    extra = {}
    if in_run is not None:
        extra = dict(peer_in_run=in_run)
        if in_run.get("status") == "ok" and in_run["all_converged"]:
            extra.update(ratio_default_in_run=in_run["wall_s_median"] / med["default"],
                         ratio_slide_in_run=in_run["wall_s_median"] / med["slide"])
    return extra | dict(m=base.m, N=base.n_particles, strain_max=strain_max, pushes=len(a), tau=tau,
                repeat=len(walls["default"]), wall_s_default=walls["default"], wall_s_slide=walls["slide"],
                median_default_s=med["default"], median_slide_s=med["slide"],
                speedup=med["default"] / med["slide"],
                per_push_default_s=[s.wall_s for s in a], per_push_slide_s=[s.wall_s for s in b],
                strains=[s.strain for s in a], rel_diff=rel, max_rel_diff=max(rel),
                pushes_apart=len(apart), slide_lower=sum(b[i].energy < a[i].energy for i in apart),
                all_minima_default=all(s.is_minimum for s in a),
                all_minima_slide=all(s.is_minimum for s in b),
                force_evaluations_default=sum(s.n_force_evals for s in a),
                force_evaluations_slide=sum(s.n_force_evals for s in b))


def with_peer(row: dict, peer: dict | None) -> dict:
    """``row`` with the fastest converging peer of its sweep and the ratios (module docstring)."""
    if peer is None:
        return row | dict(peer=None)
    in_run = peer["wall_s"] / peer["suite_wall_s"]
    return row | dict(peer=peer, ratio_default=peer["wall_s"] / row["median_default_s"],
                      ratio_slide=peer["wall_s"] / row["median_slide_s"],
                      ratio_slide_in_peers_run=in_run * row["speedup"])


def slide_benchmark(sweeps=SIZE_SWEEPS, tau=SLIDE_TAU, peers_dir=None, progress=None,
                    repeat_small=3, time_peer=True, python=None) -> SlideResult:
    """``vacfrac bench slide``: :func:`slide_row` of each (m, strain_max) of ``sweeps``
    (``repeat_small`` runs of each kind up to m = 100, one at larger m), with the fastest
    converging peer of the committed peers file of that sweep in ``peers_dir`` (None: none) and,
    with ``time_peer``, that setting timed again in this run (3 runs after a warm-up at
    m <= 20, 1 up to m = 100, its first and only run beyond, as ``vacfrac bench peers --repeat 0``;
    the suite's pairs then run before and after it), in the interpreter ``python``."""
    say = progress or (lambda msg: None)
    head = header()
    warm_up_kernels(say)
    warm_up(sweep_scene("one-point", 20, strain_max=0.10))
    rows = []
    for m, eps in sweeps:
        say(f"== slide: one-point m={m}, 0-{100 * eps:g} %, fire_through {tau:g}")
        peer = None if peers_dir is None else peers_file_row(peers_dir, m, eps)
        row = slide_row(m, eps, tau, repeat_small if m <= 100 else 1, say,
                        peer=peer if time_peer else None,
                        peer_repeat=3 if m <= 20 else (1 if m <= 100 else 0), python=python)
        rows.append(with_peer(row, peer))
    return SlideResult.from_json(head | dict(
        benchmark="slide", tau=tau, agree_rel=AGREE_REL, rows=rows,
        definitions=__doc__[__doc__.index("Definitions"):].strip()))
