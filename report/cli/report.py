"""``vacfrac report``: regenerate REPORT.md, index.html and figures/*.png (see report.build)."""
from __future__ import annotations

import os
import sys
from pathlib import Path

from report import paths
from report.cli.inputs import InputError, integer, path, writable_folder
from report.cli.interrupts import resumes
from report.cli.sweep import connect

#: the file that marks a folder as a report's (written by every build)
MARK = "REPORT.md"


def cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def jobs_max() -> int:
    """The most --jobs: twice the CPUs (each scene runs on one core, so more processes would only
    wait and hold memory, ~0.3 GB each; twice, so that the parallel path runs on one CPU too)."""
    return 2 * cpus()


def register(sub) -> None:
    p = sub.add_parser("report", help="regenerate the report (REPORT.md, index.html, figures)")
    p.add_argument("--quick", action="store_true",
                   help="small scenes (m = 8, n = 7; sizes 6, 8, 10; Table 1 at m = 8): for tests")
    p.add_argument("--force", action="store_true", help="recompute every scene even if cached")
    p.add_argument("--jobs", type=integer("parallel processes, at most twice this machine's CPUs",
                                          1, jobs_max()), default=None,
                   help=f"parallel processes, in [1, {jobs_max()}] (twice this machine's CPUs: each "
                        "scene runs on one core, so more processes would only wait and hold memory; "
                        "default: one per CPU)")
    p.add_argument("--out", type=path("output folder"), default=None,
                   help="output folder (default report/out in the repository): a new or empty "
                        "folder, or one holding an earlier report (REPORT.md), which is replaced")
    p.add_argument("--scheduler", metavar="ADDRESS", type=path("a dask scheduler", "address"),
                   default=None,
                   help="run the scenes on the workers of this dask scheduler (as vacfrac sweep)")
    p.add_argument("--cache-dir", type=path("result cache folder"), default=None, dest="cache_dir",
                   help="result cache (default $VACFRAC_CACHE or .cache/vacfrac in the repository)")
    p.set_defaults(func=run, resume=resumes("with the scenes finished so far (cached)"))


def check_report_folder(out) -> None:
    """Refuse (InputError naming --out) a folder that holds files but no report: a build writes
    REPORT.md, index.html, claims.*, TIMING.md, timing.json there and replaces figures/*.png."""
    out = Path(out)
    if out.is_dir() and not (out / MARK).is_file() and any(out.iterdir()):
        raise InputError(f"--out: {out} is not empty and holds no vacfrac report ({MARK}); a build "
                         "would replace its files: give a new or empty folder, or a report's")


def run(args) -> int:
    from report.build import build_report
    out = args.out or paths.OUT_DIR
    writable_folder(out, "--out")  # before any work; refused: exit 2
    check_report_folder(out)
    writable_folder(args.cache_dir or paths.DEFAULT_CACHE, "--cache-dir")
    client = None
    if args.scheduler:
        client = connect(args.scheduler, timeout=5.0)  # unreachable: one line, exit 2
    try:
        info = build_report(out, quick=args.quick, force=args.force, jobs=args.jobs,
                            cache_dir=args.cache_dir, client=client)
    finally:
        if client is not None:
            client.close()
    print(f"wrote {info['out']}/REPORT.md, index.html, TIMING.md and {len(info['figures'])} figures "
          f"({info['n_scenes']} scenes: {len(info['computed'])} computed, "
          f"{info['n_scenes'] - len(info['computed'])} from the cache) in {info['wall_s']:.1f} s")
    for label, err in info["failed"].items():
        print(f"warning: scene {label} failed: {err}", file=sys.stderr)
    return 0
