"""Subcommands that need validation or report: registered into the ``vacfrac`` parser."""
from __future__ import annotations


def register(sub) -> None:
    """Add the validate, report and bench subcommands (none yet)."""
    return None
