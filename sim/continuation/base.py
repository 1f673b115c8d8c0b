"""The shared pieces of continuation: the problem F(x, p) = 0 as a :class:`System`, its points,
factorizations of symmetric (possibly indefinite) matrices, Newton at fixed p, and the
pseudo-arclength corrector. :mod:`.stepper` marches along a branch with them and :mod:`.singular`
locates its singular points; both import this module, neither imports the other's internals.

Generic: nothing here knows about particles. A :class:`System` gives callables for the residual
F(x, p) (n,), its Jacobian J = dF/dx (sparse, symmetric: F is the gradient of an energy), a
factorization of J (``solve`` and, when known, ``n_negative``, the number of negative eigenvalues)
and dF/dp (n,).

Corrector (Keller's pseudo-arclength). With the inner product <u, v> = w u_x . v_x + u_p v_p
(w = ``System.weight``, so that strain and positions count alike) and the unit tangent t of the
branch at a point (x_k, p_k), the predictor is (x, p) = (x_k, p_k) + ds t and the corrector is
Newton on

    F(x, p) = 0,    N(x, p) = w t_x . (x - x_pred) + t_p (p - p_pred) = 0,

i.e. on the bordered matrix [[J, F_p], [w t_x^T, t_p]], solved by block elimination with the
factor of J: J a = F, J b = F_p, dp = (w t_x . a - N) / (t_p - w t_x . b), dx = -a - b dp. J may be
indefinite (unstable branches): the factor must handle that (an LDL^T). The tangent solves
J b = F_p, t = (-b, 1) normalized, oriented along the previous one (or ``direction`` at the start).
"""
from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import qdldl
import scipy.linalg
import scipy.sparse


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


class BlockFactor:
    """The factor of an explicit sparse symmetric matrix (a restricted problem's Jacobian, a
    block): ``solve``, and ``n_negative`` the eigenvalues below ``floor`` (<= 0: the zero-mode
    floor), counted on first use only (a corrector iterate never needs it). Up to ``DENSE_MAX``
    rows dense (LU with pivoting; the count from the eigenvalues), beyond by
    :class:`SymmetricLDL` (the count its inertia of matrix - floor I)."""

    DENSE_MAX = 400

    def __init__(self, matrix, floor=0.0):
        self._a, self._floor = matrix, float(floor)
        self._n_negative = None
        n = matrix.shape[0]
        if n <= self.DENSE_MAX:
            self._dense = matrix.toarray() if scipy.sparse.issparse(matrix) else np.asarray(matrix)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
                lu = scipy.linalg.lu_factor(self._dense, check_finite=False)
            singular = not np.all(np.isfinite(lu[0])) or np.any(np.diag(lu[0]) == 0.0)
            self._lu = None if singular else lu
        else:
            self._dense = None
            self._ldl = SymmetricLDL(matrix)

    @property
    def n_negative(self):
        if self._n_negative is None:
            if self._dense is not None:
                self._n_negative = int(np.sum(self.eigenvalues < self._floor))
            else:
                n = self._a.shape[0]
                eye = scipy.sparse.identity(n, format="csr")
                self._n_negative = SymmetricLDL(self._a - self._floor * eye).n_negative
        return self._n_negative

    @functools.cached_property
    def eigenvalues(self):
        """All eigenvalues, ascending (dense matrices only: None beyond DENSE_MAX)."""
        return None if self._dense is None else np.linalg.eigvalsh(self._dense)

    def solve(self, b):
        if self._dense is None:
            return self._ldl.solve(b)
        if self._lu is None:
            raise np.linalg.LinAlgError("BlockFactor.solve: the matrix is singular")
        return scipy.linalg.lu_solve(self._lu, b, check_finite=False)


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
    J there (None: unknown), the values of the caller's monitors and ``spectra``: block name ->
    (its negative eigenvalues, its lowest eigenvalue), from the caller's ``spectra`` callable."""

    p: float
    x: np.ndarray
    t_x: np.ndarray
    t_p: float
    residual: float
    n_iter: int
    history: tuple
    n_negative: int | None
    monitors: dict = field(default_factory=dict)
    spectra: dict = field(default_factory=dict)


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


def unit_tangent(system, fac, x, p, ref):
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


def morse_index(point) -> int | None:
    """The Morse index of a point: the sum of its blocks' negative counts when it has spectra
    (a branch in a symmetric subspace, each block of the Hessian counted), else its factor's."""
    if point.spectra:
        return int(sum(n for n, _ in point.spectra.values()))
    return point.n_negative


def make_point(system, x, p, hist, ref, monitors, spectra=None):
    """The :class:`Point` at the converged (x, p): factor there, tangent oriented along ``ref``
    ((t_x, t_p), or (None, direction)), index, monitors and ``spectra(x, p, factor)`` -> {block:
    (n_negative, lowest eigenvalue)} (None: none)."""
    fac = system.factorize(x, p)
    t_x, t_p = unit_tangent(system, fac, x, p, ref)
    mon = {name: float(f(x, p, fac)) for name, f in (monitors or {}).items()}
    spec = {} if spectra is None else dict(spectra(x, p, fac))
    x = np.array(x, float)
    x.flags.writeable = False
    return Point(float(p), x, t_x, float(t_p), hist[-1], len(hist) - 1, hist,
                 getattr(fac, "n_negative", None), mon, spec)
