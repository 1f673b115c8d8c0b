"""The command line's checks of its input, shared by every command, and its exit-code convention.

Exit codes: 0 done; 2 bad input, refused before any work with one line on stderr naming the flag,
field or path and its valid range (argparse usage errors included: :class:`Parser`); 1 work that
ran and failed, one line saying what to change (a relaxation that did not converge, a file system
that failed midway); 130 interrupted (one line naming the command that resumes the work,
:mod:`report.cli.interrupts`). No traceback, unless ``VACFRAC_DEBUG=1`` asks for one.
"""
from __future__ import annotations

import argparse
import math
import os
import shlex
import sys

from report.cli.interrupts import Interrupts, interrupted_line

BAD_INPUT, FAILED, INTERRUPTED = 2, 1, 130


class InputError(ValueError):
    """Bad input found by the command line itself (one line)."""


class Parser(argparse.ArgumentParser):
    """argparse with the suite's convention: a usage error is one line and exit code 2."""

    def error(self, message):
        self.exit(BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def integer(what, lo, hi=None):
    """An argparse type: an integer in [lo, hi] (hi None: no bound); the error names the range."""
    rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"

    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer {rng} ({what}), got {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be an integer {rng} ({what}), got {v}")
        return v
    parse.__name__ = "integer"
    return parse


def real(what, lo, hi, lo_open=False, hi_open=False):
    """An argparse type: a finite real number in the interval; the error names it."""
    rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"

    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a real number in {rng} ({what}), got {text!r}") from None
        ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            raise argparse.ArgumentTypeError(f"must be finite and in {rng} ({what}), got {text}")
        return v
    parse.__name__ = "real"
    return parse


def path(what, noun="path"):
    """An argparse type: a ``noun`` (path, address) that is not empty (an empty path would quietly
    mean the current folder) and holds no NUL byte; the error names ``what``."""
    def parse(text):
        if not text.strip():
            raise argparse.ArgumentTypeError(f"must be a non-empty {noun} ({what}), got {text!r}")
        if "\x00" in text:
            raise argparse.ArgumentTypeError(f"must be a {noun} without NUL bytes ({what})")
        return text
    parse.__name__ = noun
    return parse


def one_of(what, options):
    """An argparse type: one of ``options`` (the error lists them)."""
    def parse(text):
        if text not in options:
            raise argparse.ArgumentTypeError(f"must be one of {', '.join(options)} ({what}), got {text!r}")
        return text
    parse.__name__ = "name"
    return parse


def m_max() -> int:
    """The largest m of the size series (n = m - 1) within the scene's site cap (10000)."""
    from sim.scene import MAX_SITES, n_sites
    m = math.isqrt(MAX_SITES) + 1
    while n_sites(m, m - 1) > MAX_SITES:
        m -= 1
    return m


def m_min(name) -> int:
    """The smallest m of the built-in case ``name`` (n = m - 1): the first that places its
    vacancies (m = 2 has no site at x = W/2; two-vacancies needs a site 4 beyond the centre)."""
    from sim.scene import named_scene
    for m in range(2, 64):
        try:
            named_scene(name, m=m)
            return m
        except ValueError:
            continue
    raise ValueError(f"no size of {name} up to m = 63 places its vacancies")  # not reached


def check_m(name, m, flag="--m") -> None:
    """Refuse (InputError naming ``flag`` and the case's range) an m the case ``name`` cannot
    take; None (the default size) passes."""
    if m is None:
        return
    lo, hi = m_min(name), m_max()
    if not lo <= m <= hi:
        raise InputError(f"{flag} must be an integer in [{lo}, {hi}] for the {name} scene "
                         f"(n = m - 1; below {lo} its vacancies have no lattice site, above {hi} "
                         f"the scene exceeds 1e8 sites), got {m}")


def add_scene_args(p, default_help="a built-in case") -> None:
    """SCENE.toml, --scene, --m and --seed, one definition for every command that takes a scene."""
    from sim.scene import NAMED
    p.add_argument("scene_file", nargs="?", metavar="SCENE.toml", type=path("a scene file"),
                   help="a scene file (TOML)")
    p.add_argument("--scene", metavar="NAME", type=one_of("a built-in scene", NAMED),
                   help=f"{default_help}: {', '.join(NAMED)}")
    p.add_argument("--m", type=integer("particles per long row; n = m - 1", 2, m_max()), default=None,
                   help=f"size series: m particles per long row, n = m - 1: an integer in [3, "
                        f"{m_max()}] ([2, ...] for perfect, [9, ...] for two-vacancies; "
                        "this machine's memory may allow less)")
    p.add_argument("--seed", type=integer("the jitter's seed", 0, 2 ** 63 - 1), default=None,
                   help="seed of the symmetry-breaking jitter, an integer in [0, 2^63 - 1] (default "
                        "0; the three-point vacancy takes one of two branches depending on it)")


def scene_from_args(args, default=None):
    """The scene the arguments name, checked (fields, file, and that this machine can hold it);
    InputError or ValueError (one line) otherwise."""
    from sim.scene import named_scene
    from sim.scene_file import load_scene_toml
    if args.scene_file and args.scene:
        raise InputError("give either SCENE.toml or --scene NAME, not both")
    if args.scene_file:
        if args.seed is not None:
            raise InputError("--seed applies to a built-in --scene; set seed in the TOML file")
        if args.m is not None:
            raise InputError("--m applies to a built-in --scene; set m and n in the TOML file")
        scene = load_scene_toml(args.scene_file)
    elif args.scene or default:
        name = args.scene or default
        check_m(name, args.m)
        seed = {} if args.seed is None else {"seed": args.seed}
        scene = named_scene(name, m=args.m, **seed)
    else:
        raise InputError("give SCENE.toml or --scene NAME")
    scene.check_memory()
    return scene


def writable_folder(path, flag) -> None:
    """Refuse (InputError, before any work) a folder that is a file, lies under a file or cannot
    be written; the message names ``flag``."""
    from sim.store.run_folder import check_out_folder, RunFolderError
    try:
        check_out_folder(path)
    except RunFolderError as exc:
        raise InputError(f"{flag}: {exc}") from None


def restart_command(args, out) -> str:
    """The command that runs ``args``'s scene afresh into ``out``."""
    words = ["vacfrac", args.command]
    if args.scene_file:
        words.append(args.scene_file)
    else:
        words += ["--scene", args.scene]
        words += [] if args.m is None else ["--m", str(args.m)]
        words += [] if args.seed is None else ["--seed", str(args.seed)]
    return shlex.join(words + ["--out", str(out), "--force"])


def parse(parser, argv):
    """``(args, None)``, or ``(None, exit code)`` when argparse stopped (--help: 0, usage: 2)."""
    try:
        return parser.parse_args(argv), None
    except SystemExit as exc:
        return None, exc.code if isinstance(exc.code, int) else BAD_INPUT


def guarded(func, args) -> int:
    """Run a command: its refusals and failures become one line on stderr and an exit code;
    Ctrl-C and SIGTERM as report.cli.interrupts says (the line names ``args.resume``'s command)."""
    if os.environ.get("VACFRAC_DEBUG") == "1":
        return int(func(args) or 0)
    with Interrupts(args) as stop:
        try:
            code = _checked(func, args)
        except KeyboardInterrupt:
            code = _fail(INTERRUPTED, interrupted_line(args))
        stop.said(code)  # a command that handled a signal itself (vacfrac sweep) said its line
    return code


def _checked(func, args) -> int:
    try:
        return int(func(args) or 0)
    except RuntimeError as exc:
        protocol = sys.modules.get("sim.protocol")  # not imported: no ConvergenceError (and no numba)
        if protocol is None or not isinstance(exc, protocol.ConvergenceError):
            raise
        return _fail(FAILED, f"{exc}")
    except ValueError as exc:  # the suite's refusals: a field, a file, a checkpoint, a folder
        return _fail(BAD_INPUT, f"{exc}")
    except MemoryError:
        return _fail(FAILED, "out of memory; use a smaller scene (m, n)")
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(FAILED, f"{where}{exc.strerror or exc}")


def _fail(code, text) -> int:
    print("error: " + " ".join(str(text).split()), file=sys.stderr)
    return code
