"""The contacts of a state and whether any opens or closes near a located point.

A Hertz contact is not smooth where it opens: V'' ~ delta^(alpha - 2) (delta the overlap) falls to
zero there and V''' diverges for alpha < 3, so the Hessian is not Lipschitz and a branch point
whose neighbourhood holds a contact switch is a non-smooth point (its normal form, and the
square-root law of a fold, need the energy smooth there). The gaps: r_ij - 2R for every pair within
2R + ``MARGIN``, and h - R for each particle and wall (floor y, piston H - y, left x, right W - x);
negative is an overlap (a contact).
"""
from __future__ import annotations

import math

import numpy as np

from sim.continuation import corrector
from sim.neighbours import cell_list_pairs

from .records import ContactSwitch

#: pairs farther apart than 2R + MARGIN are left out
MARGIN = 0.2
WALLS = ("left", "right", "floor", "piston")
#: the neighbourhood (weighted arclength, sim.continuation) searched on each side of a point:
#: the widest sample of the fold-scaling fit
WINDOW = 1e-3


def gaps(packing, x, eps):
    """{contact: gap} of the state x (2N,) at strain eps (module docstring): keys (i, j) for pairs,
    (i, wall) for walls."""
    pos = np.reshape(x, (-1, 2))
    R, W, H = packing.law.R, packing.W, packing.height(eps)
    i, j = cell_list_pairs(np.ascontiguousarray(pos), W, H, 2 * R + MARGIN)
    out = {(int(a), int(b)): float(g) for a, b, g in
           zip(i, j, np.hypot(*(pos[i] - pos[j]).T) - 2 * R)}
    walls = (pos[:, 0] - R, W - pos[:, 0] - R, pos[:, 1] - R, H - pos[:, 1] - R)
    for name, g in zip(WALLS, walls):
        near = np.flatnonzero(g < MARGIN)
        out.update({(int(a), name): float(g[a]) for a in near})
    return out


def switched(before: dict, after: dict):
    """(opening, closing): the contacts in one state and not in the other (sorted)."""
    keys = set(before) | set(after)
    inf = math.inf
    opening = sorted((k for k in keys if before.get(k, inf) < 0.0 <= after.get(k, inf)), key=str)
    closing = sorted((k for k in keys if after.get(k, inf) < 0.0 <= before.get(k, inf)), key=str)
    return opening, closing


def _side(system, z, p, t_x, t_p, s, tol):
    """The branch point at weighted arclength s from (z, p) along the unit tangent (t_x, t_p), or
    None (the corrector failed)."""
    zz, pp, _, ok = corrector(system, z + s * t_x, p + s * t_p, t_x, t_p, tol=tol, max_iter=20)
    return (zz, pp) if ok else None


def contact_switch(packing, cont, x_z, p, tangent, tol, window=WINDOW, fallback=()) -> ContactSwitch:
    """Contacts opening or closing within ``window`` on either side of the located point (x_z, p)
    of the continued branch ``cont`` (validation.branches.diagram.Continued, or anything with
    ``system`` and ``state``-like ``sym.to_x``), stepping along ``tangent`` (t_x, t_p) both ways;
    where a corrector fails the ``fallback`` states ((x, p) in the branch's coordinates, e.g. the
    bracketing continuation points) are compared instead."""
    to_x = cont.sym.to_x
    here = gaps(packing, to_x(x_z, p), p)
    t_x, t_p = tangent
    sides = [_side(cont.system, x_z, p, t_x, t_p, sgn * window, tol) for sgn in (1.0, -1.0)]
    states = [s for s in sides if s is not None]
    if len(states) < 2:  # a corner or a failed corrector: the bracketing points too
        states += list(fallback)
    opening, closing = set(), set()
    for z, q in states:
        o, c = switched(here, gaps(packing, to_x(z, q), q))
        opening.update(o), closing.update(c)
    near = min(here.items(), key=lambda kv: abs(kv[1]), default=None)
    return ContactSwitch(bool(opening or closing), window, tuple(sorted(opening, key=str)),
                         tuple(sorted(closing, key=str)), None if near is None else near[0],
                         None if near is None else near[1])
