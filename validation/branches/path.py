"""The quasi-static path of a scene as a chain of continued branches, and where its minima lie.

The protocol's path (sim.protocol, verified minima) is a chain of stable segments, each ending in
a fold (the branch of minima ends and the protocol jumps, however little) or in a branch point
(the symmetric state turned into a saddle and the minimum check left it). From a verified minimum
of the protocol the branch is continued (sim.continuation on sim.equilibria, all 2N coordinates)
until it folds, where the fold is located exactly, or meets a branch point; then the continuation
starts again from the protocol's first minimum beyond that strain (:func:`stable_path`).
``fold_stable`` is the last fold at or before the push after which the packing has fewer rows than
at the start (the vanishing of the vacancy, validation.critical's eps_vanish).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.continuation import continue_branch, newton_fixed
from sim.continuation.base import morse_index
from sim.continuation.bifurcation import branch_points
from sim.continuation.symmetry import Group, Symmetric
from sim.protocol import run

from ..analysis.scene import rows_stop_rule
from ..analysis.order import count_rows
from .classify import special
from .diagram import Continued


@dataclass(frozen=True, eq=False)
class Path:
    """The stable path: its ``segments`` (Continued, full space), the located ``folds`` met (sim
    Specials with their segment index), ``fold_stable`` as (segment index, Special) or None, and
    the sweep's recorded ``steps`` with their ``frames`` (step -> positions (N, 2)) and the index
    of the first step after the vanishing (None)."""

    segments: tuple
    folds: tuple
    fold_stable: tuple | None
    steps: tuple
    frames: dict
    vanish: int | None


def sweep_for_branches(scene, after=3):
    """The scene's quasi-static sweep with positions recorded, stopped ``after`` steps after the
    rows first fell below their starting count."""
    sc = scene.replace(observables=tuple(sorted(set(scene.observables) | {"positions"})),
                       stop="strain_max")
    return sc, run(sc, should_stop=rows_stop_rule(sc, after))


def sweep_steps(scene, state):
    """The recorded steps with positions, their positions, and the index of the first step whose
    packing has fewer rows than at the start (the vacancy has vanished), or None."""
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    steps = [s for s in state.steps if s.step in frames]
    rows0 = count_rows(frames[steps[0].step], scene.R)
    vanish = next((k for k in range(len(steps)) if count_rows(frames[steps[k].step], scene.R)
                   < rows0), None)
    return steps, frames, vanish


def full_space(packing, x0) -> Symmetric:
    """The full problem (no symmetry) as a Symmetric of the trivial group (to_x is the
    identity)."""
    sys0 = packing.system(x0)
    return Symmetric(sys0, Group([], len(x0)), lambda x, p: packing.floor(packing.hessian(x, p)))


def _segment(packing, x0, p0, tol, **options) -> Continued:
    sym = full_space(packing, x0)
    system = sym.full
    br = continue_branch(system, x0, p0, tol=tol, **options)
    return Continued(sym, system, br, tuple(branch_points(sym, system, br, tol=tol)), None,
                     None, None)


def stable_path(scene, packing, state, *, ds, tol, strain_max=None) -> Path:
    """The quasi-static path of the sweep ``state`` as a chain of continued branches (module
    docstring). fold_stable is the fold between the last minimum before the vanishing and the
    push after it, from the chain or, where the chain missed it, by continuation from that last
    minimum (a segment of its own)."""
    steps, frames, vanish = sweep_steps(scene, state)
    p_end = steps[-1].strain if strain_max is None else min(steps[-1].strain, strain_max)
    segments, found = [], []  # found: (segment, Special)
    k = 0
    while k < len(steps) - 1 and steps[k].strain < p_end:
        seg = _segment(packing, frames[steps[k].step].ravel(), steps[k].strain, tol, ds=ds,
                       p_max=p_end, max_folds=1, steps_after_fold=3, stop_at_branch_point=True)
        segments.append(seg)
        located = [f for f in seg.branch.folds if f is not None]
        if located:
            end = located[0].p
            found.append((len(segments) - 1, located[0]))
        elif seg.branch.stop_reason.startswith("p left"):
            break  # the branch reaches the end of the sweep
        else:  # a branch point, or the corrector gave up (a contact change): start again
            end = max(p.p for p in seg.branch.points)
        k = next((j for j in range(k + 1, len(steps)) if steps[j].strain > end), None)
        if k is None:
            break
    fold_stable = None
    if vanish is not None and vanish > 0:
        lo, hi = steps[vanish - 1].strain, steps[vanish].strain
        hit = [f for f in found if lo < f[1].p <= hi]
        if not hit:  # the chain missed the vanishing fold: continue from the last minimum before
            seg = _segment(packing, frames[steps[vanish - 1].step].ravel(), lo, tol, ds=ds / 8,
                           p_max=hi + scene.strain_step, max_folds=1)
            segments.append(seg)
            hit = [(len(segments) - 1, f) for f in seg.branch.folds[:1] if f is not None]
            found = sorted(found + hit, key=lambda f: f[1].p)
        if hit:
            fold_stable = hit[-1]
    return Path(tuple(segments), tuple(found), fold_stable, tuple(steps), frames, vanish)


def path_folds(packing, path: Path) -> tuple:
    """The path's located folds as SpecialPoints, in strain order."""
    return tuple(special(packing, f, f.x) for _, f in path.folds)


def stable_part(cont: Continued):
    """The sub-branch of ``cont`` made of its consecutive minima (Morse index 0 at both ends of
    a segment) as a list of (a, b) point pairs."""
    pts = cont.branch.points
    return [(a, b) for a, b in zip(pts[:-1], pts[1:]) if morse_index(a) == 0 == morse_index(b)]


def states_on(cont: Continued, p, tol) -> list:
    """The states (2N,) of the stable parts of ``cont`` at strain p, one for each stable segment
    spanning p (Newton at fixed p from its nearer end; a loop can give several)."""
    out = []
    for a, b in stable_part(cont):
        if min(a.p, b.p) <= p <= max(a.p, b.p):
            start = a if abs(a.p - p) <= abs(b.p - p) else b
            guess = start.x + start.t_x * (p - start.p) / start.t_p
            try:
                z = newton_fixed(cont.system, guess, p, tol=tol)[0]
            except RuntimeError:
                continue
            out.append(cont.sym.to_x(z, p))
    return out


def closure(packing, path: Path, tines, lo, hi, tol):
    """(largest distance, missed): the largest distance (max over particles, R) between a
    protocol minimum at a strain in (lo, hi) (corrected by Newton at its strain) and the nearest
    stable state of the ``tines`` there, over the minima that have one; and the number of minima
    that have none. (None, 0) when no minimum lies there."""
    worst, missed = None, 0
    for s in path.steps:
        if not lo < s.strain < hi:
            continue
        x0 = path.frames[s.step].ravel()
        x = newton_fixed(packing.system(x0), x0, s.strain, tol=tol)[0]
        near = [y for t in tines for y in states_on(t, s.strain, tol)]
        if not near:
            missed += 1
            continue
        d = min(float(np.max(np.hypot(*np.reshape(x - y, (-1, 2)).T))) for y in near)
        worst = d if worst is None else max(worst, d)
    return worst, missed
