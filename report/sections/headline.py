"""The report's headline from the claim rows (validation's claims table, dicts with the keys of
``validation.claim.COLUMNS``): a table of the paper's claims with short cells (claim | paper |
this suite [bracket] | verdict | note), the Table 1 rows as one row, the suite's new findings in a
table of their own, and numbered notes carrying each row's reason and the runs that reproduce it (or all that were tried).

The rows' words belong to validation; this module only decides the shape: which row goes where,
the rounding of a bracketed strain to what its bracket supports (:func:`bracketed`), physics names
for code names (:data:`PHYSICS_NAMES`) and the bound on a cell (:data:`CELL_MAX`; a longer text
is cut at a clause and given whole in the row's note).
"""
from __future__ import annotations

import math
import re

from ..format import table

#: the most characters of a headline cell (a longer text is cut, and given whole in the note)
CELL_MAX = 60
#: code names in the claims' words -> the physics they stand for
PHYSICS_NAMES = (("fold_stable", "stable fold"), ("fold_symmetric", "symmetric branch's end"),
                 ("eps_split", "ε_split"), ("eps_vanish", "ε_vanish"), ("eps_rows", "ε_rows"),
                 ("eps_c", "ε_c"), ("eps_y", "ε_y"), ("eps", "ε"), ("+-", "±"), ("sqrt(3)", "√3"),
                 ("alpha", "α"), ("tau", "τ"), ("pi", "π"), ("m -> infinity", "m → ∞"),
                 ("->", "→"))
#: the verdicts of a paper claim; "new" marks a finding the paper does not discuss
NEW = "new"
_STRAIN = re.compile(r"(?:^|(?<= ))([-\d.]+) %$")
_BRACKET = re.compile(r"^\[([-\d.]+), ([-\d.]+)\] %")


def physics(text: str) -> str:
    """Code names replaced by the physics they name (whole words only).

    >>> physics("fold_stable = 6.560 %; eps_split +- 0.1, eps -> 0")
    'stable fold = 6.560 %; ε_split ± 0.1, ε → 0'
    """
    for code, name in PHYSICS_NAMES:
        if code[0].isalpha():
            text = re.sub(rf"(?<![\w]){re.escape(code)}(?![\w])", name, text)
        else:
            text = text.replace(code, name)
    return text


def bracketed(value_pct: float, lo_pct: float, hi_pct: float) -> str:
    """A bisected strain (in %) rounded to what its bracket supports: one decimal finer than the
    bracket width's leading digit, at most 2 decimals (1e-4 of H0, the bisection's resolution; the
    paper quotes one or two digits), the bracket rounded outwards so that it still holds the event.

    >>> bracketed(6.366, 6.362, 6.369)
    '6.37 % [6.36, 6.37]'
    >>> bracketed(5.0, 4.5, 5.5)
    '5.0 % [4.5, 5.5]'
    >>> bracketed(7.0, 6.0, 8.0)
    '7.0 % [6.0, 8.0]'
    """
    width = hi_pct - lo_pct
    d = 2 if width <= 0 else max(0, min(2, 1 - math.floor(math.log10(width))))
    q = 10.0 ** d
    lo, hi = math.floor(lo_pct * q + 1e-9) / q, math.ceil(hi_pct * q - 1e-9) / q
    return f"{value_pct:.{d}f} % [{lo:.{d}f}, {hi:.{d}f}]"


def short(text: str, limit: int = CELL_MAX) -> tuple[str, bool]:
    """(the text cut to ``limit`` characters at its first clause, whether it was cut).

    >>> short("2 energy drops at 5.6 %, 5.8 %; 2 dislocations left at 9.6 %", 40)
    ('2 energy drops at 5.6 %, 5.8 %', True)
    >>> short("m=10: 11.24 %, m=20: 6.56 %, m=30: 4.61 %, m=40: 3.63 %, m=50: 2.9 %", 40)
    ('m=10: 11.24 %, m=20: 6.56 %, m=30:…', True)
    >>> short("19 → 18")
    ('19 → 18', False)
    """
    if len(text) <= limit:
        return text, False
    for sep in ("; ", " ("):
        head = text.split(sep, 1)[0]
        if 15 <= len(head) <= limit:
            return head, True
    cut = text[:limit - 1].rsplit(" ", 1)[0]
    return cut + "…", True


def suite_cell(row: dict) -> tuple[str, list[str]]:
    """(this suite's cell with its bracket, what the note must add: the whole texts cut)."""
    suite, err = row.get("suite") or "—", row.get("bracket_or_error") or ""
    m, b = _STRAIN.search(suite), _BRACKET.match(err.removeprefix("bisected "))
    extra = []
    if m and b:
        cell = physics(suite[:m.start()]) + bracketed(float(m.group(1)), float(b.group(1)), float(b.group(2)))
        rest = err.removeprefix("bisected ")[b.end():].lstrip("; ").strip()
        if rest:
            extra.append(physics(rest))
        return cell, extra
    bracket = f" [{physics(err)}]" if err and err not in ("—", "exact count") else ""
    keep = bracket if len(bracket) <= CELL_MAX // 2 else ""
    head, was_cut = short(physics(suite), CELL_MAX - len(keep))
    if was_cut or keep != bracket:
        extra.append(f"this suite: {physics(suite)}{bracket}")
    return head + keep, extra


def claim_cell(text: str) -> tuple[str, list[str]]:
    """The claim, its long parentheses moved to the note.

    >>> claim_cell("the perfect lattice's first instability (its rows drop) for m -> infinity (size law, m = 10..317)")
    ("the perfect lattice's first instability", ['size law, m = 10..317', "the perfect lattice's first instability (its rows drop) for m → ∞"])
    """
    long = re.findall(r" \(([^()]{20,})\)", text)
    base = re.sub(r" \(([^()]{20,})\)", "", text)
    cut, was_cut = short(physics(base))
    return cut, [physics(p) for p in long] + ([physics(base)] if was_cut else [])


def _note(row: dict, extra: list[str]) -> str:
    parts = [*extra, physics(row.get("reason") or "")]
    runs = row.get("reproduced_by") or ""
    if runs and runs != "—":
        parts.append(physics(runs))
    return "; ".join(p.rstrip(".") for p in parts if p) + "."


def is_table1(row: dict) -> bool:
    return (row.get("claim") or "").startswith("Table 1")


def table1_row(rows: list[dict], section: str) -> list[str]:
    """The Table 1 rows as one: the paper's range, how many settings the suite matches."""
    whole = [r for r in rows if (r.get("claim") or "").startswith("Table 1 as a whole")]
    values = [r for r in rows if r not in whole]
    papers = [float(x) for r in values for x in re.findall(r"[\d.]+", r.get("paper") or "")]
    agree = sum(r.get("verdict") == "agrees" for r in values)
    paper = f"{min(papers):g}-{max(papers):g} %" if papers else "—"
    if whole:  # the trend needs one reading for all values: the whole row's verdict decides
        verdict = whole[0].get("verdict")
        best = re.search(r"(\d+) of (\d+) values", whole[0].get("suite") or "")
        suite = (f"{agree} of {len(values)} singly; one reading: "
                 f"{best[1] if best else '?'} of {len(values)}")
    else:
        verdict = "agrees" if agree == len(values) else ("differs" if agree == 0 else "partly")
        suite = f"{agree} of {len(values)} at the paper's push"
    return [f"Table 1: ε_c against the relaxation's τ and s ({len(values)} settings)", paper,
            suite, verdict, section]


def summary_facts(rows: list[dict], most: int = 5) -> dict:
    """What the summary says of the headline: ``counts`` (total, agrees, differs, partly, new;
    Table 1 counted as one claim) and the short names of the claims of each verdict (at most
    ``most``, then "…")."""
    names: dict = {"agrees": [], "differs": [], "partly": [], NEW: []}
    t1 = [r for r in rows if is_table1(r)]
    for r in rows:
        if is_table1(r) and r is not t1[0]:
            continue
        verdict = table1_row(t1, "")[3] if is_table1(r) else r.get("verdict")
        name = "Table 1" if is_table1(r) else claim_cell(r.get("claim") or "")[0]
        names.setdefault(verdict, []).append(name)

    def listed(v):
        xs = names.get(v, [])
        return "; ".join(xs[:most]) + ("; …" if len(xs) > most else "") if xs else "none"
    counts = {v: len(xs) for v, xs in names.items()}
    counts["total"] = sum(n for v, n in counts.items() if v != NEW)
    return dict(counts=counts, agree_names=listed("agrees"),
                differ_names=listed("differs") + ("; partly: " + listed("partly") if names["partly"] else ""),
                new_names=listed(NEW))


def headline_markdown(rows: list[dict], table1_section: str = "section 6") -> list[str]:
    """The headline (see the module docstring) from the claim rows, in their order."""
    paper_rows, notes, new_rows, t1 = [], [], [], [r for r in rows if is_table1(r)]
    # the paper's claims first, then the new findings: the notes are numbered in reading order
    for r in [r for r in rows if r.get("verdict") != NEW] + [r for r in rows if r.get("verdict") == NEW]:
        if is_table1(r):
            if r is t1[0]:
                paper_rows.append(table1_row(t1, table1_section))
            continue
        claim, extra_c = claim_cell(r.get("claim") or "")
        suite, extra_s = suite_cell(r)
        notes.append(_note(r, extra_c + extra_s))
        ref = f"[{len(notes)}]"
        if r.get("verdict") == NEW:
            new_rows.append([claim, suite, ref])
        else:
            paper_rows.append([claim, physics(short(r.get("paper") or "—")[0]), suite, r.get("verdict"), ref])
    counts: dict = {}
    for r in paper_rows:
        counts[r[3]] = counts.get(r[3], 0) + 1
    out = table(("claim", "paper", "this suite [bracket]", "verdict", "note"), paper_rows)
    out += ["", f"{len(paper_rows)} claims of the paper: "
            + ", ".join(f"{v} {n}" for v, n in sorted(counts.items(), key=lambda t: str(t[0]))) + ".", ""]
    if new_rows:
        out += ["What the suite finds that the paper does not discuss:", ""]
        out += table(("finding", "this suite [bracket]", "note"), new_rows) + [""]
    out += ["Notes:", ""] + [f"{k}. {n}" for k, n in enumerate(notes, 1)]
    return out
