"""Formatting of the report's text: strains in percent with their brackets, values with their
errors, Markdown tables, images and headings (pure string builders).

Strains are fractions in the data and printed in percent; every printed strain carries its
bisection bracket, every fitted number its one-standard-error, every count the word "exact".
Energies are in E R^2 (sim units).
"""
from __future__ import annotations

import math
import re

#: Order and names of the bracketed events (validation.analysis.critical).
EVENT_TITLES = {"symmetry_break": "mirror symmetry lost", "split": "split (fission)",
                "vanish": "vanish (rows drop)", "instability": "instability (jump)"}
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def pct(value, digits: int = 3) -> str:
    """A strain (fraction) in percent: ``pct(0.0588) -> '5.880 %'``; None -> '—'.

    >>> pct(0.05884375), pct(None)
    ('5.884 %', '—')
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{100.0 * value:.{digits}f} %"


def bracket(ev, digits: int = 3) -> str:
    """The bisection bracket of an event in percent, ``'[5.881, 5.888] %'``; None -> 'not seen'.

    >>> from validation.analysis.records import EventValue
    >>> bracket(EventValue(0.0588, (0.05881, 0.05888)))
    '[5.881, 5.888] %'
    """
    if not ev:
        return "not seen"
    lo, hi = ev.bracket
    return f"[{100 * lo:.{digits}f}, {100 * hi:.{digits}f}] %"


def event_cell(ev, digits: int = 3) -> str:
    """Value and bracket of an event (validation.analysis.records.EventValue) in one cell:
    ``'5.884 % [5.881, 5.888]'``."""
    if not ev:
        return "not seen"
    lo, hi = ev.bracket
    return f"{100 * ev.value:.{digits}f} % [{100 * lo:.{digits}f}, {100 * hi:.{digits}f}]"


def value_err(value, err, unit: str = "", digits: int = 4) -> str:
    """``'1.4158 ± 0.0127'`` (with a unit when given); None -> '—'."""
    if value is None:
        return "—"
    u = f" {unit}" if unit else ""
    if err is None:
        return f"{value:.{digits}g}{u} (no error estimate)"
    return f"{value:.{digits}g} ± {err:.2g}{u}"


def cell(v) -> str:
    """A table cell: None -> '—', pipes escaped, newlines removed."""
    if v is None:
        return "—"
    return str(v).replace("|", "\\|").replace("\n", " ")


def numbers_in(text: str) -> list[float]:
    """Every decimal number in ``text`` (the headline-table check reads cells with it).

    >>> numbers_in("5.884 % [5.881, 5.888] %")
    [5.884, 5.881, 5.888]
    """
    return [float(t) for t in _NUMBER.findall(str(text))]


def table(header, rows) -> list[str]:
    """A Markdown pipe table (lines)."""
    out = ["| " + " | ".join(cell(h) for h in header) + " |",
           "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return out


def image(path: str, caption: str) -> list[str]:
    """An image line and its caption paragraph (caption starts with the figure's name)."""
    alt = caption.replace("*", "").replace("[", "(").replace("]", ")")
    return [f"![{alt}]({path})", "", f"*{caption}*", ""]


def demote_headings(text: str, levels: int = 1) -> str:
    """Every Markdown heading of ``text`` moved ``levels`` deeper (to embed a section).

    >>> demote_headings("## Theory\\n### A\\ntext")
    '### Theory\\n#### A\\ntext'
    """
    out = []
    for line in text.splitlines():
        if line.startswith("#"):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


def g(v, digits=3):
    """A number of a benchmark file to ``digits`` significant digits; None -> '—', bools yes/no."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def _f(x, digits=4) -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"


def _pm(x, err, digits=3) -> str:
    if x is None:
        return "n/a"
    return f"{x:.{digits}f} ± {err:.{digits}f}"


def _attr(record, name):
    """``record.name``, None when there is no record (e.g. no contact families in a small box)."""
    return None if record is None else getattr(record, name)


def _pct(x, digits=2) -> str:
    return "n/a" if x is None else f"{100 * x:.{digits}f} %"
