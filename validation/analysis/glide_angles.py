"""The glide angle per dislocation: the two values, not their standard deviation.

validation.analysis.glide summarizes the traced dislocations of a scene by the mean and standard deviation
of their line angles over the tracks; for the one-point vacancy there are two tracks (the pair),
and a standard deviation of two values says less than the two values. Here each track gives its
path angle (first to last point, folded into [0, 90] deg), the mean, smallest and largest line
angle of its Burgers vector along the track, and the bond direction of the affinely compressed
lattice at the track's mean strain, atan(sqrt(3) (1 - eps)) (60 deg at eps = 0), which a Burgers
vector of the compressed lattice follows. Angles in degrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from sim.scene import named_scene
from sim.version import code_version

from .glide import line_angle, tracks_before_vanishing
from .scene import analyse_scene
from ..record import Record, write_json


@dataclass(frozen=True)
class TrackAngle(Record):
    """One traced dislocation: its strain range, path length (R), path angle, Burgers-vector line
    angles (mean, min, max) and the compressed lattice's bond angle at its mean strain."""

    strain_first: float
    strain_last: float
    length: float
    path_angle: float
    burgers_mean: float
    burgers_min: float
    burgers_max: float
    lattice_angle: float


def compressed_bond_angle(eps: float) -> float:
    """atan(sqrt(3) (1 - eps)) in degrees: the inclined bond of the lattice compressed by eps.

    >>> round(compressed_bond_angle(0.0), 9)
    60.0
    """
    return math.degrees(math.atan(math.sqrt(3.0) * (1.0 - eps)))


def track_angles(tracks) -> tuple:
    """A :class:`TrackAngle` per track (validation.analysis.glide.GlideTrack)."""
    out = []
    for t in tracks:
        a, b = t.points[0], t.points[-1]
        burg = [line_angle(math.cos(math.radians(p.angle_deg)), math.sin(math.radians(p.angle_deg)))
                for p in t.points]
        eps = sum(p.strain for p in t.points) / len(t.points)
        out.append(TrackAngle(a.strain, b.strain, t.length, line_angle(b.x - a.x, b.y - a.y),
                              sum(burg) / len(burg), min(burg), max(burg), compressed_bond_angle(eps)))
    return tuple(out)


STUDY_SIZES = (20, 40)
RESULT_FILE = "glide-angles.json"


@dataclass(frozen=True)
class GlideAngles(Record):
    """``glide-angles.json``: the track angles per size m, with the code version."""

    KEYED = {"tracks": int}

    code_version: str
    tracks: dict

    @classmethod
    def _read(cls, name, v):
        if name == "tracks":
            return {int(m): tuple(TrackAngle.from_json(t) for t in ts) for m, ts in v.items()}
        return super()._read(name, v)


def write_glide_angles(folder, sizes=STUDY_SIZES) -> GlideAngles:
    """``folder/glide-angles.json``: the track angles of the one-point vacancy up to its vanishing
    (validation.analysis.glide.tracks_before_vanishing of ``analyse_scene``) at each size (n = m - 1, seed
    0, the sweep stopped 3 pushes after the rows drop)."""
    tracks = {}
    for m in sizes:
        res = analyse_scene(named_scene("one-point", m=m, stop_after=3), cache_dir=None)
        tracks[m] = track_angles(tracks_before_vanishing(res))
    out = GlideAngles(code_version(), tracks)
    write_json(Path(folder) / RESULT_FILE, out)
    return out
