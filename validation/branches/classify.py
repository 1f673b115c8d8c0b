"""The continued branches and their located points as records: each branch point with its kind, the
symmetries it breaks, its criticality and normal form, the Morse index on either side, the
contacts that switch near it and its null vector's localisation and map.
"""
from __future__ import annotations

import math

import numpy as np

from sim.continuation import make_point
from sim.continuation.base import morse_index
from sim.continuation.bifurcation import FOLD, PITCHFORK
from sim.continuation.switching import predicted_ratio
from sim.continuation.symmetry import broken

from .contacts import contact_switch
from .diagram import agrees, measured_ratios
from .modes import localisation, null_mode
from .records import BranchPoint, BranchRecord, LocatedPoint, NormalForm, SpecialPoint

SYMMETRIC_BLOCK = "symmetric"


def block_label(group, chi) -> str:
    """"symmetric" for the trivial character, else "odd under A and B" (the elements it
    breaks)."""
    names = broken(group, chi)
    return SYMMETRIC_BLOCK if not names else "odd under " + " and ".join(names)


def special(packing, sp, x) -> SpecialPoint:
    """A sim Special located at the full state x as a :class:`SpecialPoint`."""
    energy, piston = packing.energy_piston(x, sp.p)
    return SpecialPoint(sp.kind, float(sp.p), float(sp.error), float(energy), float(sp.residual),
                        float(piston), bool(sp.converged))


def order_parameter(group, v):
    """(x, eps) -> v . (x - x_c(eps)), the amplitude along the unit vector v (the primary
    pitchfork's null vector) of a state's departure from the group's centre; None without v."""
    if v is None:
        return None
    return lambda x, p: float(v @ (np.asarray(x) - group.centre(p)))


def branch_record(packing, cont, *, symmetric, order=None, eigenvalues=True, from_point=None):
    """The :class:`BranchRecord` of the continued branch ``cont`` (diagram.Continued): energy
    and piston force at each point, its Morse index (the blocks' sum), lowest eigenvalue (the
    blocks' lowest; for a branch without blocks by inverse iteration when ``eigenvalues``),
    order parameter and blocks."""
    group, out, v = cont.sym.group, [], None
    for pt in cont.branch.points:
        x = cont.state(pt)
        energy, piston = packing.energy_piston(x, pt.p)
        blocks = {block_label(group, chi): (int(n), float(lam)) for chi, (n, lam) in
                  pt.spectra.items()}
        if blocks:
            lam = min(low for _, low in blocks.values())
        elif eigenvalues:
            lam, v = packing.lowest_eigenvalue(x, pt.p, v0=v)
            lam = float(lam)
        else:
            lam = None
        out.append(BranchPoint(float(pt.p), float(energy), float(piston), lam, morse_index(pt),
                               None if order is None else order(x, pt.p),
                               blocks if len(blocks) > 1 else None))
    folds = tuple(special(packing, f, cont.sym.to_x(f.x, f.p)) for f in cont.branch.folds
                  if f is not None)
    return BranchRecord(tuple(out), symmetric, folds, cont.branch.stop_reason,
                        tuple(g.name for g in group.elements), from_point, cont.sign)


def corners(branch) -> set:
    """The point pairs (i, j) the continuation stepped across as corners."""
    return {(i, j) for name, i, j in branch.crossings if name == "corner"}


def _tangent(cont, bif):
    """The unit tangent along which a located point's neighbourhood is searched: a fold's null
    vector (p fixed to first order), else the branch's tangent there."""
    system, sp = cont.system, bif.special
    if bif.kind == FOLD:
        v = sp.null_vector / (math.sqrt(system.weight) * np.linalg.norm(sp.null_vector))
        return v, 0.0
    try:
        pt = make_point(system, sp.x, sp.p, (sp.residual,), (None, 1.0), None)
        return pt.t_x, pt.t_p
    except (RuntimeError, np.linalg.LinAlgError):
        a = cont.branch.points[bif.bracket[0]]
        return a.t_x, a.t_p


def located_point(scene, packing, cont, bif, branch, tol, ratios=(), tines=0):
    """The :class:`LocatedPoint` of the Bifurcation ``bif`` of the continued branch ``cont``
    (number ``branch`` in the record), and its null vector map's data (x, v)."""
    sp = bif.special
    energy, piston = packing.energy_piston(bif.x, sp.p)
    i, j = bif.bracket
    pts = cont.branch.points
    fallback = [(pts[i].x, pts[i].p), (pts[j].x, pts[j].p)]
    switch = contact_switch(packing, cont, sp.x, sp.p, _tangent(cont, bif), tol,
                            fallback=fallback)
    normal = None
    if bif.kind == PITCHFORK:
        pred = predicted_ratio(bif)
        normal = NormalForm(float(bif.slope), float(bif.cubic),
                            pred if math.isfinite(pred) else None,
                            tuple(float(r) for r in ratios), agrees(bif, ratios))
    rec = LocatedPoint(float(sp.p), bif.kind, tuple(bif.broken), bif.criticality,
                       tuple(int(k) for k in bif.morse_index), switch,
                       localisation(scene, bif.x, bif.null_vector, sp.p), float(sp.error),
                       float(sp.residual), bool(sp.converged), float(energy), float(piston),
                       int(branch), normal, (i, j) in corners(cont.branch), int(tines),
                       (int(i), int(j)))
    return rec, (bif.x, bif.null_vector)


def diagram_records(scene, packing, dia, *, offset, point_offset, order, eigenvalues, tol):
    """(branch records, located points, null modes) of the diagram ``dia``: branch numbers from
    ``offset`` and point numbers from ``point_offset`` (the stable path's come first), each
    tine's ``from`` the number of its pitchfork."""
    records, points, modes, index = [], [], [], {}
    for b, cont in enumerate(dia.branches):
        for k, bif in enumerate(cont.located):
            ratios = measured_ratios(dia, b, k)
            rec, (x, v) = located_point(scene, packing, cont, bif, offset + b, tol, ratios,
                                        len(ratios))
            index[(b, k)] = point_offset + len(points)
            modes.append(null_mode(point_offset + len(points), x, v))
            points.append(rec)
    for b, cont in enumerate(dia.branches):
        records.append(branch_record(packing, cont, symmetric=b == 0, order=order,
                                     eigenvalues=eigenvalues,
                                     from_point=None if cont.parent is None else
                                     index[cont.parent]))
    return records, points, modes
