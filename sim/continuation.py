"""Pseudo-arclength continuation of F(x, p) = 0 and the exact location of its singular points.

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
more than arccos(``cos_min``) (that keeps the predictor on the branch through near-singular
stretches such as an imperfect pitchfork).

Folds are where t_p changes sign between two points. Any singular point of a symmetric test
matrix B(x, p) (B = J for a fold; the antisymmetric block of a symmetric state for a pitchfork) is
located by the minimally augmented system (Govaerts; as BifurcationKit's fold locator)

    F(x, p) = 0,    psi(x, p) = 0,   [[B, b], [b^T, 0]] [v; -psi] = [0; 1],

with border b (a unit approximate null vector of B, updated to v / |v| each iteration). psi is
the bordered test function: psi -> lambda (the eigenvalue of B along b) when b is close to its
eigenvector, and by the bordering lemma dpsi = v^T dB v. Newton on (x, p) uses the matrix
[[J, F_p], [psi_x^T, psi_p]], regular at a fold although J is singular there; it is solved by a
sparse LU with pivoting. psi_x = grad_x (v^T B v) at fixed v is, for B = J the Hessian of an energy
(third derivatives symmetric), the directional derivative d/ddelta J(x + delta v) v, taken by
central differences (it only enters the Newton matrix: the located point depends on F and psi
alone). The error quoted is the last Newton correction of p.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import qdldl
import scipy.sparse
import scipy.sparse.linalg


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
class Special:
    """A located singular point: ``kind`` ("fold", "pitchfork", ...), p, x, residual norm of F,
    error (last Newton correction |dp|), psi (test function at the end), null vector v of the test
    matrix (unit), transversality v . F_p, Newton iterations, converged, history of (|dp|, |F|)."""

    kind: str
    p: float
    x: np.ndarray
    residual: float
    error: float
    psi: float
    null_vector: np.ndarray
    transversality: float
    n_iter: int
    converged: bool
    history: tuple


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
        x = x - a - b * dp
        p = p + dp
        r = system.residual(x, p)
        hist.append(system.norm(r))
        if not math.isfinite(hist[-1]) or (len(hist) > 3 and hist[-1] > hist[-2] > hist[-3]):
            return x, p, tuple(hist), False
    return x, p, tuple(hist), hist[-1] <= tol


def _make_point(system, x, p, hist, ref, monitors):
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
                    fold_tol_p=1e-12, fold_tol_res=None) -> Branch:
    """Follow the branch through the equilibrium (x0, p0) (first corrected at fixed p0) in the
    direction of p's sign ``direction``, until p leaves [p_min, p_max], ``max_folds`` folds were
    passed (then ``steps_after_fold`` more points), ``max_steps`` points, or the step falls below
    ``ds_min``. ``monitors``: {name: f(x, p, factor) -> float}, evaluated at every point; their
    sign changes are listed in ``crossings``. ``locate``: locate each fold (:func:`locate_singular`
    from the point of the pair with the smaller |t_p|, its tangent as the border).
    ds (default bounds ds / 4096 and 8 ds) is arclength in the weighted norm; a sharply curved
    fold may need the small lower bound."""
    ds_min = ds / 4096.0 if ds_min is None else ds_min
    ds_max = 8.0 * ds if ds_max is None else ds_max
    check_step(ds, ds_min, ds_max)
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    x, res, it = newton_fixed(system, x0, p0, tol=tol)
    pts = [_make_point(system, x, p0, (res,) * (it + 1), (None, float(direction)), monitors)]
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
            new = _make_point(system, x, p, hist, (cur.t_x, cur.t_p), monitors)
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
        for name in new.monitors:
            a, b = cur.monitors[name], new.monitors[name]
            if (a < 0.0) != (b < 0.0):
                crossings.append((name, len(pts) - 2, len(pts) - 1))
        if (new.t_p < 0.0) != (cur.t_p < 0.0):
            if locate:
                folds.append(_fold_between(system, cur, new, tol, fold_tol_p,
                                           fold_tol_res or tol, monitors))
            else:
                folds.append(None)
            if len(folds) >= max_folds and after is None:
                after = steps_after_fold
        if not p_min <= new.p <= p_max:
            reason = f"p left [{p_min}, {p_max}]"
            break
        if after is not None:
            if after <= 0:
                reason = f"{len(folds)} fold(s) passed"
                break
            after -= 1
    return Branch(tuple(pts), tuple(folds), tuple(crossings), reason)


def refine_fold(system, cur, s_hi, *, tol=1e-10, max_iter=12, monitors=None):
    """The point of the branch through ``cur`` where t_p = 0, by regula falsi (Illinois) on
    s -> t_p(s), s the arclength from ``cur`` (t_p(0) and t_p(s_hi) of opposite signs), each
    evaluation a corrector step from ``cur``. Well conditioned where Newton on the fold system
    may not be (a sharply curved fold): p(s) is quadratic in s - s* there, so p is found to the
    square of the bracket. Returns (point, |p change of the last iteration|)."""
    def at(s):
        x, p, hist, ok = corrector(system, cur.x + s * cur.t_x, cur.p + s * cur.t_p, cur.t_x,
                                   cur.t_p, tol=tol, max_iter=12)
        if not ok:
            return None
        return _make_point(system, x, p, hist, (cur.t_x, cur.t_p), monitors)
    lo, hi = 0.0, float(s_hi)
    g_lo, g_hi = cur.t_p, None
    pt_hi = at(hi)
    if pt_hi is None:
        return None, math.inf
    g_hi = pt_hi.t_p
    best, change, side = pt_hi, math.inf, 0
    for _ in range(max_iter):
        s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        pt = at(s)
        if pt is None:
            break
        change, best = abs(pt.p - best.p), pt
        if (pt.t_p < 0.0) == (g_lo < 0.0):
            lo, g_lo = s, pt.t_p
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = s, pt.t_p
            if side == 1:
                g_lo *= 0.5
            side = 1
        if abs(pt.t_p) < 1e-10 or hi - lo < 1e-12 * s_hi:
            break
    return best, change


def _fold_between(system, cur, new, tol, tol_p, tol_res, monitors):
    """The fold between two points whose t_p differ in sign, located by the minimally augmented
    system from the point with the smaller |t_p|; where that does not converge to a nearby point,
    the fold is first refined on the branch (:func:`refine_fold`) and located from there, and
    failing that the refined point itself is returned (its error the last change of p)."""
    def dist(x, p, pt):
        return math.sqrt(system.weight * float((x - pt.x) @ (x - pt.x)) + (p - pt.p) ** 2)
    ds = dist(new.x, new.p, cur)
    near = cur if abs(cur.t_p) <= abs(new.t_p) else new
    sp = locate_singular(system, near.x, near.p, near.t_x, kind="fold", tol_p=tol_p,
                         tol_res=tol_res, max_step=ds)
    if sp.converged and dist(sp.x, sp.p, near) <= 2.0 * ds:  # converged, and to this fold
        return sp
    ref, change = refine_fold(system, cur, ds, tol=tol, monitors=monitors)
    if ref is None:
        return sp
    sp = locate_singular(system, ref.x, ref.p, ref.t_x, kind="fold", tol_p=tol_p,
                         tol_res=tol_res, max_step=ds)
    if sp.converged and abs(sp.p - ref.p) < 1e-6:
        return sp
    v = ref.t_x / np.linalg.norm(ref.t_x)
    return Special("fold", ref.p, ref.x, ref.residual, max(change, abs(ref.t_p)), math.nan, v,
                   float(v @ system.dfdp(ref.x, ref.p)), 0, change < tol_p * 1e3,
                   (("refined on the branch", change),))


def fd_hessian_gradient(system):
    """grad_x and d/dp of v^T J(x, p) v at fixed v, for J the Hessian of an energy (symmetric
    third derivatives): grad_x = d/ddelta J(x + delta v) v, by central differences."""
    def gradient(x, p, v):
        h = system.fd_step / max(float(np.max(np.abs(v))), 1e-300)
        gx = (system.jv(x + h * v, p, v) - system.jv(x - h * v, p, v)) / (2 * h)
        hp = system.fd_step_p
        gp = float(v @ (system.jv(x, p + hp, v) - system.jv(x, p - hp, v))) / (2 * hp)
        return gx, gp
    return gradient


def bordered_test(matrix, border):
    """The bordered test function of the symmetric sparse ``matrix`` B with unit border b:
    [[B, b], [b^T, 0]] [v; -psi] = [0; 1]. Returns (psi, v); psi ~ the eigenvalue of B along b."""
    n = matrix.shape[0]
    b = np.asarray(border, float).reshape(n, 1)
    m = scipy.sparse.bmat([[scipy.sparse.csc_matrix(matrix), b], [b.T, None]], format="csc")
    rhs = np.zeros(n + 1)
    rhs[-1] = 1.0
    sol = scipy.sparse.linalg.splu(m).solve(rhs)
    return -float(sol[-1]), sol[:n]


def _fold_step_factored(system, x, p, b, gradient):
    """One Newton step of the fold system by block elimination with the factor of J (B = J):
    J y = b gives psi = 1 / (b . y) and v = psi y (inverse iteration: accurate although J is
    nearly singular); J a = F, J c = F_p, dp = (g_x . a - psi) / (g_p - g_x . c), dx = -a - c dp.
    Returns (d (n + 1,), psi, v)."""
    fac = system.factorize(x, p)
    y = fac.solve(b)
    psi = 1.0 / float(b @ y)
    v = psi * y
    gx, gp = gradient(x, p, v)
    a = fac.solve(system.residual(x, p))
    c = fac.solve(system.dfdp(x, p))
    dp = (float(gx @ a) - psi) / (gp - float(gx @ c))
    return np.concatenate([-a - c * dp, [dp]]), psi, v


def _fold_step_bordered(system, x, p, b, gradient, matrix):
    """One Newton step of the singular-point system with the bordered matrices assembled and
    solved by sparse LU with pivoting (any symmetric test matrix B). Returns (d, psi, v)."""
    n = len(x)
    psi, v = bordered_test(matrix(x, p), b)
    gx, gp = gradient(x, p, v)
    jac = scipy.sparse.csc_matrix(system.jacobian(x, p))
    fp = np.asarray(system.dfdp(x, p), float).reshape(n, 1)
    k = scipy.sparse.bmat([[jac, fp], [np.asarray(gx, float).reshape(1, -1), [[gp]]]],
                          format="csc")
    rhs = -np.concatenate([system.residual(x, p), [psi]])
    return scipy.sparse.linalg.splu(k).solve(rhs), psi, v


def locate_singular(system, x, p, border, *, matrix=None, gradient=None, kind="fold",
                    tol_p=1e-12, tol_res=1e-10, max_iter=30, max_step=None) -> Special:
    """Locate the point near (x, p) where F = 0 and the symmetric test matrix B(x, p) (default:
    the Jacobian, i.e. a fold) is singular, by the minimally augmented system (module docstring).
    ``gradient(x, p, v) -> (grad_x, d/dp)`` of v^T B v at fixed v (default
    :func:`fd_hessian_gradient`, valid for B = J). Converged when |dp| <= tol_p and the residual
    norm <= tol_res. ``max_step``: the largest Newton step (weighted norm) allowed, a trust region
    that keeps a degenerate fold's first steps from leaving its neighbourhood.
    A fold (B = J) with a factor of J is solved by block elimination with that factor (the
    factorization the corrector uses); if that does not converge in max_iter / 2 iterations, and
    for any other B, by sparse LU of the bordered matrices."""
    factored = matrix is None and system.factor is not None
    matrix = matrix or system.jacobian
    gradient = gradient or fd_hessian_gradient(system)
    x0, p0 = np.array(x, float), float(p)
    b0 = np.asarray(border, float) / np.linalg.norm(border)
    for fast in ((True, False) if factored else (False,)):
        x, p, b = x0.copy(), p0, b0
        hist, dp, converged = [], math.inf, False
        n_iter = max_iter // 2 if fast and factored else max_iter
        for _ in range(n_iter):
            try:
                if fast:
                    d, psi, v = _fold_step_factored(system, x, p, b, gradient)
                else:
                    d, psi, v = _fold_step_bordered(system, x, p, b, gradient, matrix)
            except (RuntimeError, np.linalg.LinAlgError, ZeroDivisionError):
                break  # a singular factor or augmented matrix: give up on this path
            if not np.all(np.isfinite(d)):
                break
            if max_step is not None:  # a trust region: no step beyond the bracket of the fold
                size = math.sqrt(system.weight * float(d[:-1] @ d[:-1]) + d[-1] ** 2)
                if size > max_step:
                    d = d * (max_step / size)
            x = x + d[:-1]
            dp = float(d[-1])
            p = p + dp
            b = v / np.linalg.norm(v)
            res = system.norm(system.residual(x, p))
            hist.append((abs(dp), res))
            if abs(dp) <= tol_p and res <= tol_res:
                converged = True
                break
        if converged:
            break
    if not hist:
        hist.append((math.inf, system.norm(system.residual(x, p))))
    try:
        if not factored:
            raise np.linalg.LinAlgError
        y = system.factorize(x, p).solve(b)
        psi, v = 1.0 / float(b @ y), y
    except (RuntimeError, np.linalg.LinAlgError):
        psi, v = bordered_test(matrix(x, p), b)
    v = v / np.linalg.norm(v)
    x.flags.writeable = False
    return Special(kind, p, x, hist[-1][1], abs(dp), psi, v,
                   float(v @ system.dfdp(x, p)), len(hist), converged, tuple(hist))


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
