"""Glide of the dislocations: their paths followed from push to push, the direction of those
paths and of their Burgers vectors, and the verdict on the paper's ±60° glide.

Input is the per-step data of an analysis result (``steps``, each with its ``dislocations``).
Results are frozen records with ``to_json``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .defects import Dislocation, track_dislocations
from ..record import Record

#: Largest jump (units of R) of a dislocation between two recorded steps that still counts as the
#: same dislocation when glide paths are traced: glide moves one per push by about one bond (2 R).
GLIDE_MAX_JUMP = 4.5
#: A traced dislocation counts as gliding when its end points are this far apart (R): half a bond.
MIN_GLIDE_LENGTH = 1.0
#: The glide agrees with the paper's ±60° when its mean line angle is within max(2 std, this) degrees.
GLIDE_ANGLE_SLACK_DEG = 10.0


@dataclass(frozen=True)
class GlidePoint(Record):
    """One dislocation (b != 0) at one recorded step: position (R), angle of b from +x (deg)."""

    step: int
    strain: float
    x: float
    y: float
    angle_deg: float


@dataclass(frozen=True)
class GlideTrack(Record):
    """One dislocation followed over consecutive recorded steps."""

    NESTED = {"points": ("tuple", GlidePoint)}

    points: tuple[GlidePoint, ...]

    @property
    def length(self) -> float:
        """Distance (R) from the first to the last point."""
        a, b = self.points[0], self.points[-1]
        return math.hypot(b.x - a.x, b.y - a.y)


@dataclass(frozen=True)
class GlideSummary(Record):
    """Direction of the glide: line angles (deg, [0, 90]) of each track's displacement (``move``)
    and of the Burgers vectors along the tracks (``burgers``), mean and standard deviation over
    tracks; ``max_length`` the longest track (R)."""

    DERIVED = ("along_60",)

    n_tracks: int
    move_mean: float
    move_std: float
    burgers_mean: float
    burgers_std: float
    max_length: float

    @property
    def along_60(self) -> bool:
        """The paper's ±60°: mean line angle within max(2 std, GLIDE_ANGLE_SLACK_DEG) of 60°."""
        return abs(self.move_mean - 60.0) <= max(2 * self.move_std, GLIDE_ANGLE_SLACK_DEG)


def _dislocations(step) -> list[Dislocation]:
    out = []
    for d in step.get("dislocations") or []:
        if not d.get("b"):
            continue
        b = np.asarray(d["burgers"], float)
        out.append(Dislocation(0, 0, np.asarray(d["position"], float), b, float(d["b"]),
                               math.radians(d["angle_deg"] or 0.0), b / d["b"]))
    return out


def glide_tracks(steps, max_jump: float = GLIDE_MAX_JUMP, upto_strain: float | None = None,
                 min_length: float = MIN_GLIDE_LENGTH) -> tuple[GlideTrack, ...]:
    """Paths of the dislocations with a non-zero Burgers vector, followed from step to step with
    :func:`validation.analysis.defects.track_dislocations` (same-sign Burgers vector, jumps <= ``max_jump``
    R), up to strain ``upto_strain``; only tracks whose end points are at least ``min_length`` R
    apart (a glide, not a core breathing in place)."""
    tracks, open_ = [], []          # open_: track index of each dislocation alive at the previous step
    prev = []
    for s in steps:
        if upto_strain is not None and s["strain"] > upto_strain + 1e-12:
            break
        cur = _dislocations(s)
        pairs = dict(track_dislocations(prev, cur, max_jump, same_burgers=True)) if prev and cur else {}
        new_open = [None] * len(cur)
        for ip, ic in pairs.items():
            new_open[ic] = open_[ip]
        for ic, d in enumerate(cur):
            if new_open[ic] is None:
                tracks.append([])
                new_open[ic] = len(tracks) - 1
            tracks[new_open[ic]].append(GlidePoint(step=s["step"], strain=s["strain"],
                                                   x=float(d.position_2[0]), y=float(d.position_2[1]),
                                                   angle_deg=math.degrees(d.angle)))
        prev, open_ = cur, new_open
    out = (GlideTrack(tuple(t)) for t in tracks if len(t) >= 2)
    return tuple(t for t in out if t.length >= min_length)


def line_angle(dx: float, dy: float) -> float:
    """Angle of the line through (dx, dy) with the x axis, folded into [0, 90] degrees.

    >>> round(line_angle(-1.0, -3 ** 0.5), 6), round(line_angle(1.0, -3 ** 0.5), 6)
    (60.0, 60.0)
    """
    a = math.degrees(math.atan2(dy, dx)) % 180.0
    return min(a, 180.0 - a)


def glide_summary(tracks) -> GlideSummary | None:
    """The :class:`GlideSummary` of ``tracks``; None without tracks."""
    if not tracks:
        return None
    move = [line_angle(t.points[-1].x - t.points[0].x, t.points[-1].y - t.points[0].y) for t in tracks]
    burg = [line_angle(math.cos(math.radians(p.angle_deg)), math.sin(math.radians(p.angle_deg)))
            for t in tracks for p in t.points]
    return GlideSummary(n_tracks=len(tracks), move_mean=float(np.mean(move)),
                        move_std=float(np.std(move)), burgers_mean=float(np.mean(burg)),
                        burgers_std=float(np.std(burg)), max_length=float(max(t.length for t in tracks)))


def tracks_before_vanishing(result) -> tuple[GlideTrack, ...]:
    """The glide tracks of an analysis result up to the top of its vanishing bracket (all steps if
    the dislocations never vanish)."""
    va = result.eps_vanish
    return glide_tracks(result.steps, upto_strain=va.bracket[1] if va else None)
