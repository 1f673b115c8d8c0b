"""``vacfrac studies``: rerun the studies of the layering transition (validation.layering.studies) into
scans/results, where the report reads them.

    vacfrac studies [NAME ...] [--out DIR] [--tables DIR] [--force] [--list] [--quiet]
    vacfrac studies --summary [--out DIR] [--json]   the headline numbers of the files in DIR

Without NAME every study runs, in the listed order (2.5 CPU minutes, 10 minutes on 2 busy
shared cores). A file a study would replace in DIR is refused before any work, in one line
naming it, unless --force (the committed results are replaced only when asked). Progress goes to stderr: a line as each
study starts and ends (with its time), and one per unit of work for the studies that have
several (the hysteresis loops, the failure sites). Each study's file is written atomically as it
ends, so an interrupt (Ctrl-C: one line, exit code 130) keeps the studies already written.
Exit codes: 0 done; 2 bad input (an unknown NAME, a file that exists without --force, a folder
that cannot be written), before any work; 130 interrupted.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from report import paths
from report.cli.inputs import InputError, path, writable_folder
from report.cli.interrupts import starts_again


def register(sub) -> None:
    p = sub.add_parser("studies", help="rerun the layering studies (box scale, hysteresis, ...) "
                                       "into scans/results")
    p.add_argument("names", nargs="*", metavar="NAME", type=path("a study", noun="name"),
                   help="studies to run (default all; --list names them: box-scale, hysteresis, "
                        "failure-sites, ...)")
    p.add_argument("--out", type=path("output folder"), default=None, metavar="DIR",
                   help="where the result files go (default scans/results, where the report reads "
                        "them); a file there is replaced only with --force")
    p.add_argument("--tables", type=path("folder of the scan tables"), default=None, metavar="DIR",
                   help="where box-scale and passing-range read their scan tables (default "
                        "scans/results)")
    p.add_argument("--force", action="store_true", help="replace the result files in --out")
    p.add_argument("--list", action="store_true", help="list the studies and exit")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--summary", action="store_true",
                   help="run nothing: print the headline numbers of the result files in --out (the "
                        "exponents against H0 and W, the loops' widths and Maxwell strains)")
    p.add_argument("--json", action="store_true", help="with --summary: one JSON object (the "
                   "picture's numbers, validation.layering.picture.Picture; strains as fractions)")
    p.set_defaults(func=run, resume=starts_again("the studies finished before it are written"))


def _plan(args):
    """The studies to run, refused (InputError) before any work when a file they write exists
    without --force, a scan table they read is missing, or --out cannot be written."""
    from validation.layering.studies import NAMES, STUDIES, study
    bad = [n for n in args.names if n not in NAMES]  # here, not in the parser: NAMES loads numba
    if bad:
        raise InputError(f"NAME must be one of {', '.join(NAMES)} (a study), got {bad[0]!r}")
    todo = [study(n) for n in dict.fromkeys(args.names)] if args.names else list(STUDIES)
    out = Path(args.out) if args.out else paths.SCAN_RESULTS
    source = Path(args.tables) if args.tables else paths.SCAN_RESULTS
    writable_folder(out, "--out")
    if not args.force:
        there = [str(out / s.file) for s in todo if (out / s.file).exists()]
        if there:
            raise InputError(f"--force: {there[0]} exists" + (f" (and {len(there) - 1} more)" if len(there) > 1 else "")
                             + "; give --force to replace the committed results, or another --out")
    for s in todo:
        missing = [t for t in s.reads if not (source / f"{t}.json").is_file()]
        if missing:
            raise InputError(f"--tables: {source} has no {missing[0]}.json, which the {s.name} study "
                             f"reads (vacfrac sweep scans/{missing[0]}.toml --out {source})")
    return todo, out, source


def _pm(v, e):
    return f"{v:.3f} ± {e:.3f}"


def summary(args) -> int:
    """The headline numbers of the studies in --out (nothing is computed)."""
    from validation.layering.evidence import read_evidence
    from validation.layering.picture import picture
    from report.cli.output import dumps
    p = picture(read_evidence(Path(args.out) if args.out else paths.SCAN_RESULTS))
    if args.json:
        print(dumps(p.to_json()))
        return 0
    for label, f in (("wide boxes (W/H0 >= 1.5)", p.wide), ("tall boxes (W/H0 <= 0.6)", p.tall)):
        if f is not None:
            print(f"eps_vanish, one-point, {label}: p_H0 = {_pm(f.p_H0, f.p_H0_err)}, "
                  f"p_W = {_pm(f.p_W, f.p_W_err)} ({f.n_boxes} boxes, rms {100 * f.rms:.1f} %)")
    for lp in p.loops:
        print(f"m = {lp.m}: up {100 * lp.up:.4f} %, down {100 * lp.down:.4f} %, width "
              f"{100 * lp.width:.4f} ± {100 * lp.width_error:.4f} %, Maxwell {100 * lp.maxwell:.4f} "
              f"± {100 * lp.maxwell_error:.0e} % ({lp.maxwell_over_rows:.3f} eps_rows); perfect "
              f"lattice: width {100 * lp.perfect_width:.4f} %, Maxwell {100 * lp.perfect_maxwell:.4f} "
              f"± {100 * (lp.perfect_maxwell_error or 0):.1g} %")
    return 0


def run(args) -> int:
    if args.json and not args.summary:
        raise InputError("--json applies to --summary")
    if args.summary:
        return summary(args)
    if args.list:
        from validation.layering.studies import STUDIES
        for s in STUDIES:
            print(f"{s.name:17s} {s.file:22s} {s.cost:>7s}  {s.what}")
        return 0
    todo, out, source = _plan(args)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda text: None) if args.quiet else (lambda text: print(text, file=sys.stderr, flush=True))
    t_all = time.perf_counter()
    for k, s in enumerate(todo, 1):
        say(f"[{k}/{len(todo)}] {s.name} ({s.cost}): {s.what}")
        t0 = time.perf_counter()
        s.run(out, source, lambda text, name=s.name: say(f"    {name}: {text}"))
        say(f"[{k}/{len(todo)}] {s.name}: wrote {out / s.file} in {time.perf_counter() - t0:.1f} s")
    print(f"wrote {len(todo)} studies into {out} in {time.perf_counter() - t_all:.1f} s")
    return 0
