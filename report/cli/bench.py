"""``vacfrac bench``: benchmarks of the relaxer (measuring code in :mod:`validation.bench`).

    vacfrac bench sweep --scene NAME [--m M] [--minimizer M] [--tol-abs X] [--tol-rel T]
                        [--repeat K] [--no-verify] [--blas-threads K] [--json]
    vacfrac bench accuracy [--json] [--repeat K] [--out DIR]     -> DIR/accuracy.json
    vacfrac bench scaling  [--json] [--max-m M] [--out DIR]      -> DIR/scaling.json (N 1e2..1e6)
    vacfrac bench peers    [--json] [--repeat K] [--out DIR] [--peers P,..] [--lepton]
                           [--m M] [--strain-max E] [--budget S]
                                                                 -> DIR/peers.json (LAMMPS, JAX-MD
                                                                    at each of their settings;
                                                                    another size or sweep:
                                                                    peers-mM-Epct.json)
    vacfrac bench sizes    [--json] [--out DIR]                  -> DIR/peers-sizes.json: the peers
                                                                    files of m = 20, 100, 317
                                                                    side by side, the ratios and
                                                                    the cost exponent in N
    vacfrac bench costs    [--json] [--max-m M] [--out DIR]      -> DIR/costs.json: where the suite's
                                                                    sweep spends its time at
                                                                    m = 20, 100, 317
    vacfrac bench slide    [--json] [--max-m M] [--tau T] [--out DIR] -> DIR/slide.json: the same
                                                                    sweeps with FIRE through each
                                                                    rearrangement (fire_through)
                                                                    against Newton alone
    vacfrac bench fold     [--scene NAME] [--m M] [--repeat K] [--json]  -> the fold by continuation
                                                                    against the bisection
    vacfrac bench checkpoint [--json] [--out DIR]               -> DIR/checkpoint.json: the time
                                                                    and bytes of a checkpoint save
                                                                    at 2500 and 10000 pushes
    vacfrac bench all      [--out DIR]                           -> sweep.json, accuracy.json,
                                                                    scaling.json, peers.json,
                                                                    peers-sizes.json and a table

BLAS threads: sweep leaves them as loaded unless --blas-threads is given; accuracy and scaling
use 1 (Newton's small banded Cholesky calls are 5-200x slower with 2 OpenBLAS threads on a busy
2-core machine); all measures the sweep both ways. Every JSON records what was used.

DIR defaults to report/out/bench/ (``validation.paths.BENCH_DIR``, where the report reads them).
Progress goes to stderr; with --json, stdout holds exactly one JSON object.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from report.cli.inputs import integer, real, writable_folder
from report.cli.interrupts import starts_again

M_ARG = integer("particles per long row", 2)
REPEAT_ARG = integer("timed runs", 1)
#: the peers' sweeps may be timed once (0: the first, logged sweep is the timing; for sizes where
#: one sweep takes minutes)
PEER_REPEAT_ARG = integer("timed runs (0: time the first sweep)", 0)


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _out_dir(args) -> Path:
    """``--out``, or the folder the report reads the benchmarks from; refused (exit 2) when it
    is a file, lies under a file or cannot be written (each command asks first, before any work)."""
    from validation.paths import BENCH_DIR
    out = Path(args.out) if args.out is not None else BENCH_DIR
    writable_folder(out, "--out")
    return out


def _write(out_dir, name, record) -> Path:
    """``record`` (validation.bench.records) as ``out_dir/name``, its JSON with sorted keys."""
    from sim.store import atomic_write_text, json_safe
    path = Path(out_dir) / name
    atomic_write_text(path, json.dumps(json_safe(record.to_json()), indent=1, sort_keys=True) + "\n")
    _say(f"wrote {path}")
    return path


def _dump(record) -> None:
    from sim.store import json_safe
    print(json.dumps(json_safe(record.to_json()), indent=1, sort_keys=True))


def _emit(args, name, data, text) -> int:
    """Write the record ``data`` to args.out/name, then print it as JSON (--json) or as text(data)."""
    _write(_out_dir(args), name, data)
    if args.json:
        _dump(data)
    else:
        print(text(data))
    return 0


def _sweep(args, progress=_say):
    from validation.bench.sweep import sweep_benchmark
    tol_abs = "default" if args.tol_abs is None else args.tol_abs
    extra = {}
    if args.step_size is not None:
        extra["step_size"] = args.step_size
    if args.max_iter is not None:
        extra["max_iter"] = args.max_iter
    if args.allow_unconverged:
        extra["allow_unconverged"] = True
    return sweep_benchmark(args.scene, args.m, minimizer=args.minimizer, tol_abs=tol_abs,
                           tol_rel=args.tol_rel, verify=not args.no_verify, repeat=args.repeat,
                           blas=args.blas_threads, progress=progress, **extra)


def cmd_sweep(args) -> int:
    try:
        data = _sweep(args)
    except ValueError as exc:  # a ConvergenceError: one line and exit 1 (report.cli.inputs)
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        _dump(data)
    else:
        print(_sweep_line(data))
    return 0


def _sweep_line(d) -> str:
    return (f"{d.scene['name']} m={d.scene['m']} {d.minimizer} verify={d.verify} "
            f"blas threads={d.blas_threads_requested or 'as loaded'}: "
            f"median {d.wall_s_median:.3f} s (min {d.wall_s_min:.3f} s, {d.repeat} runs), "
            f"{d.steps} steps, {d.force_evaluations} force evaluations, "
            f"eps_vanish {d.eps_vanish}, final energy {d.final_energy:.10g}")


def cmd_accuracy(args) -> int:
    from validation.bench.accuracy import accuracy_benchmark
    _out_dir(args)
    data = accuracy_benchmark(repeat=args.repeat, blas=args.blas_threads, progress=_say)
    return _emit(args, "accuracy.json", data, accuracy_table)


def _default_cache():
    from validation.paths import DEFAULT_CACHE
    return DEFAULT_CACHE


def cmd_scaling(args) -> int:
    if args.cache_dir is None:
        args.cache_dir = _default_cache()
    _out_dir(args)
    writable_folder(args.cache_dir, "--cache-dir")
    from validation.bench.scaling import SCALING_MS, scaling_benchmark
    ms = tuple(m for m in SCALING_MS if m <= args.max_m)
    if len(ms) < 2:
        print(f"error: --max-m must be >= {SCALING_MS[1]} (the series needs two sizes of "
              f"{list(SCALING_MS)} to fit an exponent), got {args.max_m}", file=sys.stderr)
        return 2
    data = scaling_benchmark(ms, big_m=args.big_m, big_minimizer=args.big_minimizer,
                             big_max_iter=args.big_max_iter, blas=args.blas_threads,
                             push=not args.no_push, cache_dir=args.cache_dir, progress=_say)
    return _emit(args, "scaling.json", data, scaling_table)


def _peers(args, progress=_say):
    from validation.bench.peers import PEERS, peers_benchmark
    peers = tuple(p.strip() for p in args.peers.split(",") if p.strip()) if args.peers else PEERS
    unknown = sorted(set(peers) - set(PEERS))
    if unknown:
        raise ValueError(f"--peers: unknown peer(s) {unknown}; known: {list(PEERS)}")
    return peers_benchmark(repeat=args.repeat, peers=peers, m=args.m, strain_max=args.strain_max,
                           budget_s=args.budget,
                           pair_styles=("table", "lepton") if args.lepton else ("table",),
                           jax_pairs=("neighbor_list", "dense") if args.jax_dense else ("neighbor_list",),
                           progress=progress)


def cmd_peers(args) -> int:
    from validation.bench.sizes import peers_file_name
    from validation.bench.peers import peers_table
    _out_dir(args)
    try:
        data = _peers(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return _emit(args, peers_file_name(data.m, data.strain_max), data, peers_table)


def sizes_table(d) -> str:
    lines = [f"{'m':>4s} {'N':>7s} {'sweep':>7s} {'suite s':>9s} {'fastest peer':<28s} "
             f"{'peer s':>9s} {'ratio':>6s}  target {d.target_ratio:g}x"]
    for r in d.rows:
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.1f}"
        peer_s = "-" if r["peer_s"] is None else f"{r['peer_s']:.3f}"
        lines.append(f"{r['m']:4d} {r['N']:7d} {100 * r['strain_max']:5g} % {r['suite_s']:9.3f} "
                     f"{str(r['peer']):<28s} {peer_s:>9s} {ratio:>6s}  "
                     f"{'met' if r['met'] else 'not met'}")
    for k, f in d.fits.items():
        lines.append(f"cost per push ~ N^{f['exponent']:.2f} ({k}, N = {f['sizes']})")
    return "\n".join(lines)


def cmd_sizes(args) -> int:
    from validation.bench.sizes import size_summary_from
    out = _out_dir(args)
    data, missing = size_summary_from(out)
    if missing:
        _say(f"not in {out}: {', '.join(missing)} (vacfrac bench peers --m M --strain-max E)")
    if data is None:
        print(f"error: no peers file of the size sweeps in {out}", file=sys.stderr)
        return 1
    return _emit(args, "peers-sizes.json", data, sizes_table)


def accuracy_table(d) -> str:
    lines = [f"accuracy: {d.scene['name']} m={d.scene['m']} n={d.scene['n']}, "
             f"reference {d.reference['label']} (eps_vanish {d.reference['eps_vanish']})",
             f"{'setting':<32s} {'time s':>8s} {'min s':>7s} {'evals':>9s} {'max dE/E':>9s} "
             f"{'dE/E@fix':>9s} {'max dx':>9s} {'d eps_v':>8s}  pareto"]
    for e in d.entries:
        dv = e["eps_vanish_error"]
        fx = e["energy_rel_error_fixed_max"]
        lines.append(f"{e['label']:<32s} {e['wall_s_median']:8.3f} {e['wall_s_min']:7.3f} "
                     f"{e['force_evaluations']:9d} {e['energy_rel_error_max']:9.2e} "
                     f"{'-' if fx is None else f'{fx:9.2e}':>9s} {e['position_error_max']:9.2e} "
                     f"{'none' if dv is None else f'{dv:+.3f}':>8s}  "
                     f"{'*' if e['pareto'] else ''}{'' if e['all_converged'] else ' (unconverged)'}")
    return "\n".join(lines)


def scaling_table(d) -> str:
    lines = [f"{'N':>7s} {'force eval ms':>14s} {'cell list ms':>13s} "
             + " ".join(f"{'relax ' + mz + ' s':>14s}" for mz in ("fire", "newton"))]
    for r in d.rows:
        rel = " ".join(f"{r['relax'][mz]['wall_s']:14.3f}" if mz in r["relax"] else f"{'-':>14s}"
                       for mz in ("fire", "newton"))
        lines.append(f"{r['N']:7d} {r['force_eval_s'] * 1e3:14.4f} {r['cell_list_s'] * 1e3:13.4f} "
                     + rel)
    lines.append("log-log exponents: " + ", ".join(f"{k} {v['exponent']:.2f}" for k, v in d.fits.items()))
    b = d.big_relaxation
    lines.append(f"N = {b['N']} relaxation at {b['strain'] * 100:g} % ({b['minimizer']}): "
                 f"{b['wall_s']:.1f} s, {b['n_iter']} iterations, {b['reason']} "
                 f"(target < {b['target_s']:g} s: {'met' if b['meets_target'] else 'NOT met'}; "
                 f"max force {b['fmax']:.3g} from {b['fmax_initial']:.3g})")
    nf = b.get("newton_one_factorization")
    if nf:
        lines.append(f"  one Newton factorization at that N: {nf['wall_s']:.1f} s ({nf['kind']})")
    p = d.big_push
    if p:
        pr = p["preparation"]
        lines.append(f"N = {p['N']} push to {p['strain'] * 100:g} % (the protocol's relaxation, "
                     f"from the verified minimum at {(p['strain'] - p['strain_step']) * 100:g} %): "
                     f"{p['wall_s']:.1f} s, {p['n_iter']} iterations, {p['reason']}, minimum "
                     f"{p['is_minimum']} (target < {p['target_s']:g} s: "
                     f"{'met' if p['meets_target'] else 'NOT met'}); sweep to it "
                     f"{pr['wall_s_sum']:.0f} s, median push {pr['wall_s_median']:.1f} s")
    return "\n".join(lines)


def cmd_checkpoint(args) -> int:
    from validation.bench.checkpoint import checkpoint_benchmark, checkpoint_table
    _out_dir(args)
    return _emit(args, "checkpoint.json", checkpoint_benchmark(progress=_say), checkpoint_table)


def cmd_all(args) -> int:
    from validation.bench.accuracy import accuracy_benchmark
    from validation.bench.records import SweepSet
    from validation.bench.scaling import scaling_benchmark
    from validation.bench.sweep import sweep_benchmark
    out = _out_dir(args)
    sweeps = {}
    for blas in (1, None):
        for verify in (True, False):
            key = f"{'verify' if verify else 'no_verify'}_blas_{blas or 'default'}"
            _say(f"== sweep: one-point m=20, newton, verify={verify}, BLAS threads "
                 f"{blas or 'as loaded'}")
            sweeps[key] = sweep_benchmark("one-point", None, verify=verify, repeat=args.repeat,
                                          blas=blas, progress=_say)
    _write(out, "sweep.json", SweepSet(sweeps))
    _say("== accuracy")
    acc = accuracy_benchmark(repeat=args.repeat, progress=_say)
    _write(out, "accuracy.json", acc)
    _say("== scaling")
    sca = scaling_benchmark(cache_dir=_default_cache(), progress=_say)
    _write(out, "scaling.json", sca)
    _say("== peers (LAMMPS, JAX-MD; 'missing' where not installed: make peers)")
    from validation.bench.peers import peers_benchmark, peers_table
    prs = peers_benchmark(repeat=args.repeat, progress=_say)
    _write(out, "peers.json", prs)
    from validation.bench.sizes import size_summary_from
    sizes, _ = size_summary_from(out)  # the larger sizes from their committed runs (make bench-sizes)
    if sizes is not None:
        _write(out, "peers-sizes.json", sizes)
    print("sweep (main scene, 0-10 %):")
    for s in sweeps.values():
        print("  " + _sweep_line(s))
    print(accuracy_table(acc))
    print(scaling_table(sca))
    print(peers_table(prs))
    return 0


def cmd_costs(args) -> int:
    from validation.bench.costs import costs_benchmark, costs_table
    from validation.bench.sizes import SIZE_SWEEPS
    out = _out_dir(args)
    sweeps = tuple((m, eps) for m, eps in SIZE_SWEEPS if m <= args.max_m)
    data = costs_benchmark(sweeps, peers_dir=out, progress=_say)
    return _emit(args, "costs.json", data, costs_table)


def cmd_slide(args) -> int:
    from validation.bench.sizes import SIZE_SWEEPS
    from validation.bench.slide import slide_benchmark, slide_table
    out = _out_dir(args)
    sweeps = tuple((m, eps) for m, eps in SIZE_SWEEPS if m <= args.max_m)
    data = slide_benchmark(sweeps, tau=args.tau, peers_dir=out, progress=_say)
    return _emit(args, "slide.json", data, slide_table)


def cmd_fold(args) -> int:
    from validation.bench.fold import fold_benchmark, fold_line
    try:
        data = fold_benchmark(args.scene, args.m, repeat=args.repeat, progress=_say)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        _dump(data)
    else:
        print(fold_line(data))
    return 0


def _blas_arg(p, default):
    p.add_argument("--blas-threads", type=integer("BLAS threads", 1), default=default,
                   dest="blas_threads",
                   help="limit BLAS/LAPACK threads (threadpoolctl); "
                        + ("default: as loaded" if default is None else f"default {default}"))


def register(sub) -> None:
    """Add ``bench`` (with sub-subcommands sweep, accuracy, scaling, peers, all) to the vacfrac parser."""
    b = sub.add_parser("bench", help="benchmarks: sweep time, time against accuracy, scaling")
    bs = b.add_subparsers(dest="bench_command", required=True)
    again = starts_again()

    s = bs.add_parser("sweep", help="time one scene's quasi-static sweep (0 to 10 %%)")
    s.add_argument("--scene", default="one-point", help="a built-in case (default one-point)")
    s.add_argument("--m", type=M_ARG, default=None, help="size series: m per long row, n = m - 1")
    s.add_argument("--minimizer", choices=("newton", "fire", "sd"), default=None,
                   help="default: the Scene default (newton)")
    s.add_argument("--tol-abs", type=float, default=None, dest="tol_abs",
                   help="absolute max-force tolerance, E R (default: Scene's 1e-9, or none if "
                        "only --tol-rel is given)")
    s.add_argument("--tol-rel", type=float, default=None, dest="tol_rel",
                   help="relative tolerance tau in (0, 1) (the paper's)")
    s.add_argument("--step-size", type=float, default=None, dest="step_size",
                   help="steepest-descent step s, units R")
    s.add_argument("--max-iter", type=integer("iterations", 1), default=None, dest="max_iter")
    s.add_argument("--allow-unconverged", action="store_true", dest="allow_unconverged")
    s.add_argument("--repeat", type=REPEAT_ARG, default=3, help="timed runs after the warm-up (default 3)")
    s.add_argument("--no-verify", action="store_true", dest="no_verify",
                   help="skip the Hessian check of every state")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    _blas_arg(s, None)
    s.set_defaults(func=cmd_sweep, resume=again)

    a = bs.add_parser("accuracy", help="run time against error, main scene; writes accuracy.json")
    a.add_argument("--repeat", type=REPEAT_ARG, default=3)
    a.add_argument("--out", default=None, help="default report/out/bench/")
    a.add_argument("--json", action="store_true")
    _blas_arg(a, 1)
    a.set_defaults(func=cmd_accuracy, resume=again)

    c = bs.add_parser("scaling", help="cost against N = 1e2..1e6; writes scaling.json")
    c.add_argument("--max-m", type=M_ARG, default=1000, dest="max_m",
                   help="largest lattice width of the series (default 1000: N = 1e6, kernels only)")
    c.add_argument("--big-m", type=M_ARG, default=317, dest="big_m")
    c.add_argument("--big-minimizer", choices=("newton", "fire", "sd"), default="fire",
                   dest="big_minimizer")
    c.add_argument("--big-max-iter", type=integer("iterations", 1), default=20000, dest="big_max_iter",
                   help="iteration cap of the N = 1e5 relaxation (default 20000)")
    c.add_argument("--no-push", action="store_true", dest="no_push",
                   help="skip the protocol's own relaxation at 2 %% of the --big-m scene (its "
                        "preparation sweep takes minutes when not cached)")
    c.add_argument("--cache-dir", default=None, dest="cache_dir",
                   help="where that preparation sweep is checkpointed (default $VACFRAC_CACHE or "
                        ".cache/vacfrac)")
    c.add_argument("--out", default=None, help="default report/out/bench/")
    c.add_argument("--json", action="store_true")
    _blas_arg(c, 1)
    c.set_defaults(func=cmd_scaling, resume=again)

    pe = bs.add_parser("peers", help="LAMMPS and JAX-MD on the main scene beside the suite; "
                                     "writes peers.json")
    pe.add_argument("--repeat", type=PEER_REPEAT_ARG, default=3,
                    help="timed sweeps per code after a warm-up (default 3; 0: time the first)")
    pe.add_argument("--peers", default=None, help="comma-separated subset of lammps,jax-md")
    pe.add_argument("--m", type=M_ARG, default=None,
                    help="one-point scene of m particles per long row, n = m - 1 (default 20)")
    pe.add_argument("--strain-max", type=real("the sweep's last strain", 0.0, 0.9, lo_open=True),
                    default=0.10, dest="strain_max", help="sweep 0 to this strain (default 0.10)")
    pe.add_argument("--budget", type=real("seconds per peer setting's sweep", 0.0, 1e6, lo_open=True),
                    default=None, help="a peer setting whose sweep takes longer stops there and "
                                       "is reported as not converged (default: no limit)")
    pe.add_argument("--lepton", action="store_true",
                    help="also LAMMPS with pair_style lepton / fix wall/lepton (exact formula, ~20x slower)")
    pe.add_argument("--jax-dense", action="store_true", dest="jax_dense",
                    help="also JAX-MD over all N^2 pairs (energy.soft_sphere_pair; ~3 min a sweep)")
    pe.add_argument("--out", default=None, help="default report/out/bench/")
    pe.add_argument("--json", action="store_true")
    pe.set_defaults(func=cmd_peers, resume=again)

    sz = bs.add_parser("sizes", help="the peers files of m = 20, 100, 317 side by side: the ratios "
                                     "and the cost exponent in N; writes peers-sizes.json")
    sz.add_argument("--out", default=None, help="default report/out/bench/ (read and written)")
    sz.add_argument("--json", action="store_true")
    sz.set_defaults(func=cmd_sizes, resume=again)

    co = bs.add_parser("costs", help="where the suite's verified sweep spends its time at m = 20, "
                                     "100, 317 (the peers' sweeps); writes costs.json")
    co.add_argument("--max-m", type=integer("largest size m of the sweeps", 20), default=317,
                    dest="max_m", help="leave out the sweeps of larger m (default 317: all three; "
                                       "m = 317 takes about 4 minutes)")
    co.add_argument("--out", default=None, help="default report/out/bench/ (peers files read there)")
    co.add_argument("--json", action="store_true")
    co.set_defaults(func=cmd_costs, resume=again)

    sl = bs.add_parser("slide", help="the peers' sweeps at m = 20, 100, 317 with FIRE through "
                                     "each rearrangement (Scene.fire_through) against Newton "
                                     "alone; writes slide.json")
    sl.add_argument("--max-m", type=integer("largest size m of the sweeps", 20), default=317,
                    dest="max_m", help="leave out the sweeps of larger m (default 317: all three; "
                                       "m = 317 takes about 5 minutes)")
    from sim.scene import FIRE_THROUGH_RANGE
    sl.add_argument("--tau", type=real("fire_through, units of the force unit", *FIRE_THROUGH_RANGE),
                    default=1e-7, help="fire_through's max force (default 1e-7)")
    sl.add_argument("--out", default=None, help="default report/out/bench/ (peers files read there)")
    sl.add_argument("--json", action="store_true")
    sl.set_defaults(func=cmd_slide, resume=again)

    fo = bs.add_parser("fold", help="the vanishing fold by continuation (1e-9) against the "
                                    "bisection (1e-4), timed from the same state")
    fo.add_argument("--scene", default="one-point", help="a built-in case (default one-point)")
    fo.add_argument("--m", type=M_ARG, default=None, help="size series: m per long row, n = m - 1")
    fo.add_argument("--repeat", type=REPEAT_ARG, default=3, help="timed runs of each (default 3)")
    fo.add_argument("--json", action="store_true", help="print one JSON object")
    fo.set_defaults(func=cmd_fold, resume=again)

    ck = bs.add_parser("checkpoint", help="what a checkpoint save costs at 2500 and 10000 pushes "
                                          "(m = 4); writes checkpoint.json")
    ck.add_argument("--json", action="store_true", help="print one JSON object")
    ck.add_argument("--out", default=None, help="default report/out/bench/")
    ck.set_defaults(func=cmd_checkpoint)

    al = bs.add_parser("all", help="sweep, accuracy, scaling and peers; writes the JSONs, prints a table")
    al.add_argument("--repeat", type=REPEAT_ARG, default=3)
    al.add_argument("--out", default=None, help="default report/out/bench/")
    al.set_defaults(func=cmd_all, resume=starts_again("the files written so far are complete"))
