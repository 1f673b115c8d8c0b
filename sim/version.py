"""The code version: the package version plus a content hash of the source that computes results.

Results caches are keyed by (scene key, code version), so editing the physics invalidates them and
editing anything else does not.
"""
from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path

_PACKAGES = ("theory", "sim", "validation")


@functools.lru_cache(maxsize=None)
def source_hash(packages: tuple = _PACKAGES) -> str:
    """12 hex digits of sha256 over the .py files of the given packages (names and contents)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for pkg in packages:
        for path in sorted((root / pkg).glob("*.py")):
            h.update(f"{pkg}/{path.name}".encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:12]


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """'<version>+<12 hex digits of sha256 over the .py files of theory, sim, validation>'."""
    try:
        ver = metadata.version("vacfrac")
    except metadata.PackageNotFoundError:
        ver = "0+unknown"
    return f"{ver}+{source_hash()}"
