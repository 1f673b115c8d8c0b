"""The commands of ``vacfrac bench`` (report.cli.bench registers them with their flags): each
checks its output folder and its peers before any work, runs its benchmark of validation.bench,
writes the record (sorted keys, valid JSON) and prints its table (report.cli.bench_tables)."""
from __future__ import annotations

import sys
from pathlib import Path

from report import paths
from report.cli.bench_tables import (accuracy_table, checkpoint_table, costs_table, peers_table,
                                     scaling_table, sizes_table, slide_table, sweep_line)
from report.cli.inputs import FAILED, InputError, check_m, writable_folder
from report.cli.output import dumps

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
    from sim.store.files import atomic_write_text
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
    scene = _scene_checked(args.scene, args.m, minimizer=args.minimizer, tol_abs=tol_abs,
                           tol_rel=args.tol_rel, verify=not args.no_verify, **extra)
    return sweep_benchmark(scene, repeat=args.repeat, blas=args.blas_threads, progress=progress)


def cmd_sweep(args) -> int:
    data = _sweep(args)  # bad input: a ValueError before any work, exit 2 (inputs.guarded)
    if args.json:
        _dump(data)
    else:
        print(sweep_line(data))
    return 0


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
    from validation.bench.suite.scaling import SCALING_MS, ScalingSettings, scaling_benchmark
    ms = tuple(m for m in SCALING_MS if m <= args.max_m)
    if len(ms) < 2:
        raise InputError(f"--max-m must be >= {SCALING_MS[1]} (the series needs two sizes of "
                         f"{list(SCALING_MS)} to fit an exponent), got {args.max_m}")
    out = _targets(args, "scaling.json")
    writable_folder(args.cache_dir, "--cache-dir")
    _scene_checked("one-point", args.big_m, minimizer=args.big_minimizer)
    settings = ScalingSettings(ms=ms, big_m=args.big_m, big_minimizer=args.big_minimizer,
                               big_max_iter=args.big_max_iter, blas=args.blas_threads,
                               push=not args.no_push)
    data = scaling_benchmark(settings, cache_dir=args.cache_dir, progress=_say)
    return _emit(args, out, "scaling.json", data, scaling_table)


def _peers(args, progress=_say):
    from validation.bench.peers.benchmark import PeerGrid, peers_benchmark
    grid = PeerGrid(budget_s=args.budget,
                    pair_styles=("table", "lepton") if args.lepton else ("table",),
                    jax_pairs=("neighbor_list", "dense") if args.jax_dense else ("neighbor_list",))
    return peers_benchmark(repeat=args.repeat, peers=args.peers, m=args.m, strain_max=args.strain_max,
                           grid=grid, python=paths.peers_python(), progress=progress)


def cmd_peers(args) -> int:
    from validation.bench.peers.sizes import peers_file_name
    scene = _scene_checked("one-point", args.m, strain_max=args.strain_max)
    name = peers_file_name(scene.m, args.strain_max)
    out = _targets(args, name)
    _require_peers(args.peers, f"vacfrac bench peers --peers {','.join(args.peers)}")
    data = _peers(args)
    return _emit(args, out, name, data, peers_table)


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


def cmd_checkpoint(args) -> int:
    from validation.bench.suite.checkpoint import checkpoint_benchmark
    out = _targets(args, "checkpoint.json")
    return _emit(args, out, "checkpoint.json", checkpoint_benchmark(progress=_say), checkpoint_table)


#: what ``vacfrac bench all`` writes
ALL_FILES = ("sweep.json", "accuracy.json", "scaling.json", "peers.json", "peers-sizes.json")


def cmd_all(args) -> int:
    from validation.bench.suite.accuracy import accuracy_benchmark
    from validation.bench.records import SweepSet
    from validation.bench.suite.scaling import scaling_benchmark
    from validation.bench.suite.sweep import sweep_benchmark, sweep_scene
    from validation.bench.peers.benchmark import PEERS, peers_benchmark
    from validation.bench.peers.sizes import size_summary_from
    out = _targets(args, *ALL_FILES)
    _require_peers(PEERS, "vacfrac bench all (its peers part)")
    sweeps = {}
    for blas in (1, None):
        for verify in (True, False):
            key = f"{'verify' if verify else 'no_verify'}_blas_{blas or 'default'}"
            _say(f"== sweep: one-point m=20, newton, verify={verify}, BLAS threads "
                 f"{blas or 'as loaded'}")
            sweeps[key] = sweep_benchmark(sweep_scene("one-point", None, verify=verify),
                                          repeat=args.repeat, blas=blas, progress=_say)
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
        print("  " + sweep_line(s))
    print(accuracy_table(acc))
    print(scaling_table(sca))
    print(peers_table(prs))
    return 0


def cmd_costs(args) -> int:
    from validation.bench.peers.costs import costs_benchmark
    from validation.bench.peers.sizes import SIZE_SWEEPS
    out = _targets(args, "costs.json")
    sweeps = tuple((m, eps) for m, eps in SIZE_SWEEPS if m <= args.max_m)
    data = costs_benchmark(sweeps, peers_dir=out, progress=_say)
    return _emit(args, out, "costs.json", data, costs_table)


def cmd_slide(args) -> int:
    from validation.bench.peers.costs import peers_file_row
    from validation.bench.peers.sizes import SIZE_SWEEPS
    from validation.bench.peers.slide import slide_benchmark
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
    from validation.bench.fold import NoFold, fold_benchmark

    from ..sections.bench import fold_line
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
