"""The exact location of singular points of F(x, p) = 0 (the systems of :mod:`.base`).

Folds are where t_p changes sign between two points. Any singular point of a symmetric test
matrix B(x, p) (B = J for a fold; the antisymmetric block of a symmetric state for a pitchfork) is
located by the minimally augmented system (Govaerts; as BifurcationKit's fold locator)

    F(x, p) = 0,    psi(x, p) = 0,   [[B, b], [b^T, 0]] [v; -psi] = [0; 1],

with border b (a unit approximate null vector of B, updated to v / |v| each iteration). psi is
the bordered test function: psi -> lambda (the eigenvalue of B along b) when b is close to its
eigenvector, and by the bordering lemma dpsi = v^T dB v. Newton on (x, p) uses the matrix
[[J, F_p], [psi_x^T, psi_p]], regular at a fold although J is singular there; for a fold it is
solved by block elimination with the factor of J (J y = b is inverse iteration, accurate although J
is nearly singular), otherwise (and as fallback) by a sparse LU of the bordered matrices.
psi_x = grad_x (v^T B v) at fixed v is, for B = J the Hessian of an energy (third derivatives
symmetric), the directional derivative d/ddelta J(x + delta v) v, taken by central differences
(it only enters the Newton matrix: the located point depends on F and psi alone). The error quoted
is the last Newton correction of p.

A sharply curved fold can lie outside Newton's basin from the last continuation point; then
:func:`fold_between` first refines it on the branch (regula falsi on t_p along the arclength).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .base import corrector, make_point


@dataclass(frozen=True, eq=False)
class Special:
    """A located singular point: ``kind`` ("fold", "pitchfork", ...), p, x, residual norm of F,
    error (last Newton correction |dp|), psi (test function at the end), null vector v of the test
    matrix (unit, in the test matrix's coordinates), transversality v . F_p (nan when v is not
    in x's space), Newton iterations, converged, history of (|dp|, |F|)."""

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


def refine_zero(system, cur, s_hi, value, *, tol=1e-10, max_iter=12, monitors=None,
                value_tol=1e-10):
    """The point of the branch through ``cur`` where the scalar ``value(point)`` vanishes, by
    regula falsi (Illinois) on s -> value(point(s)), s the arclength from ``cur`` along its tangent
    (value(cur) and value(point(s_hi)) of opposite signs), each point a corrector step from
    ``cur``. Returns (point, |p change of the last iteration|) or (None, inf)."""
    def at(s):
        x, p, hist, ok = corrector(system, cur.x + s * cur.t_x, cur.p + s * cur.t_p, cur.t_x,
                                      cur.t_p, tol=tol, max_iter=12)
        if not ok:
            return None
        return make_point(system, x, p, hist, (cur.t_x, cur.t_p), monitors)
    lo, hi = 0.0, float(s_hi)
    g_lo = value(cur)
    pt_hi = at(hi)
    if pt_hi is None:
        return None, math.inf
    g_hi = value(pt_hi)
    best, change, side = pt_hi, math.inf, 0
    for _ in range(max_iter):
        s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        pt = at(s)
        if pt is None:
            break
        g = value(pt)
        change, best = abs(pt.p - best.p), pt
        if (g < 0.0) == (g_lo < 0.0):
            lo, g_lo = s, g
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = s, g
            if side == 1:
                g_lo *= 0.5
            side = 1
        if abs(g) < value_tol or hi - lo < 1e-12 * s_hi:
            break
    return best, change


def refine_fold(system, cur, s_hi, *, tol=1e-10, max_iter=12, monitors=None):
    """:func:`refine_zero` of t_p: the fold on the branch through ``cur``. Well conditioned where
    Newton on the fold system may not be (a sharply curved fold): p(s) is quadratic in s - s*
    there, so p is found to the square of the bracket."""
    return refine_zero(system, cur, s_hi, lambda pt: pt.t_p, tol=tol, max_iter=max_iter,
                       monitors=monitors)


def fold_between(system, cur, new, tol, tol_p, tol_res, monitors):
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
    # this fold: a turn from increasing p (t_p > 0) lies beyond both points, one from decreasing
    # p below both (p is extremal there), and near them (a Newton step may reach another fold)
    def ours(sp):
        slack = 1e-9 + abs(new.p - cur.p)  # a nearly degenerate turn is flat over the pair
        side = (sp.p >= max(cur.p, new.p) - slack) if cur.t_p > 0 else (
            sp.p <= min(cur.p, new.p) + slack)
        return sp.converged and side and dist(sp.x, sp.p, near) <= 2.0 * ds
    if ours(sp):
        return sp
    ref, change = refine_fold(system, cur, ds, tol=tol, monitors=monitors)
    if ref is None:
        return sp
    sp = locate_singular(system, ref.x, ref.p, ref.t_x, kind="fold", tol_p=tol_p,
                         tol_res=tol_res, max_step=ds)
    if ours(sp) and abs(sp.p - ref.p) < 1e-6:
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
    for any other B, by sparse LU of the bordered matrices.
    Signature: the state, its border and the optional test matrix with its gradient, then four
    independent tolerances with defaults; a record of them would only be unpacked here."""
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
    fp = system.dfdp(x, p)
    # v . F_p: a fold's transversality; a block's null vector lives in another space (nan)
    trans = float(v @ fp) if v.shape == np.shape(fp) else math.nan
    return Special(kind, p, x, hist[-1][1], abs(dp), psi, v, trans, len(hist), converged,
                   tuple(hist))
