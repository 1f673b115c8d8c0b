"""Where the checkout keeps what the command line and the report read and write, one place each
(validation takes every folder from its caller, so that it runs as well from an installed
package):

``DEFAULT_CACHE``: the result cache, ``$VACFRAC_CACHE`` or ``.cache/vacfrac`` in the repository;
``OUT_DIR``: every generated file the repository keeps (REPORT.md, index.html, figures/, claims,
timing), ``report/out``; ``BENCH_DIR``: the benchmark JSON that ``vacfrac bench`` writes and the
report reads, ``report/out/bench``; ``SCAN_RESULTS``: the committed scan tables and studies the
report reads (the size law's tables), ``scans/results``; ``PEERS_VENV``: the peers' venv of
``make peers``, and :func:`peers_python`, the interpreter that runs the peers.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CACHE = Path(os.environ.get("VACFRAC_CACHE", REPO_ROOT / ".cache" / "vacfrac"))
OUT_DIR = REPO_ROOT / "report" / "out"
BENCH_DIR = OUT_DIR / "bench"
SCAN_RESULTS = REPO_ROOT / "scans" / "results"
PEERS_VENV = REPO_ROOT / ".venv-peers"


def peers_python() -> str:
    """The interpreter that runs the peers: ``$VACFRAC_PEERS_PYTHON``, else the peers' venv
    (``make peers``), else this interpreter (peers installed with ``pip install -e '.[peers]'``)."""
    env = os.environ.get("VACFRAC_PEERS_PYTHON")
    if env:
        return env
    p = PEERS_VENV / "bin" / "python"
    return str(p) if p.exists() else sys.executable
