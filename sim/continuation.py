"""Pseudo-arclength continuation of F(x, p) = 0.

Generic: nothing here knows about particles. A :class:`System` gives callables for the residual
F(x, p) (n,), its Jacobian J = dF/dx (sparse, symmetric: F is the gradient of an energy), a
factorization of J (``solve`` and, when known, ``n_negative``, the number of negative eigenvalues)
and dF/dp (n,).

Continuation (Keller's pseudo-arclength). With the inner product <u, v> = w u_x . v_x + u_p v_p
(w = ``System.weight``, so that strain and positions count alike) and the unit tangent t of the
branch at a point (x_k, p_k), the predictor is (x, p) = (x_k, p_k) + ds t and the corrector is
Newton on

    F(x, p) = 0,    N(x, p) = w t_x . (x - x_pred) + t_p (p - p_pred) = 0,

i.e. on the bordered matrix [[J, F_p], [w t_x^T, t_p]], solved by block elimination with the
factor of J: J a = F, J b = F_p, dp = (w t_x . a - N) / (t_p - w t_x . b), dx = -a - b dp. J may be
indefinite (unstable branches): the factor must handle that (an LDL^T). The tangent solves
J b = F_p, t = (-b, 1) normalized, oriented along the previous one (or ``direction`` at the start).
Step control: ds grows by 1.6 after an easy corrector (<= 2 iterations), shrinks by 0.6 after a
hard one (>= 5), and a step is redone at ds / 2 when the corrector fails or the tangent turns by
more than arccos(``cos_min``), or when the Morse index changed without a fold (the corrector
jumped to another branch near a pitchfork), unless ds is already at ds_min (a true branch point).

Folds are where t_p changes sign between two points; they are located by :mod:`sim.singular`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import qdldl
import scipy.sparse

from . import singular


def max_abs(r) -> float:
    """The default residual norm: the largest component."""
    return float(np.max(np.abs(r))) if len(r) else 0.0


class SymmetricLDL:
    """LDL^T of a sparse symmetric (possibly indefinite) matrix under an AMD ordering (QDLDL);
    ``n_negative``: number of negative pivots, = negative eigenvalues by Sylvester's law. ``solve``
    adds one step of iterative refinement (no pivoting: refinement repairs small pivots)."""

    def __init__(self, matrix):
        self._a = scipy.sparse.csc_matrix(matrix)
        try:
            self._lu = qdldl.Solver(self._a)
        except (RuntimeError, ValueError):  # a zero pivot: singular
            self._lu = None
            self.n_negative = None
            return
        self.n_negative = int(np.sum(self._lu.factors()[1] < 0.0))

    def solve(self, b):
        if self._lu is None:
            raise np.linalg.LinAlgError("SymmetricLDL.solve: the matrix is singular")
        x = self._lu.solve(b)
        return x + self._lu.solve(b - self._a @ x)


@dataclass(frozen=True)
class System:
    """F(x, p) = 0 as callables (see the module docstring).

    residual(x, p) -> (n,); jacobian(x, p) -> sparse symmetric (n, n); dfdp(x, p) -> (n,);
    factor(x, p) -> object with solve(b) and n_negative (int or None); default: LDL^T of jacobian.
    norm: the residual norm of the convergence tests. weight: w of the inner product.
    fd_step: the displacement (units of x) of the central differences of J (psi_x); fd_step_p
    the same for p. jvp(x, p, u) -> J u (default: jacobian(x, p) @ u).
    """

    def jv(self, x, p, u):
        return self.jvp(x, p, u) if self.jvp is not None else self.jacobian(x, p) @ u

    residual: Callable
    jacobian: Callable
    dfdp: Callable
    factor: Callable | None = None
    norm: Callable = max_abs
    weight: float = 1.0
    fd_step: float = 1e-6
    fd_step_p: float = 1e-7
    jvp: Callable | None = None

    def factorize(self, x, p):
        if self.factor is not None:
            return self.factor(x, p)
        return SymmetricLDL(self.jacobian(x, p))


@dataclass(frozen=True, eq=False)
class Point:
    """One converged point of a branch: parameter p, state x (n,), unit tangent (t_x, t_p),
    residual norm, corrector iterations (and the residual norms they went through), n_negative of
    J there (None: unknown) and the values of the caller's monitors."""

    p: float
    x: np.ndarray
    t_x: np.ndarray
    t_p: float
    residual: float
    n_iter: int
    history: tuple
    n_negative: int | None
    monitors: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Branch:
    """A continued branch: points in order, located folds, sign changes of the monitors as
    (name, index before, index after), and why it stopped."""

    points: tuple
    folds: tuple
    crossings: tuple
    stop_reason: str


def check_step(ds, ds_min, ds_max):
    """ds, ds_min, ds_max > 0 and ds_min <= ds <= ds_max (ValueError naming the parameter)."""
    for name, v in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} (continuation step) must be finite and > 0, got {v!r}")
    if not ds_min <= ds <= ds_max:
        raise ValueError(f"ds must lie in [ds_min, ds_max] = [{ds_min}, {ds_max}], got {ds}")


def newton_fixed(system, x, p, *, tol=1e-10, max_iter=30):
    """Newton in x at fixed p from x. Returns (x, residual norm, iterations); raises
    RuntimeError when it does not reach ``tol``."""
    x = np.array(x, float)
    r = system.residual(x, p)
    res = system.norm(r)
    for it in range(max_iter):
        if res <= tol:
            return x, res, it
        x = x - system.factorize(x, p).solve(r)
        r = system.residual(x, p)
        res = system.norm(r)
    if res <= tol:
        return x, res, max_iter
    raise RuntimeError(f"newton_fixed: residual {res:.3g} > tol {tol:.3g} after {max_iter} "
                       f"iterations at p = {p!r}")


def _unit_tangent(system, fac, x, p, ref):
    """Unit tangent (t_x, t_p) from J b = F_p, t ~ (-b, 1), oriented so that <t, ref> > 0 (ref: a
    previous tangent (t_x, t_p), or (None, direction) at the start)."""
    b = fac.solve(system.dfdp(x, p))
    w = system.weight
    nrm = math.sqrt(w * float(b @ b) + 1.0)
    t_x, t_p = -b / nrm, 1.0 / nrm
    ref_x, ref_p = ref
    dot = t_p * ref_p + (w * float(t_x @ ref_x) if ref_x is not None else 0.0)
    if dot < 0.0:
        t_x, t_p = -t_x, -t_p
    return t_x, t_p


def corrector(system, x_pred, p_pred, t_x, t_p, *, tol=1e-10, max_iter=8):
    """Pseudo-arclength Newton from the predicted point (see the module docstring). Returns
    (x, p, history of residual norms, converged)."""
    w = system.weight
    x, p = np.array(x_pred, float), float(p_pred)
    r = system.residual(x, p)
    hist = [system.norm(r)]
    for _ in range(max_iter):
        if hist[-1] <= tol and len(hist) > 1:
            return x, p, tuple(hist), True
        fac = system.factorize(x, p)
        try:
            a = fac.solve(r)
            b = fac.solve(system.dfdp(x, p))
        except (np.linalg.LinAlgError, RuntimeError):
            return x, p, tuple(hist), False
        n_res = w * float(t_x @ (x - x_pred)) + t_p * (p - p_pred)
        den = t_p - w * float(t_x @ b)
        if not (math.isfinite(den) and den != 0.0):
            return x, p, tuple(hist), False
        dp = (w * float(t_x @ a) - n_res) / den
        dx = -a - b * dp
        # backtracking: a full step that raises the residual is halved (up to 3 times). Newton
        # cycles where a contact is about to open or close (the Hertz stiffness grows as the
        # square root of the overlap, so the Hessian is not Lipschitz there); damping breaks that
        best = None
        for t in (1.0, 0.5, 0.25, 0.125):
            r_t = system.residual(x + t * dx, p + t * dp)
            n_t = system.norm(r_t)
            if best is None or n_t < best[0]:
                best = (n_t, t, r_t)
            if n_t < hist[-1]:
                break
        n_t, t, r = best
        x, p = x + t * dx, p + t * dp
        hist.append(n_t)
        if not math.isfinite(hist[-1]) or (len(hist) > 3 and hist[-1] > hist[-2] > hist[-3]):
            return x, p, tuple(hist), False
    return x, p, tuple(hist), hist[-1] <= tol


def make_point(system, x, p, hist, ref, monitors):
    """The :class:`Point` at the converged (x, p): factor there, tangent oriented along ``ref``
    ((t_x, t_p), or (None, direction)), index and monitors."""
    fac = system.factorize(x, p)
    t_x, t_p = _unit_tangent(system, fac, x, p, ref)
    mon = {name: float(f(x, p, fac)) for name, f in (monitors or {}).items()}
    x = np.array(x, float)
    x.flags.writeable = False
    return Point(float(p), x, t_x, float(t_p), hist[-1], len(hist) - 1, hist,
                 getattr(fac, "n_negative", None), mon)


def continue_branch(system, x0, p0, *, ds, direction=1, p_min=-math.inf, p_max=math.inf,
                    ds_min=None, ds_max=None, max_steps=400, max_folds=1, steps_after_fold=0,
                    tol=1e-10, max_iter=8, cos_min=0.98, monitors=None, locate=True,
                    fold_tol_p=1e-12, fold_tol_res=None, stop_at_branch_point=False,
                    fold_window=None) -> Branch:
    """Follow the branch through the equilibrium (x0, p0) (first corrected at fixed p0) in the
    direction of p's sign ``direction``, until p leaves [p_min, p_max], ``max_folds`` folds were
    passed (then ``steps_after_fold`` more points), ``max_steps`` points, or the step falls below
    ``ds_min``. ``monitors``: {name: f(x, p, factor) -> float}, evaluated at every point; their
    sign changes are listed in ``crossings``. ``locate``: locate each fold
    (:func:`sim.singular.fold_between`).
    ``stop_at_branch_point``: stop where the index changes without a fold (a branch point).
    ``fold_window``: stop ``fold_window`` points after a fold unless a fold back to a forward,
    stable (index 0) branch comes first (then go on, up to ``max_folds``): a fold pair of a small
    hysteresis loop (a contact switching) is passed, the branch's end is not.
    ds (default bounds ds / 4096 and 8 ds) is arclength in the weighted norm; a sharply curved
    fold may need the small lower bound."""
    ds_min = ds / 4096.0 if ds_min is None else ds_min
    ds_max = 8.0 * ds if ds_max is None else ds_max
    check_step(ds, ds_min, ds_max)
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    x, res, it = newton_fixed(system, x0, p0, tol=tol)
    pts = [make_point(system, x, p0, (res,) * (it + 1), (None, float(direction)), monitors)]
    folds, crossings = [], []
    after = None
    reason = f"max_steps ({max_steps})"
    w = system.weight
    while len(pts) < max_steps:
        cur = pts[-1]
        xp = cur.x + ds * cur.t_x
        pp = cur.p + ds * cur.t_p
        x, p, hist, ok = corrector(system, xp, pp, cur.t_x, cur.t_p, tol=tol, max_iter=max_iter)
        new = None
        if ok:
            new = make_point(system, x, p, hist, (cur.t_x, cur.t_p), monitors)
            cos = w * float(new.t_x @ cur.t_x) + new.t_p * cur.t_p
            turned = (new.t_p < 0.0) != (cur.t_p < 0.0)
            # the index changes along a branch only at a fold; anywhere else the corrector has
            # jumped to another branch (near a pitchfork), unless the step is already minimal
            jumped = (new.n_negative is not None and cur.n_negative is not None
                      and new.n_negative != cur.n_negative and not turned)
            if (cos < cos_min or jumped) and ds > ds_min:
                ok = False
        if not ok:
            if ds <= ds_min:
                reason = f"step below ds_min ({ds_min:.3g}) at p = {cur.p:.10g}"
                break
            ds = max(0.5 * ds, ds_min)
            continue
        pts.append(new)
        n_it = new.n_iter
        ds = min(ds * 1.6, ds_max) if n_it <= 2 else max(ds * 0.6, ds_min) if n_it >= 5 else ds
        if (new.n_negative != cur.n_negative and (new.t_p < 0.0) == (cur.t_p < 0.0)
                and new.n_negative is not None and cur.n_negative is not None):
            crossings.append(("index", len(pts) - 2, len(pts) - 1))  # a branch point
            if stop_at_branch_point:
                reason = f"branch point (index {cur.n_negative} -> {new.n_negative}) at p = {new.p:.10g}"
                break
        for name in new.monitors:
            a, b = cur.monitors[name], new.monitors[name]
            if (a < 0.0) != (b < 0.0):
                crossings.append((name, len(pts) - 2, len(pts) - 1))
        if (new.t_p < 0.0) != (cur.t_p < 0.0):
            if locate:
                folds.append(singular.fold_between(system, cur, new, tol, fold_tol_p,
                                           fold_tol_res or tol, monitors))
            else:
                folds.append(None)
            if len(folds) >= max_folds:
                after = steps_after_fold if after is None else min(after, steps_after_fold)
            elif fold_window is not None:
                # a fold back to a forward, stable branch closes a small loop: go on; any other
                # fold ends the branch unless such a fold follows within the window
                back = new.t_p * (1 if direction > 0 else -1) > 0 and new.n_negative == 0
                after = None if back else fold_window
        if not p_min <= new.p <= p_max:
            reason = f"p left [{p_min}, {p_max}]"
            break
        if after is not None:
            if after <= 0:
                reason = f"{len(folds)} fold(s) passed"
                break
            after -= 1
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
