"""The claims table's rows, wherever they are decided (validation.paper.claims, the scans'
claims, the size law's, the branch study's): a row is a dict with the keys CLAIM_COLUMNS, in
that order, plain JSON values; :func:`claims_csv` and :func:`claims_json` are the table's two
files (claims.csv, claims.json; NAME-claims.* of a scan)."""
from __future__ import annotations

import csv
import io

from .record import json_text
from .vocabulary import CLAIM_COLUMNS


def claim_row(claim, paper, theory, suite, err, verdict, reason, reproduced_by=None) -> dict:
    """One row: the claim, the paper's value, the theory's, the suite's, its bracket or error,
    the verdict (agrees, differs, partly, new, not computed), its reason and the runs: the one
    that reproduced the paper's value ("reproduced by: ...") or every one that did not ("not
    reproduced by any of: ...")."""
    return dict(claim=claim, paper=paper, theory=theory, suite=suite, bracket_or_error=err,
                verdict=verdict, reason=reason, reproduced_by=reproduced_by)


def complete(row: dict) -> dict:
    """``row`` with every column, in order (None where it has none)."""
    return {k: row.get(k) for k in CLAIM_COLUMNS}


def claims_csv(rows: list[dict]) -> str:
    """The comparison table as CSV text (columns CLAIM_COLUMNS; empty cells for None)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(CLAIM_COLUMNS), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if r.get(k) is None else r[k] for k in CLAIM_COLUMNS})
    return buf.getvalue()


def claims_json(rows: list[dict]) -> str:
    """The comparison table as a JSON list of row objects (keys CLAIM_COLUMNS): always valid JSON,
    a non-finite number written as null."""
    return json_text([complete(r) for r in rows], indent=1)
