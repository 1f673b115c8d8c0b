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
    vacfrac bench all      [--out DIR] [--force]                 -> sweep.json, accuracy.json,
                                                                    scaling.json, peers.json,
                                                                    peers-sizes.json and a table

BLAS threads: sweep leaves them as loaded unless --blas-threads is given; accuracy and scaling
use 1 (Newton's small banded Cholesky calls are 5-200x slower with 2 OpenBLAS threads on a busy
2-core machine); all measures the sweep both ways. Every JSON records what was used.

DIR defaults to report/out/bench/ (``report.paths.BENCH_DIR``, where the report reads them),
whose committed files are replaced only with --force: without it a command that would replace
one refuses before any work, in one line naming the file (an explicit --out DIR is written as
asked). A command that runs a peer (peers, all, and slide when it times the peers file's fastest
LAMMPS setting) refuses before any work when that peer cannot run in the peers' interpreter
(``make peers``). Progress goes to stderr; with --json, stdout holds exactly one JSON object, and
every JSON written is valid JSON (a number that is not finite is null).
"""
from __future__ import annotations

import sys
from pathlib import Path

from report.cli.inputs import FAILED, InputError, check_m, integer, one_of, path, real, writable_folder
from report.cli.interrupts import starts_again
from report import paths
from report.cli.output import dumps
from validation.vocabulary import MINIMIZERS
from report.cli.report import cpus

#: --repeat: each timed run is one whole sweep; the medians of a few settle (the shared machine's
#: drift, up to 1.5x over minutes, is what repeats cannot remove)
REPEAT_MAX = 100
M_ARG = integer("particles per long row, n = m - 1", 2, 10000)
REPEAT_ARG = integer("timed runs", 1, REPEAT_MAX)
#: the peers' sweeps may be timed once (0: the first, logged sweep is the timing; for sizes where
#: one sweep takes minutes)
PEER_REPEAT_ARG = integer("timed runs (0: time the first sweep)", 0, REPEAT_MAX)
#: the sizes of the peers' comparison sweeps (validation.bench.peers.sizes.SIZE_SWEEPS)
SIZE_M_ARG = integer("largest size m of the sweeps: 20, 100 or 317 keep those up to it", 20, 317)
#: iteration caps (Scene.max_iter's range)
ITER_ARG = integer("iterations", 1, 10 ** 9)
INSTALL = "install them with `make peers`"


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _targets(args, *names) -> Path:
    """The folder the command writes ``names`` into, checked before any work: ``--out``, written
    as asked, or the folder the report reads (``report.paths.BENCH_DIR``, committed), where a
    file that exists is replaced only with ``--force``. Refused (exit 2): a folder that is a
    file, lies under a file or cannot be written, and a committed result without --force."""
    out = Path(args.out) if args.out is not None else paths.BENCH_DIR
    writable_folder(out, "--out")
    if args.out is None and not getattr(args, "force", False):
        there = [n for n in names if (out / n).exists()]
        if there:
            raise InputError(f"{out / there[0]} exists (a committed result"
                             f"{f', with {len(there) - 1} more' if len(there) > 1 else ''}); "
                             "--force replaces it, --out DIR writes elsewhere")
    return out


def _require_peers(peers, what) -> None:
    """Refuse (exit 2, before any work) when one of ``peers`` cannot run in the peers'
    interpreter: the one line names each, why, and how to get it."""
    from validation.bench.peers.benchmark import unavailable
    gone = unavailable(peers, paths.peers_python())
    if gone:
        why = "; ".join(f"{p}: {w}" for p, w in gone.items())
        raise InputError(f"{what} needs {', '.join(gone)}, not available in {paths.peers_python()} ({why}); "
                         f"{INSTALL} (or set VACFRAC_PEERS_PYTHON to an interpreter that has them)")


def _write(out_dir, name, record) -> Path:
    """``record`` (validation.bench.records) as ``out_dir/name``, its JSON with sorted keys
    (valid JSON: a number that is not finite is null)."""
    from sim.store import atomic_write_text
    path = Path(out_dir) / name
    atomic_write_text(path, dumps(record.to_json(), indent=1, sort_keys=True) + "\n")
    _say(f"wrote {path}")
    return path


def _dump(record) -> None:
    print(dumps(record.to_json(), indent=1, sort_keys=True))


def _emit(args, out, name, data, text) -> int:
    """Write the record ``data`` to out/name, then print it as JSON (--json) or as text(data)."""
    _write(out, name, data)
    if args.json:
        _dump(data)
    else:
        print(text(data))
    return 0


def _scene_checked(name, m, **kw):
    """The named scene of a benchmark, checked before any work (--m's range for the case, the
    fields, this machine's memory)."""
    from validation.bench.suite.sweep import sweep_scene
    check_m(name, m)
    scene = sweep_scene(name, m, **kw)
    scene.check_memory()
    return scene


def _sweep(args, progress=_say):
    from validation.bench.suite.sweep import sweep_benchmark
    tol_abs = "default" if args.tol_abs is None else args.tol_abs
    extra = {}
    if args.step_size is not None:
        extra["step_size"] = args.step_size
    if args.max_iter is not None:
        extra["max_iter"] = args.max_iter
    if args.allow_unconverged:
        extra["allow_unconverged"] = True
    _scene_checked(args.scene, args.m, minimizer=args.minimizer, tol_abs=tol_abs,
                   tol_rel=args.tol_rel, **extra)
    return sweep_benchmark(args.scene, args.m, minimizer=args.minimizer, tol_abs=tol_abs,
                           tol_rel=args.tol_rel, verify=not args.no_verify, repeat=args.repeat,
                           blas=args.blas_threads, progress=progress, **extra)


def cmd_sweep(args) -> int:
    data = _sweep(args)  # bad input: a ValueError before any work, exit 2 (inputs.guarded)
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
    from validation.bench.suite.accuracy import accuracy_benchmark
    out = _targets(args, "accuracy.json")
    data = accuracy_benchmark(repeat=args.repeat, blas=args.blas_threads, progress=_say)
    return _emit(args, out, "accuracy.json", data, accuracy_table)


def _default_cache():
    return paths.DEFAULT_CACHE


def cmd_scaling(args) -> int:
    if args.cache_dir is None:
        args.cache_dir = _default_cache()
    from validation.bench.suite.scaling import SCALING_MS, scaling_benchmark
    ms = tuple(m for m in SCALING_MS if m <= args.max_m)
    if len(ms) < 2:
        raise InputError(f"--max-m must be >= {SCALING_MS[1]} (the series needs two sizes of "
                         f"{list(SCALING_MS)} to fit an exponent), got {args.max_m}")
    out = _targets(args, "scaling.json")
    writable_folder(args.cache_dir, "--cache-dir")
    _scene_checked("one-point", args.big_m, minimizer=args.big_minimizer)
    data = scaling_benchmark(ms, big_m=args.big_m, big_minimizer=args.big_minimizer,
                             big_max_iter=args.big_max_iter, blas=args.blas_threads,
                             push=not args.no_push, cache_dir=args.cache_dir, progress=_say)
    return _emit(args, out, "scaling.json", data, scaling_table)


def _peer_list(text):
    """--peers: a comma-separated subset of the peers, at least one."""
    import argparse
    from validation.bench.peers.worker import PEERS
    peers = tuple(dict.fromkeys(p.strip() for p in text.split(",") if p.strip()))
    unknown = [p for p in peers if p not in PEERS]
    if unknown or not peers:
        raise argparse.ArgumentTypeError(f"must name one or more of {','.join(PEERS)} separated by "
                                         f"commas, got {text!r}")
    return peers


def _peers(args, progress=_say):
    from validation.bench.peers.benchmark import peers_benchmark
    return peers_benchmark(repeat=args.repeat, peers=args.peers, m=args.m, strain_max=args.strain_max,
                           budget_s=args.budget,
                           pair_styles=("table", "lepton") if args.lepton else ("table",),
                           jax_pairs=("neighbor_list", "dense") if args.jax_dense else ("neighbor_list",),
                           python=paths.peers_python(), progress=progress)


def cmd_peers(args) -> int:
    from validation.bench.peers.benchmark import peers_table
    from validation.bench.peers.sizes import peers_file_name
    scene = _scene_checked("one-point", args.m, strain_max=args.strain_max)
    name = peers_file_name(scene.m, args.strain_max)
    out = _targets(args, name)
    _require_peers(args.peers, f"vacfrac bench peers --peers {','.join(args.peers)}")
    data = _peers(args)
    return _emit(args, out, name, data, peers_table)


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
    from validation.bench.peers.sizes import size_summary_from
    out = _targets(args, "peers-sizes.json")
    data, missing = size_summary_from(out)
    if data is None:
        raise InputError(f"--out: no peers file of the size sweeps in {out} ({', '.join(missing)}); "
                         "vacfrac bench peers --m M --strain-max E writes them")
    if missing:
        _say(f"not in {out}: {', '.join(missing)} (vacfrac bench peers --m M --strain-max E)")
    return _emit(args, out, "peers-sizes.json", data, sizes_table)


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
    from validation.bench.suite.checkpoint import checkpoint_benchmark, checkpoint_table
    out = _targets(args, "checkpoint.json")
    return _emit(args, out, "checkpoint.json", checkpoint_benchmark(progress=_say), checkpoint_table)


#: what ``vacfrac bench all`` writes
ALL_FILES = ("sweep.json", "accuracy.json", "scaling.json", "peers.json", "peers-sizes.json")


def cmd_all(args) -> int:
    from validation.bench.suite.accuracy import accuracy_benchmark
    from validation.bench.records import SweepSet
    from validation.bench.suite.scaling import scaling_benchmark
    from validation.bench.suite.sweep import sweep_benchmark
    from validation.bench.peers.benchmark import PEERS, peers_benchmark, peers_table
    from validation.bench.peers.sizes import size_summary_from
    out = _targets(args, *ALL_FILES)
    _require_peers(PEERS, "vacfrac bench all (its peers part)")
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
    _say("== peers (LAMMPS, JAX-MD)")
    prs = peers_benchmark(repeat=args.repeat, python=paths.peers_python(), progress=_say)
    _write(out, "peers.json", prs)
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
    from validation.bench.peers.costs import costs_benchmark, costs_table
    from validation.bench.peers.sizes import SIZE_SWEEPS
    out = _targets(args, "costs.json")
    sweeps = tuple((m, eps) for m, eps in SIZE_SWEEPS if m <= args.max_m)
    data = costs_benchmark(sweeps, peers_dir=out, progress=_say)
    return _emit(args, out, "costs.json", data, costs_table)


def cmd_slide(args) -> int:
    from validation.bench.peers.costs import peers_file_row
    from validation.bench.peers.sizes import SIZE_SWEEPS
    from validation.bench.peers.slide import slide_benchmark, slide_table
    out = _targets(args, "slide.json")
    sweeps = tuple((m, eps) for m, eps in SIZE_SWEEPS if m <= args.max_m)
    timed = [] if args.no_peer else [row for m, eps in sweeps if (row := peers_file_row(out, m, eps))
                                     and (row.get("setting") or {}).get("peer") == "lammps"]
    if timed:  # slide_benchmark times the peers files' fastest LAMMPS setting in its run
        _require_peers(("lammps",), f"vacfrac bench slide (the fastest setting of {timed[0]['file']}, "
                                    "timed in this run; --no-peer leaves it out)")
    data = slide_benchmark(sweeps, tau=args.tau, peers_dir=out, progress=_say,
                           time_peer=not args.no_peer, python=paths.peers_python())
    return _emit(args, out, "slide.json", data, slide_table)


def cmd_fold(args) -> int:
    from validation.bench.fold import NoFold, fold_benchmark, fold_line
    _scene_checked(args.scene, args.m)
    try:
        data = fold_benchmark(args.scene, args.m, repeat=args.repeat, progress=_say)
    except NoFold as exc:  # work that ran and found nothing to time: exit 1
        print(f"error: bench fold: {exc}", file=sys.stderr)
        return FAILED
    if args.json:
        _dump(data)
    else:
        print(fold_line(data))
    return 0


def _blas_arg(p, default):
    p.add_argument("--blas-threads", type=integer("BLAS threads, at most this machine's CPUs", 1, cpus()),
                   default=default, dest="blas_threads",
                   help=f"limit BLAS/LAPACK threads (threadpoolctl), in [1, {cpus()}]; "
                        + ("default: as loaded" if default is None else f"default {default}"))


def _out_arg(p, what="", reads=False):
    p.add_argument("--out", type=path("output folder"), default=None, metavar="DIR",
                   help="default report/out/bench/, where the report reads it" + what
                        + (" (peers files read there too)" if reads else "")
                        + "; a file there is replaced only with --force, another DIR is written as asked")
    p.add_argument("--force", action="store_true",
                   help="replace the committed result files in report/out/bench/")


def _json_arg(p, what="print the result as one JSON object"):
    p.add_argument("--json", action="store_true",
                   help=what + " (a number that is not finite is null)")


def _scene_arg(p):
    from sim.scene import NAMED
    p.add_argument("--scene", type=one_of("a built-in scene", NAMED), default="one-point",
                   help=f"a built-in case: {', '.join(NAMED)} (default one-point)")
    p.add_argument("--m", type=M_ARG, default=None,
                   help="size series: m per long row, n = m - 1, in [3, 10000] ([9, ...] for "
                        "two-vacancies, [2, ...] for perfect; default 20)")


def register(sub) -> None:
    """Add ``bench`` (with its sub-subcommands, module docstring) to the vacfrac parser."""
    from sim.scene import FIRE_THROUGH_RANGE, TOL_ABS_RANGE, TOL_REL_RANGE
    b = sub.add_parser("bench", help="benchmarks: sweep time, time against accuracy, scaling, peers")
    bs = b.add_subparsers(dest="bench_command", required=True)
    again = starts_again()

    s = bs.add_parser("sweep", help="time one scene's quasi-static sweep (0 to 10 %%)")
    _scene_arg(s)
    s.add_argument("--minimizer", choices=MINIMIZERS, default=None,
                   help="default: the Scene default (newton)")
    s.add_argument("--tol-abs", type=real("max-force tolerance, units E R^(alpha - 1/2)", *TOL_ABS_RANGE),
                   default=None, dest="tol_abs",
                   help=f"absolute max-force tolerance, units E R^(alpha - 1/2), in [{TOL_ABS_RANGE[0]:g}, "
                        f"{TOL_ABS_RANGE[1]:g}] (default: Scene's 1e-9, or none if only --tol-rel is given)")
    s.add_argument("--tol-rel", type=real("relative tolerance tau", *TOL_REL_RANGE), default=None,
                   dest="tol_rel", help=f"relative tolerance tau (the paper's), in [{TOL_REL_RANGE[0]:g}, "
                                        f"{TOL_REL_RANGE[1]:g}]")
    s.add_argument("--step-size", type=real("steepest-descent step, units R", 0.0, 1.0, lo_open=True),
                   default=None, dest="step_size", help="steepest-descent step s, units R, in (0, 1]")
    s.add_argument("--max-iter", type=ITER_ARG, default=None, dest="max_iter",
                   help="iterations per relaxation, in [1, 1e9] (default: Scene's)")
    s.add_argument("--allow-unconverged", action="store_true", dest="allow_unconverged",
                   help="go on when a relaxation reaches --max-iter unconverged")
    s.add_argument("--repeat", type=REPEAT_ARG, default=3,
                   help=f"timed runs after the warm-up, in [1, {REPEAT_MAX}] (default 3)")
    s.add_argument("--no-verify", action="store_true", dest="no_verify",
                   help="skip the Hessian check of every state")
    _json_arg(s)
    _blas_arg(s, None)
    s.set_defaults(func=cmd_sweep, resume=again)

    a = bs.add_parser("accuracy", help="run time against error, main scene; writes accuracy.json")
    a.add_argument("--repeat", type=REPEAT_ARG, default=3,
                   help=f"timed runs of each setting, in [1, {REPEAT_MAX}] (default 3)")
    _out_arg(a)
    _json_arg(a)
    _blas_arg(a, 1)
    a.set_defaults(func=cmd_accuracy, resume=again)

    c = bs.add_parser("scaling", help="cost against N = 1e2..1e6; writes scaling.json")
    c.add_argument("--max-m", type=integer("largest lattice width of the series", 23, 1000),
                   default=1000, dest="max_m",
                   help="largest lattice width of the series, in [23, 1000] (two sizes at least; "
                        "default 1000: N = 1e6, kernels only)")
    c.add_argument("--big-m", type=M_ARG, default=317, dest="big_m",
                   help="lattice width of the one large relaxation (default 317: N = 1e5), in [3, "
                        "10000] and this machine's memory")
    c.add_argument("--big-minimizer", choices=MINIMIZERS, default="fire",
                   dest="big_minimizer", help="its minimizer (default fire)")
    c.add_argument("--big-max-iter", type=ITER_ARG, default=20000, dest="big_max_iter",
                   help="iteration cap of that relaxation, in [1, 1e9] (default 20000)")
    c.add_argument("--no-push", action="store_true", dest="no_push",
                   help="skip the protocol's own relaxation at 2 %% of the --big-m scene (its "
                        "preparation sweep takes minutes when not cached)")
    c.add_argument("--cache-dir", type=path("cache folder"), default=None, dest="cache_dir",
                   help="where that preparation sweep is checkpointed (default $VACFRAC_CACHE or "
                        ".cache/vacfrac)")
    _out_arg(c)
    _json_arg(c)
    _blas_arg(c, 1)
    c.set_defaults(func=cmd_scaling, resume=again)

    pe = bs.add_parser("peers", help="LAMMPS and JAX-MD on the main scene beside the suite; "
                                     "writes peers.json (after `make peers`)")
    pe.add_argument("--repeat", type=PEER_REPEAT_ARG, default=3,
                    help=f"timed sweeps per code after a warm-up, in [0, {REPEAT_MAX}] (default 3; "
                         "0: time the first)")
    pe.add_argument("--peers", type=_peer_list, default=("lammps", "jax-md"),
                    help="comma-separated subset of lammps,jax-md (default both); each must run in "
                         "the peers' interpreter ($VACFRAC_PEERS_PYTHON or .venv-peers: make peers), "
                         "else the command refuses before any work")
    pe.add_argument("--m", type=M_ARG, default=None,
                    help="one-point scene of m particles per long row, n = m - 1, in [3, 10000] "
                         "(default 20)")
    pe.add_argument("--strain-max", type=real("the sweep's last strain", 1e-3, 0.9), default=0.10,
                    dest="strain_max",
                    help="sweep 0 to this strain, in [0.001, 0.9] (one push of 0.001 at least; "
                         "default 0.10)")
    pe.add_argument("--budget", type=real("seconds per peer setting's sweep", 0.0, 1e6, lo_open=True),
                    default=None, help="a peer setting whose sweep takes longer stops there and "
                                       "is reported as not converged, in (0, 1e6] s (default: no limit)")
    pe.add_argument("--lepton", action="store_true",
                    help="also LAMMPS with pair_style lepton / fix wall/lepton (exact formula, ~20x slower)")
    pe.add_argument("--jax-dense", action="store_true", dest="jax_dense",
                    help="also JAX-MD over all N^2 pairs (energy.soft_sphere_pair; ~3 min a sweep)")
    _out_arg(pe, " (peers.json, or peers-mM-Epct.json for another size or sweep)")
    _json_arg(pe)
    pe.set_defaults(func=cmd_peers, resume=again)

    sz = bs.add_parser("sizes", help="the peers files of m = 20, 100, 317 side by side: the ratios "
                                     "and the cost exponent in N; writes peers-sizes.json")
    _out_arg(sz, reads=True)
    _json_arg(sz)
    sz.set_defaults(func=cmd_sizes, resume=again)

    co = bs.add_parser("costs", help="where the suite's verified sweep spends its time at m = 20, "
                                     "100, 317 (the peers' sweeps); writes costs.json")
    co.add_argument("--max-m", type=SIZE_M_ARG, default=317, dest="max_m",
                    help="leave out the sweeps of larger m, in [20, 317] (default 317: all three; "
                         "m = 317 takes about 4 minutes)")
    _out_arg(co, reads=True)
    _json_arg(co)
    co.set_defaults(func=cmd_costs, resume=again)

    sl = bs.add_parser("slide", help="the peers' sweeps at m = 20, 100, 317 with FIRE through "
                                     "each rearrangement (Scene.fire_through) against Newton "
                                     "alone; writes slide.json")
    sl.add_argument("--max-m", type=SIZE_M_ARG, default=317, dest="max_m",
                    help="leave out the sweeps of larger m, in [20, 317] (default 317: all three; "
                         "m = 317 takes about 5 minutes)")
    sl.add_argument("--tau", type=real("fire_through, units of the force unit", *FIRE_THROUGH_RANGE),
                    default=1e-7, help=f"fire_through's max force, in [{FIRE_THROUGH_RANGE[0]:g}, "
                                       f"{FIRE_THROUGH_RANGE[1]:g}] (default 1e-7)")
    sl.add_argument("--no-peer", action="store_true", dest="no_peer",
                    help="do not time the peers file's fastest LAMMPS setting in this run (it needs "
                         "LAMMPS: make peers); slide.json then has no in-run ratios")
    _out_arg(sl, reads=True)
    _json_arg(sl)
    sl.set_defaults(func=cmd_slide, resume=again)

    fo = bs.add_parser("fold", help="the vanishing fold by continuation (1e-9) against the "
                                    "bisection (1e-4), timed from the same state")
    _scene_arg(fo)
    fo.add_argument("--repeat", type=REPEAT_ARG, default=3,
                    help=f"timed runs of each, in [1, {REPEAT_MAX}] (default 3)")
    _json_arg(fo)
    fo.set_defaults(func=cmd_fold, resume=again)

    ck = bs.add_parser("checkpoint", help="what a checkpoint save costs at 2500 and 10000 pushes "
                                          "(m = 4); writes checkpoint.json")
    _out_arg(ck)
    _json_arg(ck)
    ck.set_defaults(func=cmd_checkpoint, resume=again)

    al = bs.add_parser("all", help="sweep, accuracy, scaling and peers (after `make peers`); "
                                   "writes the JSONs, prints a table")
    al.add_argument("--repeat", type=REPEAT_ARG, default=3,
                    help=f"timed runs of each part, in [1, {REPEAT_MAX}] (default 3)")
    _out_arg(al, " (sweep.json, accuracy.json, scaling.json, peers.json, peers-sizes.json)")
    al.set_defaults(func=cmd_all, resume=starts_again("the files written so far are complete"))
