"""Read the cache, compute, write the cache: one helper for every result validation keeps.

An entry is a checksummed JSON file (:mod:`sim.store.entry`: written atomically, sha256, its key and the
code version in its head). :func:`cached` returns the record an entry holds when it reads back
(checksum, key, code version and the record's own key check) and otherwise computes it and
writes the entry, so a damaged or stale entry is recomputed, never trusted.
"""
from __future__ import annotations

from pathlib import Path

from sim.store.entry import read_cache_entry, write_cache_entry
from sim.version import code_version


def cached(path, key: str, compute, decode, *, force: bool = False, say=None):
    """``(record, computed)``: the record of the entry at ``path`` (``decode``: its JSON to the
    record, e.g. ``SceneAnalysis.from_json``), or ``compute()``'s, then written there
    (``record.to_json()``); ``computed`` says which. ``path`` None: no cache, compute. ``force``:
    compute and write even when the entry reads back. ``say(text)``: told of a damaged entry
    (default: a line on stderr, sim.store.entry)."""
    if path is not None and not force:
        got = read_cache_entry(Path(path), key=key, version=code_version(), decode=decode, say=say)
        if got is not None:
            return got, False
    result = compute()
    if path is not None:
        write_cache_entry(Path(path), result.to_json(), key=key, version=code_version(), say=say)
    return result, True
