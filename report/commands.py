"""Subcommands that need validation or report, registered into the ``vacfrac`` parser.

Each lives in its own module with a ``register(sub)`` function: cmd_validate (validate),
cmd_report (report), cmd_bench (bench). A module not written yet is skipped.
"""
from __future__ import annotations

import importlib


def register(sub) -> None:
    for name in ("cmd_validate", "cmd_report", "cmd_bench"):
        try:
            mod = importlib.import_module(f"report.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"report.{name}":
                raise
            continue
        mod.register(sub)
