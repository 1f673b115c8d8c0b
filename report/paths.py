"""Where the checkout keeps what the command line and the report read and write, one place each
(validation takes every folder from its caller, so that it runs as well from an installed
package):

``DEFAULT_CACHE``: the result cache of the command line, ``$VACFRAC_CACHE``, else ``.cache/vacfrac``
in the repository when run from a checkout, else the user's cache folder
(``$XDG_CACHE_HOME`` or ``~/.cache``, ``vacfrac/results``): never the current folder, never an
installed package's folder;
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


def _default_cache() -> Path:
    if os.environ.get("VACFRAC_CACHE"):
        return Path(os.environ["VACFRAC_CACHE"])
    if (REPO_ROOT / "pyproject.toml").is_file():  # a checkout (an editable install, make)
        return REPO_ROOT / ".cache" / "vacfrac"
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "vacfrac" / "results"


DEFAULT_CACHE = _default_cache()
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
