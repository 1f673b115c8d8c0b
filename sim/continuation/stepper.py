"""Marching along a branch of F(x, p) = 0 (pseudo-arclength continuation, the corrector of
:mod:`.base`) and reading states off a continued branch.

Step control: ds grows by 1.6 after an easy corrector (<= 2 iterations), shrinks by 0.6 after a
hard one (>= 5), and a step is redone at ds / 2 when the corrector fails or the tangent turns by
more than arccos(``cos_min``), or when the Morse index changed without a fold (the corrector
jumped to another branch near a branch point), unless ds is already at ds_min (a true branch
point). Folds are where t_p changes sign between two points; they are located by
:func:`.singular.fold_between`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .base import Branch, check_step, corrector, make_point, morse_index, newton_fixed
from .singular import fold_between


def continue_branch(system, x0, p0, *, ds, direction=1, monitors=None, spectra=None,
                    tol=1e-10, **options) -> Branch:
    """Follow the branch through the equilibrium (x0, p0) (first corrected at fixed p0) in the
    direction of p's sign ``direction`` (:func:`march` with its ``options``)."""
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    x, res, it = newton_fixed(system, x0, p0, tol=tol)
    first = make_point(system, x, p0, (res,) * (it + 1), (None, float(direction)), monitors,
                       spectra)
    return march(system, first, ds=ds, direction=direction, monitors=monitors, spectra=spectra,
                 tol=tol, **options)


def _accept(system, cur, new, ds, ds_min, cos_min):
    """Whether the corrected point ``new`` is the next point of the branch after ``cur``: the
    tangent turned by less than arccos(cos_min) and the index changed only at a fold (elsewhere
    the corrector has jumped to another branch near a branch point), unless ds is already
    minimal."""
    if ds <= ds_min:
        return True
    cos = system.weight * float(new.t_x @ cur.t_x) + new.t_p * cur.t_p
    turned = (new.t_p < 0.0) != (cur.t_p < 0.0)
    jumped = (new.n_negative is not None and cur.n_negative is not None
              and new.n_negative != cur.n_negative and not turned)
    return cos >= cos_min and not jumped


def _corner_step(system, pts, ds0, o, monitors, spectra):
    """A step past a corner of the branch (a contact opening or closing where the Hessian is not
    Lipschitz can turn the tangent by more than 90 degrees within ds_min: then no hyperplane
    normal to the tangent a small step ahead meets the branch). The branch is then parametrized
    by its state alone, along ``o.corner_direction`` (the caller's, e.g. a tine's amplitude),
    the secant of the last two points or the last tangent's x part: the hyperplane normal to
    (u, 0) at distances 2 ds_min, 8 ds_min, ... up to the nominal step ds0 (p free), u oriented
    along the secant. Returns the new Point or None."""
    w, cur = system.weight, pts[-1]
    secant = cur.x - pts[-2].x if len(pts) > 1 else cur.t_x
    for d in (o.corner_direction, secant, cur.t_x):
        if d is None:
            continue
        nrm = math.sqrt(w) * float(np.linalg.norm(d))
        if nrm == 0.0:
            continue
        u = d / nrm * (1.0 if float(d @ secant) >= 0.0 else -1.0)
        h = 2.0 * o.ds_min
        while h <= ds0:
            x, p, hist, ok = corrector(system, cur.x + h * u, cur.p, u, 0.0, tol=o.tol,
                                       max_iter=o.max_iter)
            if ok:
                return make_point(system, x, p, hist, (u, 0.0), monitors, spectra)
            h *= 4.0
    return None


def _crossings(cur, new, k):
    """The branch points between points k - 1 (cur) and k (new): ("index", k - 1, k) where J's
    index changed without a fold, (name, k - 1, k) for each monitor that changed sign and
    (("spectrum", block), k - 1, k) for each block whose negative count changed."""
    out = []
    if (new.n_negative != cur.n_negative and (new.t_p < 0.0) == (cur.t_p < 0.0)
            and new.n_negative is not None and cur.n_negative is not None):
        out.append(("index", k - 1, k))
    for name in new.monitors:
        if (cur.monitors[name] < 0.0) != (new.monitors[name] < 0.0):
            out.append((name, k - 1, k))
    for name, (n_neg, _) in new.spectra.items():
        if cur.spectra.get(name, (n_neg,))[0] != n_neg:
            out.append((("spectrum", name), k - 1, k))
    return out


@dataclass(frozen=True)
class MarchOptions:
    """How :func:`march` steps and when it stops (they travel together through every caller).

    ``ds`` the first step (arclength in the weighted norm; bounds ``ds_min``, ``ds_max``,
    default ds / 4096 and 8 ds: a sharply curved fold may need the small lower bound);
    ``direction`` of p's change; stops when p leaves [``p_min``, ``p_max``], ``max_folds``
    folds were passed (then ``steps_after_fold`` more points), ``max_steps`` points, or the step
    falls below ds_min. ``tol``, ``max_iter``: the corrector's; ``cos_min``: the largest turn
    of the tangent in one step. ``locate``: locate each fold (:func:`.singular.fold_between`, to
    ``fold_tol_p`` in p and residual ``fold_tol_res``, default tol). ``stop_at_branch_point``:
    stop where the index changes without a fold (a branch point); ``stop_on``: monitor names
    whose sign change stops the march. Where the step falls to ds_min, a corner step (along
    ``corner_direction`` first) is tried before giving up; each is listed in ``crossings`` as
    ("corner", k - 1, k). ``fold_window``: stop ``fold_window`` points after a fold unless a
    fold back to a forward (sign ``direction``), stable (index 0) branch comes first (then go
    on, up to ``max_folds``): a fold pair of a small hysteresis loop (a contact switching) is
    passed, the branch's end is not. ``fold_retreat``: the window also lasts while p stays
    within fold_retreat of that fold (up to 4 windows): a loop of many small steps is passed
    too. ``index(point)``: the index that says "stable" there (default the Morse index, every
    block; a branch of symmetric states may pass ``lambda pt: pt.n_negative``, stable among
    them)."""

    ds: float
    direction: int = 1
    p_min: float = -math.inf
    p_max: float = math.inf
    ds_min: float | None = None
    ds_max: float | None = None
    max_steps: int = 400
    max_folds: int = 1
    steps_after_fold: int = 0
    tol: float = 1e-10
    max_iter: int = 8
    cos_min: float = 0.98
    locate: bool = True
    fold_tol_p: float = 1e-12
    fold_tol_res: float | None = None
    stop_at_branch_point: bool = False
    fold_window: int | None = None
    fold_retreat: float | None = None
    stop_on: tuple = ()
    corner_direction: object = None
    index: object = morse_index

    def bounded(self) -> "MarchOptions":
        """With the step bounds filled in and checked (ValueError naming the bad one)."""
        o = replace(self, ds_min=self.ds / 4096.0 if self.ds_min is None else self.ds_min,
                    ds_max=8.0 * self.ds if self.ds_max is None else self.ds_max)
        check_step(o.ds, o.ds_min, o.ds_max)
        return o


def _advance(system, pts, ds, o, monitors, spectra):
    """The next point after pts[-1] (step control in the module docstring): (point, the step
    it took, whether it is a corner step), point None when even the corner step failed."""
    cur = pts[-1]
    while True:
        x, p, hist, ok = corrector(system, cur.x + ds * cur.t_x, cur.p + ds * cur.t_p, cur.t_x,
                                   cur.t_p, tol=o.tol, max_iter=o.max_iter)
        new = make_point(system, x, p, hist, (cur.t_x, cur.t_p), monitors, spectra) if ok else None
        if new is not None and _accept(system, cur, new, ds, o.ds_min, o.cos_min):
            return new, ds, False
        if ds > o.ds_min:
            ds = max(0.5 * ds, o.ds_min)
            continue
        new = _corner_step(system, pts, o.ds, o, monitors, spectra)
        return new, ds, new is not None


class _Ending:
    """When a march stops after its folds (MarchOptions max_folds, steps_after_fold,
    fold_window, fold_retreat): ``after`` points still to go (None: no count running) and the
    strain of the fold that started the window."""

    def __init__(self, o):
        self.o, self.after, self.end_p = o, None, None

    def fold(self, new, n_folds):
        o = self.o
        if n_folds >= o.max_folds:
            self.after = o.steps_after_fold if self.after is None else min(self.after,
                                                                          o.steps_after_fold)
        elif o.fold_window is not None:
            # a fold back to a forward, stable branch closes a small loop: go on; any other
            # fold ends the branch unless such a fold follows within the window
            back = new.t_p * (1 if o.direction > 0 else -1) > 0 and o.index(new) == 0
            self.after = None if back else o.fold_window
            self.end_p = None if back else (new.p if self.end_p is None else self.end_p)

    def done(self, new) -> bool:
        if self.after is None:
            return False
        o = self.o
        near = (o.fold_retreat is not None and self.end_p is not None
                and abs(new.p - self.end_p) < o.fold_retreat and self.after > -3 * (o.fold_window or 0))
        if self.after <= 0 and not near:
            return True
        self.after -= 1
        return False


def march(system, first, options: MarchOptions | None = None, *, monitors=None, spectra=None,
          **overrides) -> Branch:
    """Follow the branch from its point ``first`` (a :class:`.base.Point`, oriented by its
    tangent) as ``options`` (:class:`MarchOptions`, or its fields as keywords ``overrides``)
    say. ``monitors``: {name: f(x, p, factor) -> float}, evaluated at every point; their sign
    changes are listed in ``crossings``; ``spectra(x, p, factor)`` -> {block: (n_negative,
    lowest)}, evaluated at every point, each change of a block's negative count listed there
    too."""
    o = (replace(options, **overrides) if options is not None else MarchOptions(**overrides))
    o = o.bounded()
    ds, pts, folds, crossings = o.ds, [first], [], []
    ending = _Ending(o)
    reason = f"max_steps ({o.max_steps})"
    while len(pts) < o.max_steps:
        cur = pts[-1]
        new, ds, corner = _advance(system, pts, ds, o, monitors, spectra)
        if new is None:
            reason = f"step below ds_min ({o.ds_min:.3g}) at p = {cur.p:.10g}"
            break
        if corner:
            crossings.append(("corner", len(pts) - 1, len(pts)))
        pts.append(new)
        ds = (min(ds * 1.6, o.ds_max) if new.n_iter <= 2 else max(ds * 0.6, o.ds_min)
              if new.n_iter >= 5 else ds)
        found = _crossings(cur, new, len(pts) - 1)
        crossings += found
        if o.stop_at_branch_point and any(c[0] == "index" for c in found):
            reason = f"branch point (index {cur.n_negative} -> {new.n_negative}) at p = {new.p:.10g}"
            break
        hit = [c[0] for c in found if c[0] in o.stop_on]
        if hit:
            reason = f"monitor {hit[0]} changed sign at p = {new.p:.10g}"
            break
        if (new.t_p < 0.0) != (cur.t_p < 0.0):
            folds.append(fold_between(system, cur, new, o.tol, o.fold_tol_p,
                                      o.fold_tol_res or o.tol, monitors) if o.locate else None)
            ending.fold(new, len(folds))
        if not o.p_min <= new.p <= o.p_max:
            reason = f"p left [{o.p_min}, {o.p_max}]"
            break
        if ending.done(new):
            reason = f"{len(folds)} fold(s) passed"
            break
    return Branch(tuple(pts), tuple(folds), tuple(crossings), reason)


def point_at(system, branch, p, *, tol=1e-10) -> np.ndarray:
    """The state of ``branch`` at parameter p: predicted from the nearest point before p along the
    branch (its tangent), then corrected by Newton at fixed p. ValueError if no segment of the
    branch spans p."""
    pts = branch.points
    for a, b in zip(pts[:-1], pts[1:]):
        if min(a.p, b.p) <= p <= max(a.p, b.p):
            start = a if abs(a.p - p) <= abs(b.p - p) else b
            guess = start.x + start.t_x * (p - start.p) / start.t_p
            return newton_fixed(system, guess, p, tol=tol)[0]
    raise ValueError(f"p = {p!r} is not spanned by the branch ({pts[0].p} .. {pts[-1].p})")
