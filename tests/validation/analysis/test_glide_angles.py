"""Per-track glide angles (validation.analysis.glide_angles) of manufactured tracks."""
from __future__ import annotations

import math

import pytest

from validation.analysis.glide import GlidePoint, GlideTrack
from validation.analysis.glide_angles import compressed_bond_angle, track_angles


def _track(angle_path, angle_b, strains):
    pts = []
    for k, e in enumerate(strains):
        r = 2.0 * k
        pts.append(GlidePoint(k, e, 20 + r * math.cos(math.radians(angle_path)),
                              15 + r * math.sin(math.radians(angle_path)), angle_b))
    return GlideTrack(tuple(pts))


def test_two_tracks_give_two_values():
    tracks = (_track(60.67, 59.0, [0.059, 0.062, 0.065]), _track(180 + 59.17, -121.0, [0.059, 0.065]))
    a, b = track_angles(tracks)
    assert a.path_angle == pytest.approx(60.67) and b.path_angle == pytest.approx(59.17)
    assert a.burgers_mean == pytest.approx(59.0) and b.burgers_mean == pytest.approx(59.0)
    assert a.length == pytest.approx(4.0)  # three points 2 R apart
    assert a.lattice_angle == pytest.approx(compressed_bond_angle(0.062))


def test_compressed_bond_angle():
    assert compressed_bond_angle(0.0) == pytest.approx(60.0)
    # compressed vertically the inclined bonds tilt towards the horizontal
    assert compressed_bond_angle(0.06) == pytest.approx(math.degrees(math.atan(math.sqrt(3) * 0.94)))
    assert compressed_bond_angle(0.06) < 60.0
