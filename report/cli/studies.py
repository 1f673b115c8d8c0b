"""``vacfrac studies``: rerun the studies of the layering transition (validation.studies) into
scans/results, where the report reads them.

    vacfrac studies [NAME ...] [--out DIR] [--tables DIR] [--force] [--list] [--quiet]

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
    p.set_defaults(func=run, resume=starts_again("the studies finished before it are written"))


def _plan(args):
    """The studies to run, refused (InputError) before any work when a file they write exists
    without --force, a scan table they read is missing, or --out cannot be written."""
    from validation.studies import NAMES, STUDIES, study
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


def run(args) -> int:
    if args.list:
        from validation.studies import STUDIES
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
