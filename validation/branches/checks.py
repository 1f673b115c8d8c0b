"""Whether a scene's diagram closes: every change of the Morse index along every continued branch
is a located special point.

Between two consecutive points k, k + 1 of a branch whose Morse indices differ, a located point
must lie with the same index change (before, after): on that branch, between the same points or
the pair before or after (at a fold the count can change a step before or after the strain turns);
or, for a segment of the stable path (continued in all coordinates, where a symmetric state's
pitchfork shows only as the index change at which the segment stops), a pitchfork or branch point
of any branch inside the pair's strain bracket with the same index before it.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..record import Record


@dataclass(frozen=True)
class IndexChange(Record):
    """An index change along branch ``branch`` between strains ``lo`` and ``hi`` (the points'
    order along the branch), the indices (before, after) and the located point that explains it
    (its number in Branches.branch_points, None: unexplained)."""

    TUPLES = ("morse_index",)

    branch: int
    lo: float
    hi: float
    morse_index: tuple
    point: int | None


def _explains(p, k, i, br, lo, hi, before, after) -> bool:
    if p.branch == k:
        return (tuple(p.morse_index) == (before, after) and bool(p.bracket)
                and abs(p.bracket[0] - i) <= 1)
    a, b = min(lo, hi), max(lo, hi)
    # a path segment's stop at a symmetric state's pitchfork: the diagram's point there (its own
    # index change may count a second block crossing within the same step)
    return (br.from_point is None and not br.symmetric and p.kind != "fold"
            and p.morse_index[0] == before and a - 1e-12 <= p.value <= b + 1e-12)


def index_changes(record) -> tuple:
    """Every index change of every branch of ``record`` (validation.branches.records.Branches)
    with the located point that explains it (module docstring)."""
    out = []
    for k, br in enumerate(record.branches):
        for i, (a, b) in enumerate(zip(br.points, br.points[1:])):
            if a.morse_index is None or b.morse_index is None or a.morse_index == b.morse_index:
                continue
            hit = next((n for n, p in enumerate(record.branch_points)
                        if _explains(p, k, i, br, a.strain, b.strain, a.morse_index,
                                     b.morse_index)), None)
            out.append(IndexChange(k, a.strain, b.strain, (a.morse_index, b.morse_index), hit))
    return tuple(out)


def unexplained(record) -> tuple:
    """The index changes no located point explains."""
    return tuple(c for c in index_changes(record) if c.point is None)
