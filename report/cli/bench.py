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

from report.cli.bench_commands import (cmd_accuracy, cmd_all, cmd_checkpoint, cmd_costs, cmd_fold,
                                       cmd_peers, cmd_scaling, cmd_sizes, cmd_slide, cmd_sweep)
from report.cli.inputs import integer, one_of, path, real
from report.cli.interrupts import starts_again
from report.cli.report import cpus
from validation.vocabulary import MINIMIZERS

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
    b = sub.add_parser("bench", help="benchmarks: sweep time, time against accuracy, scaling, peers")
    bs = b.add_subparsers(dest="bench_command", required=True)
    again = starts_again()
    _add_sweep(bs, again)
    _add_accuracy(bs, again)
    _add_scaling(bs, again)
    _add_peers(bs, again)
    _add_sizes(bs, again)
    _add_costs(bs, again)
    _add_slide(bs, again)
    _add_fold(bs, again)
    _add_checkpoint(bs, again)
    _add_all(bs)


def _add_sweep(bs, again) -> None:
    """Add ``vacfrac bench sweep`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    from sim.scene import TOL_ABS_RANGE, TOL_REL_RANGE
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


def _add_accuracy(bs, again) -> None:
    """Add ``vacfrac bench accuracy`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    a = bs.add_parser("accuracy", help="run time against error, main scene; writes accuracy.json")
    a.add_argument("--repeat", type=REPEAT_ARG, default=3,
                   help=f"timed runs of each setting, in [1, {REPEAT_MAX}] (default 3)")
    _out_arg(a)
    _json_arg(a)
    _blas_arg(a, 1)
    a.set_defaults(func=cmd_accuracy, resume=again)


def _add_scaling(bs, again) -> None:
    """Add ``vacfrac bench scaling`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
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


def _add_peers(bs, again) -> None:
    """Add ``vacfrac bench peers`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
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


def _add_sizes(bs, again) -> None:
    """Add ``vacfrac bench sizes`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    sz = bs.add_parser("sizes", help="the peers files of m = 20, 100, 317 side by side: the ratios "
                                     "and the cost exponent in N; writes peers-sizes.json")
    _out_arg(sz, reads=True)
    _json_arg(sz)
    sz.set_defaults(func=cmd_sizes, resume=again)


def _add_costs(bs, again) -> None:
    """Add ``vacfrac bench costs`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    co = bs.add_parser("costs", help="where the suite's verified sweep spends its time at m = 20, "
                                     "100, 317 (the peers' sweeps); writes costs.json")
    co.add_argument("--max-m", type=SIZE_M_ARG, default=317, dest="max_m",
                    help="leave out the sweeps of larger m, in [20, 317] (default 317: all three; "
                         "m = 317 takes about 4 minutes)")
    _out_arg(co, reads=True)
    _json_arg(co)
    co.set_defaults(func=cmd_costs, resume=again)


def _add_slide(bs, again) -> None:
    """Add ``vacfrac bench slide`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    from sim.scene import FIRE_THROUGH_RANGE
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


def _add_fold(bs, again) -> None:
    """Add ``vacfrac bench fold`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    fo = bs.add_parser("fold", help="the vanishing fold by continuation (1e-9) against the "
                                    "bisection (1e-4), timed from the same state")
    _scene_arg(fo)
    fo.add_argument("--repeat", type=REPEAT_ARG, default=3,
                    help=f"timed runs of each, in [1, {REPEAT_MAX}] (default 3)")
    _json_arg(fo)
    fo.set_defaults(func=cmd_fold, resume=again)


def _add_checkpoint(bs, again) -> None:
    """Add ``vacfrac bench checkpoint`` to the bench subparsers ``bs`` (``again``: its resume hint)."""
    ck = bs.add_parser("checkpoint", help="what a checkpoint save costs at 2500 and 10000 pushes "
                                          "(m = 4); writes checkpoint.json")
    _out_arg(ck)
    _json_arg(ck)
    ck.set_defaults(func=cmd_checkpoint, resume=again)


def _add_all(bs) -> None:
    """Add ``vacfrac bench all`` to the bench subparsers ``bs``."""
    al = bs.add_parser("all", help="sweep, accuracy, scaling and peers (after `make peers`); "
                                   "writes the JSONs, prints a table")
    al.add_argument("--repeat", type=REPEAT_ARG, default=3,
                    help=f"timed runs of each part, in [1, {REPEAT_MAX}] (default 3)")
    _out_arg(al, " (sweep.json, accuracy.json, scaling.json, peers.json, peers-sizes.json)")
    al.set_defaults(func=cmd_all, resume=starts_again("the files written so far are complete"))
