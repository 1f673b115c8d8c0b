"""``vacfrac report``: regenerate REPORT.md, index.html and figures/*.png (see report.build)."""
from __future__ import annotations

import sys

from report.cli.interrupts import resumes


def _positive_int(text):
    import argparse
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"jobs must be an integer >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"jobs must be an integer >= 1, got {v}")
    return v


def register(sub) -> None:
    p = sub.add_parser("report", help="regenerate the report (REPORT.md, index.html, figures)")
    p.add_argument("--quick", action="store_true",
                   help="small scenes (m = 8, n = 7; sizes 6, 8, 10; Table 1 at m = 8): for tests")
    p.add_argument("--force", action="store_true", help="recompute every scene even if cached")
    p.add_argument("--jobs", type=_positive_int, default=None,
                   help="parallel processes, >= 1 (default: the number of CPUs)")
    p.add_argument("--out", default=None, help="output folder (default report/out in the repository)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run the scenes on the workers of this dask scheduler (as vacfrac sweep)")
    p.add_argument("--cache-dir", default=None, dest="cache_dir",
                   help="result cache (default $VACFRAC_CACHE or .cache/vacfrac in the repository)")
    p.set_defaults(func=run, resume=resumes("with the scenes finished so far (cached)"))


def run(args) -> int:
    from report.build import build_report
    from report.cli.inputs import writable_folder
    from validation.paths import DEFAULT_CACHE, OUT_DIR
    writable_folder(args.out or OUT_DIR, "--out")  # before any work; refused: exit 2
    writable_folder(args.cache_dir or DEFAULT_CACHE, "--cache-dir")
    client = None
    if args.scheduler:
        from report.cli.sweep import connect
        client = connect(args.scheduler, timeout=5.0)  # unreachable: one line, exit 2
    try:
        info = build_report(args.out or OUT_DIR, quick=args.quick, force=args.force, jobs=args.jobs,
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
