"""Where results are kept: the result cache and the folder of generated files (one place each).

``DEFAULT_CACHE``: the analysis cache, ``$VACFRAC_CACHE`` or ``.cache/vacfrac`` in the repository.
``OUT_DIR``: every generated file the repository keeps (REPORT.md, index.html, figures/, claims,
timing), ``report/out``; ``BENCH_DIR``: the benchmark JSON that ``vacfrac bench`` writes and the
report reads, ``report/out/bench``.
"""
from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CACHE = Path(os.environ.get("VACFRAC_CACHE", REPO_ROOT / ".cache" / "vacfrac"))
OUT_DIR = REPO_ROOT / "report" / "out"
BENCH_DIR = OUT_DIR / "bench"
