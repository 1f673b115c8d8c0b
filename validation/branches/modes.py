"""Where the null vector of a located point lives: its participation ratio and its distance from the
vacancy, and the vector as a map for the figures.

v (2N,) unit; per particle a the weight w_a = |v_a|^2 (sum 1). Participation ratio
PR = 1 / (N sum w_a^2): 1 / N for a mode on one particle, 1 for all particles alike. The weight
centroid c = sum w_a r_a and the weighted mean distance sum w_a |r_a - r_0| from the centre r_0 (the
vacancies' mean site, or the box centre without vacancy), beside that mean for a uniform mode
(mean_a |r_a - r_0|): a soft mode localised at the vacancy has a mean distance well below the
box's. A centroid at r_0 says only that the weights are symmetric (a mirror-odd mode of a
symmetric state has its centroid on the mirror line); the mean distance says how far it spreads.
"""
from __future__ import annotations

import numpy as np

from sim.lattice import site_position

from .records import Localisation, NullMode

#: the digits kept in a mode's map (figure data)
MAP_DECIMALS = 6


def centre(scene, eps):
    """The vacancies' mean site (its y scaled with the box, H / H0 = 1 - eps) or the box centre
    (W / 2, H / 2) of a scene without vacancy."""
    if scene.vacancies:
        xy = np.array([site_position(k, j, scene.m, scene.R, scene.first_row_long)
                       for k, j in scene.vacancies]).mean(axis=0)
        return float(xy[0]), float(xy[1] * (1.0 - eps))
    return 0.5 * scene.W, 0.5 * scene.H0 * (1.0 - eps)


def localisation(scene, x, v, eps) -> Localisation:
    """The :class:`Localisation` of the null vector v (2N,) at the state x (2N,), strain eps."""
    pos = np.reshape(x, (-1, 2))
    vv = np.reshape(np.asarray(v, float) / np.linalg.norm(v), (-1, 2))
    w = np.sum(vv * vv, axis=1)
    c0 = np.array(centre(scene, eps))
    dist = np.hypot(*(pos - c0).T)
    cen = w @ pos
    return Localisation(float(1.0 / (len(w) * float(w @ w))), float(np.hypot(*(cen - c0))),
                        float(w @ dist), float(dist.mean()), (float(c0[0]), float(c0[1])))


def null_mode(point, x, v) -> NullMode:
    """The map of the null vector v at the state x for the located point number ``point``."""
    def grid(a):
        return tuple(tuple(float(c) for c in row) for row in np.round(np.reshape(a, (-1, 2)),
                                                                      MAP_DECIMALS))
    vv = np.asarray(v, float) / np.linalg.norm(v)
    return NullMode(int(point), grid(x), grid(vv))
