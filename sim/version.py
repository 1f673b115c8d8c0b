"""The code version: the package version plus a content hash of the source that computes results.

Results caches are keyed by (scene key, code version), so editing the physics invalidates them and
editing anything else does not. The hash covers every .py file of theory/, sim/ and validation/,
their subpackages included (validation/bench/suite/, ...), by path and content.

``$VACFRAC_CODE_VERSION`` pins the code version to a given string instead (for comparing two
checkouts on one cache: build the first, then build the second with the first's version pinned;
the pinned string is what results and REPORT.md then carry). It must be a version as this module
writes one, ``<package version>+<12 hex digits>``.
"""
from __future__ import annotations

import functools
import hashlib
import os
import re
from importlib import metadata
from pathlib import Path

_PACKAGES = ("theory", "sim", "validation")
#: the environment variable that pins the code version (module docstring)
PIN = "VACFRAC_CODE_VERSION"
_VERSION_RE = re.compile(r"[0-9A-Za-z.]+\+[0-9a-f]{12}")


ROOT = Path(__file__).resolve().parent.parent


def source_files(packages: tuple = _PACKAGES, root: Path = ROOT) -> list[str]:
    """The files the hash covers: every .py below each package folder of ``root``, as sorted posix
    paths relative to it (``validation/bench/suite/sweep.py``)."""
    root = Path(root)
    return sorted(p.relative_to(root).as_posix() for pkg in packages
                  for p in (root / pkg).rglob("*.py") if "__pycache__" not in p.parts)


@functools.lru_cache(maxsize=None)
def source_hash(packages: tuple = _PACKAGES, root: Path = ROOT) -> str:
    """12 hex digits of sha256 over the .py files of the given packages and their subpackages
    (each file's path relative to ``root``, then its contents)."""
    h = hashlib.sha256()
    for rel in source_files(packages, root):
        h.update(rel.encode())
        h.update((Path(root) / rel).read_bytes())
    return h.hexdigest()[:12]


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """'<version>+<12 hex digits of sha256 over the .py files of theory, sim, validation>', or
    ``$VACFRAC_CODE_VERSION`` when set (ValueError naming it when it is not such a version)."""
    pinned = os.environ.get(PIN)
    if pinned is not None:
        if not _VERSION_RE.fullmatch(pinned):
            raise ValueError(f"{PIN} must be a code version <package version>+<12 hex digits> "
                             f"(e.g. 0.1.0+0123456789ab), got {pinned!r}")
        return pinned
    try:
        ver = metadata.version("vacfrac")
    except metadata.PackageNotFoundError:
        ver = "0+unknown"
    return f"{ver}+{source_hash()}"
