"""Every equilibrium branch of a scene and its special points: the stable path of the protocol
(validation.branches.path), the bifurcation diagram of its symmetries (validation.branches.diagram)
and their located, classified points (validation.branches.classify), as one
:class:`~validation.branches.records.Branches` record.

The named points keep their meaning: ``fold_stable`` the path's fold at the vanishing,
``pitchfork`` the first symmetry-breaking pitchfork of the fully symmetric branch (where it stops
being a minimum), ``fold_symmetric`` the fold where that branch really ends (small hysteresis
loops of contact switchings passed). ``branch_points`` lists every located point of every
continued branch; each tine's record says which pitchfork it leaves (``from``).
"""
from __future__ import annotations

import math
import time

from sim.continuation.base import morse_index
from sim.continuation.bifurcation import FOLD
from sim.equilibria import Packing
from sim.protocol import blas_threads
from sim.symmetry import scene_group

from .classify import (branch_record, diagram_records, located_point, order_parameter,
                       special)
from .diagram import Diagram, diagram
from .modes import null_mode
from .path import closure, path_folds, stable_part, stable_path, sweep_for_branches
from .records import Branches, distinct_points
from .scaling import fold_scaling

#: the strain range continuation may explore (fractions)
STRAIN_LIMITS = (0.0, 0.9)
#: default arclength step (weighted norm, ~ sqrt(2) x the strain increment where the packing
#: deforms affinely) and the residual tolerance (largest force, E R)
DEFAULT_STEP = 0.004
RESIDUAL_TOL = 1e-11


def check_strain_range(lo, hi):
    """0 < lo < hi < 0.9 (ValueError naming the parameter)."""
    a, b = STRAIN_LIMITS
    for name, v in (("strain_start", lo), ("strain_max", hi)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and a < v < b):
            raise ValueError(f"{name} must be a strain in ({a}, {b}), got {v!r}")
    if not lo < hi:
        raise ValueError(f"strain_max must exceed strain_start = {lo}, got {hi!r}")


def check_step(ds):
    if not (isinstance(ds, (int, float)) and math.isfinite(ds) and ds > 0):
        raise ValueError(f"ds (continuation step) must be finite and > 0, got {ds!r}")


def branch_end(branch, index=lambda pt: pt.n_negative):
    """Index into branch.folds of the fold where the branch of minima really ends: the first fold
    after which the branch does not turn forward again at a later fold to become stable again
    (``index`` 0 there: by default the count of the branch's own restricted problem, stable among
    the states of its symmetry, as a minimizer riding the symmetric branch sees it); a fold pair
    that does is a small hysteresis loop, passed by a quasi-static path with a tiny jump. None if
    the branch has no such fold."""
    pts = branch.points
    flips = [k for k in range(1, len(pts)) if (pts[k].t_p < 0.0) != (pts[k - 1].t_p < 0.0)]
    flips = flips[:len(branch.folds)]
    j = 0
    while j < len(flips):
        back = (j + 1 < len(flips) and pts[flips[j + 1]].t_p > 0.0
                and index(pts[flips[j + 1]]) == 0)
        if not back:
            return j if branch.folds[j] is not None else None
        j += 2
    return None


def _known(bif, dia) -> bool:
    """Whether the diagram located the path's branch point ``bif`` already (a pitchfork within
    1e-6 in strain: a symmetric state's pitchfork, met by the path in all coordinates; the
    diagram's index change may count two blocks crossing within one step)."""
    if bif.kind == FOLD or dia is None:
        return False
    return any(b.kind != FOLD and abs(b.p - bif.p) < 1e-6
               for c in dia.branches for b in c.located)


def _path_points(scene, packing, path, dia, tol):
    """The located points of the path's segments (its folds; an index change without one unless
    the diagram has it) as LocatedPoints, and their modes."""
    points, modes = [], []
    for s, seg in enumerate(path.segments):
        for bif in seg.located:
            if _known(bif, dia):
                continue
            rec, (x, v) = located_point(scene, packing, seg, bif, s, tol)
            modes.append(null_mode(len(points), x, v))
            points.append(rec)
    return points, modes


def _named(packing, dia: Diagram | None):
    """(pitchfork, fold_symmetric) of the symmetric branch as SpecialPoints (None)."""
    if dia is None:
        return None, None
    sym = dia.symmetric
    pf = dia.primary()
    pitchfork = None if pf is None else special(packing, pf.special, pf.x)
    end = branch_end(sym.branch)
    fold = None
    if end is not None:
        f = sym.branch.folds[end]
        fold = special(packing, f, sym.sym.to_x(f.x, f.p))
    return pitchfork, fold


def distinct_modes(points, modes) -> tuple:
    """The modes of the distinct located points only (a point met on both tines of a pitchfork,
    or on the stable path and a tine, has the same null vector up to a symmetry): the first of
    each (records.distinct_points)."""
    by_point = {m.point: m for m in modes}
    return tuple(by_point[k] for k in distinct_points(points) if k in by_point)


def _closure(packing, path, dia, tol):
    """validation.branches.path.closure over every tine of the diagram, from its first pitchfork
    to the path's first fold after it (where the branch the protocol rides from the pitchfork
    ends) or, when sooner, to the largest strain of the tines' stable parts (the stable tine
    ends in a fold there and the protocol jumps to a branch of its own, continued from its next
    minimum: two-point's tines end at 0.1079 %, below the next 0.1 % push). Returns (largest
    distance, missed, (lo, hi)); (None, 0, None) without a window."""
    pf = None if dia is None else dia.primary()
    folds = [] if pf is None else sorted(f.p for _, f in path.folds if f.p > pf.p)
    if not folds:
        return None, 0, None
    tines = [c for c in dia.branches if c.parent is not None]
    ends = [max(a.p, b.p) for t in tines for a, b in stable_part(t)]
    hi = min([folds[0]] + ([max(ends)] if ends else []))
    return closure(packing, path, tines, pf.p, hi, tol) + ((pf.p, hi),)


def scene_branches(scene, *, ds=DEFAULT_STEP, strain_max=0.6, symmetric=None, eigenvalues=True,
                   depth=2, max_index=1) -> Branches:
    """The special points and branches of ``scene`` (module docstring). ``symmetric``: also the
    diagram of the scene's symmetries (default: when it has any; True for a scene without
    symmetry is refused). ``ds``: the continuation step (> 0); ``depth``, ``max_index``: how far
    tines are followed (validation.branches.diagram.diagram)."""
    check_step(ds)
    check_strain_range(scene.strain_step, strain_max)
    group = scene_group(scene)
    if symmetric is None:
        symmetric = bool(group.generators)
    elif symmetric and not group.generators:
        raise ValueError(f"symmetric: scene {scene.name!r} has no symmetry (x-mirror, y-mirror or "
                         f"half-turn; vacancies {list(scene.vacancies)}): no symmetric branch")
    t0 = time.perf_counter()
    with blas_threads(1):
        packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
        sc, state = sweep_for_branches(scene)
        path = stable_path(sc, packing, state, ds=ds, tol=RESIDUAL_TOL, strain_max=strain_max)
        dia = (diagram(scene, packing, group, eps0=scene.strain_step, strain_max=strain_max,
                       ds=ds, tol=RESIDUAL_TOL, switch_max=path.steps[-1].strain, depth=depth,
                       max_index=max_index)
               if symmetric else None)
        primary = None if dia is None else dia.primary()
        order = order_parameter(group, None if primary is None else primary.null_vector)
        records = [branch_record(packing, seg, symmetric=False, order=order,
                                 eigenvalues=eigenvalues) for seg in path.segments]
        points, modes = _path_points(scene, packing, path, dia, RESIDUAL_TOL)
        if dia is not None:
            recs, pts, mds = diagram_records(scene, packing, dia, offset=len(records),
                                             point_offset=len(points), order=order,
                                             eigenvalues=eigenvalues, tol=RESIDUAL_TOL)
            records += recs
            points += pts
            modes += mds
        fold_stable = scaling = None
        if path.fold_stable is not None:
            s, f = path.fold_stable
            fold_stable = special(packing, f, f.x)
            if eigenvalues:
                scaling = fold_scaling(packing, path.segments[s].system, f, tol=RESIDUAL_TOL)
        pitchfork, fold_sym = _named(packing, dia)
        steps, vanish = path.steps, path.vanish
        pushes = (steps[vanish - 1].strain, steps[vanish].strain) if vanish else None
        closed, missed, window = _closure(packing, path, dia, RESIDUAL_TOL)
    return Branches(scene.name, scene.m, scene.seed, fold_stable, pitchfork, fold_sym,
                    path_folds(packing, path), tuple(records), scaling, pushes,
                    time.perf_counter() - t0, tuple(g.name for g in group.elements),
                    tuple(points), distinct_modes(points, modes), closed, missed, window)
