"""The ``vacfrac`` command line: theory, run, validate, studies, branches, sweep, report, bench.

One module per command, each with a ``register(sub)`` that adds its parser and sets ``func``.
To add a command, write ``report/cli/NAME.py`` with ``register(sub)`` and list it in ``COMMANDS``.
Heavy modules are imported inside each command's ``run``, so ``vacfrac theory`` never loads numba
and only ``vacfrac report`` loads matplotlib.
"""
from __future__ import annotations

import argparse
import sys

from report.cli import bench, branches, report, run, sweep, theory, validate
from report.cli.inputs import Parser, guarded, parse

# the order of the commands in ``vacfrac --help``
COMMANDS = (theory, run, validate, branches, sweep, report, bench)


def parser() -> argparse.ArgumentParser:
    p = Parser(prog="vacfrac", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.register(sub)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args, code = parse(parser(), argv)  # a usage error: one line, exit 2 (inputs.Parser)
    if args is None:
        return code
    args.argv = argv  # the command as typed, for the line an interrupt prints (cli.interrupts)
    return guarded(args.func, args)  # exit codes: report/cli/inputs.py
