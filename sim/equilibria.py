"""The packing's equilibria as a continuation system G(x, eps) = 0 (for :mod:`sim.continuation`).

x = (x0, y0, x1, y1, ...) (2N,), eps the piston strain, H = H0 (1 - eps) (SCENE.md). The residual
is the energy gradient G = grad U = -f (its norm is the largest force on a particle, as every
minimizer of ``sim`` measures it), so the Jacobian is the exact Hessian, symmetric, positive
definite at a minimum. Strain enters only through the piston wall, V_pw(H - y_a) for each particle
a within R of it, so

    dG/deps: the y-component of particle a is H0 V_pw''(H - y_a), all else 0 (exact),
    dU/deps = H0 P at an equilibrium (P the piston force, sim.forcefield).

The Hessian is factorized by :mod:`sim.linalg.factor` (banded Cholesky, CHOLMOD on the pair list's
pattern, whose ordering is reused along a branch while the pair list lasts; QDLDL's LDL^T where it
is indefinite). Rattlers (dofs without stiffness) get 1 on their diagonal there and are no mode.
The Morse index counts eigenvalues below the zero-mode floor of :func:`sim.linalg.factor.zero_mode_floor`
(floppy regions relaxed to the force tolerance show curvatures of that order of either sign): a
Cholesky of H that succeeds certifies index 0 with nothing else computed; otherwise the index is
the inertia of the LDL^T of H - floor I.

Mirror symmetry x -> W - x (:class:`Mirror`): a permutation sigma of the particles with
site(sigma(a)) the mirror of site(a). The symmetric states form the affine subspace
x = x_c + S z (x_c: every particle at (W/2, 0)); S (2N, n_s) is orthonormal with, per mirror pair
a < sigma(a), the columns (e_xa - e_x sigma(a)) / sqrt(2) and (e_ya + e_y sigma(a)) / sqrt(2), and per
particle on the mirror line (sigma(a) = a, kept at x = W/2) the column e_ya; A (2N, n_a) spans
the antisymmetric rest. At a symmetric state H commutes with the mirror, so H is block diagonal,
S^T H S and A^T H A; the restricted problem S^T G(x_c + S z, eps) = 0 has Jacobian S^T H S, and
its pitchfork is where A^T H A turns singular, with
grad_z (w^T A^T H A w) = S^T d/ddelta [H(x + delta A w) A w] (symmetric third derivatives).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse

from .contact import Law, piston_strain_derivative
from .continuation import SymmetricLDL, System
from .linalg.factor import hessian, lowest_mode, triplet_matvec, zero_mode_floor
from .forcefield import energy_forces, energy_forces_piston, fmax
from .neighbours import cell_list_pairs, needs_rebuild
from .linalg.sparsity import PatternCache


def _regularized(csr):
    """1 on zero diagonals (rattlers' dofs), as sim.linalg.factor does before factorizing."""
    d = csr.diagonal()
    if np.any(d == 0.0):
        csr = csr + scipy.sparse.diags((d == 0.0).astype(float), format="csr")
    return csr


class HessianFactor:
    """The factor the continuation solves with at one state: the Cholesky of H when it succeeds
    (index 0, certified), else QDLDL's LDL^T of H; ``n_negative`` (the Morse index) is then
    counted from H - floor I on first use only (a corrector iterate never needs it).
    ``solve(b)``, ``factor`` (the sim.linalg.factor.Factor)."""

    def __init__(self, hess, floor, patterns):
        self._hess, self._floor, self._patterns = hess, floor, patterns
        fac = hess.factor(patterns=patterns)
        if fac.positive_definite:
            self.factor, self._n_negative = fac, 0
            return
        self.factor = hess.factor(inertia=True, patterns=patterns)
        self._n_negative = None

    @property
    def n_negative(self):
        if self._n_negative is None:
            h, shift = self._hess, -self._floor
            shifted = h.factor(shift=shift, patterns=self._patterns)
            self._n_negative = 0 if shifted.positive_definite else h.factor(
                shift=shift, inertia=True, patterns=self._patterns).n_negative
        return self._n_negative

    def solve(self, b):
        x = self.factor.solve(b)
        if self.factor.kind == "ldl":  # no pivoting: one step of refinement
            h = self._hess
            x = x + self.factor.solve(b - triplet_matvec(h.rows, h.cols, h.vals, 0.0, x))
        return x


class MatrixFactor:
    """As :class:`HessianFactor` for an explicit sparse symmetric matrix (a restricted block)."""

    def __init__(self, matrix, floor):
        self._ldl = SymmetricLDL(matrix)
        n = matrix.shape[0]
        shifted = SymmetricLDL(matrix - floor * scipy.sparse.identity(n, format="csr"))
        self.n_negative = shifted.n_negative

    def solve(self, b):
        return self._ldl.solve(b)


class Packing:
    """The packing of one scene as a continuation system in (x, eps): box width W, stress-free
    height H0, contact law, Verlet skin (the pair list is rebuilt when a particle moved more than
    skin / 2 from where it was built; pairs out of contact add nothing, so results do not depend on
    when), and the force tolerance that sets the zero-mode floor."""

    def __init__(self, W, H0, law: Law, skin=0.3, force_tol=1e-10):
        self.W, self.H0, self.law, self.skin = float(W), float(H0), law, float(skin)
        self.force_tol = float(force_tol)
        self.patterns = PatternCache()
        self._ref = None
        self._pairs = None

    @classmethod
    def from_scene(cls, scene, force_tol=1e-10) -> "Packing":
        return cls(scene.W, scene.H0, Law.from_scene(scene), scene.skin, force_tol)

    def height(self, eps):
        return self.H0 * (1.0 - eps)

    def pairs(self, pos_n2):
        if self._ref is None or pos_n2.shape != self._ref.shape or needs_rebuild(
                pos_n2, self._ref, self.skin):
            self._ref = pos_n2.copy()
            self._pairs = cell_list_pairs(pos_n2, self.W, self.height(0.0), 2 * self.law.R
                                          + self.skin)
        return self._pairs

    def _args(self, x, eps):
        pos = np.ascontiguousarray(np.reshape(x, (-1, 2)), dtype=np.float64)
        return (pos, *self.pairs(pos), self.W, self.height(eps), *self.law.args())

    def gradient(self, x, eps):
        """G = grad U = -f, (2N,)."""
        args = self._args(x, eps)
        f = np.empty_like(args[0])
        energy_forces(*args, f)
        return -f.ravel()

    def energy_piston(self, x, eps):
        """(U, piston force P)."""
        args = self._args(x, eps)
        return energy_forces_piston(*args, np.empty_like(args[0]))

    def residual_norm(self, g):
        """The largest force on a particle, max_a |f_a|."""
        return float(fmax(np.reshape(g, (-1, 2))))

    def hessian(self, x, eps):
        return hessian(*self._args(x, eps))

    def jacobian(self, x, eps):
        """The Hessian (2N, 2N) as CSR, 1 on rattlers' zero diagonals."""
        h = self.hessian(x, eps)
        a = scipy.sparse.coo_matrix((h.vals, (h.rows, h.cols)), shape=(h.n_dof, h.n_dof))
        return _regularized(a.tocsr())

    def hessvec(self, x, eps, u):
        """H u (rattlers' zero diagonals as 1), from the triplets: no matrix assembled."""
        h = self.hessian(x, eps)
        return triplet_matvec(h.rows, h.cols, h.vals, 0.0, np.ascontiguousarray(u, float))

    def dgrad_deps(self, x, eps):
        pos = np.ascontiguousarray(np.reshape(x, (-1, 2)), dtype=np.float64)
        return piston_strain_derivative(pos, self.height(eps), self.H0, self.law.R,
                                        self.law.alpha, self.law.c_pw)

    def floor(self, hess):
        """The zero-mode floor (< 0) of the Hessian ``hess``."""
        dmax = float(np.max(np.abs(hess.vals))) if hess.vals.size else 1.0
        return zero_mode_floor(dmax, self.force_tol, self.law.R)

    def factor(self, x, eps) -> HessianFactor:
        h = self.hessian(x, eps)
        return HessianFactor(h, self.floor(h), self.patterns)

    def lowest_eigenvalue(self, x, eps, v0=None):
        """(lambda_min, unit mode (2N,)) of the Hessian, by inverse iteration with H (+ the
        smallest shift that makes it positive definite)."""
        fac, shift = self.hessian(x, eps).factor_shifted(patterns=self.patterns)
        if fac is None:
            return math.nan, None
        return lowest_mode(fac, v0=v0, shift=shift)

    def weight(self, x):
        """w of the continuation's inner product: 1 / sum_a y_a^2 = 1 / |dx/deps|^2 of the affine
        map y -> y (1 - eps) / (1 - eps0) at eps0 = 0, so an arclength ds moves eps by about
        ds / sqrt(2) where the packing deforms affinely."""
        y = np.reshape(x, (-1, 2))[:, 1]
        return 1.0 / max(float(y @ y), 1e-300)

    def system(self, x0, fd_step=1e-7) -> System:
        """The full problem (all 2N dofs) as a :class:`sim.continuation.System`."""
        return System(self.gradient, self.jacobian, self.dgrad_deps, factor=self.factor,
                      norm=self.residual_norm, weight=self.weight(x0), fd_step=fd_step,
                      jvp=self.hessvec)


def mirror_partner(pos_n2, W, tol=1e-6):
    """sigma (N,) int with pos[sigma[a]] = (W - x_a, y_a) within ``tol``, or None when some
    particle has no mirror image (the configuration, e.g. the scene's lattice, is not mirror
    symmetric)."""
    pos = np.asarray(pos_n2, float)
    key = {}
    for a, (x, y) in enumerate(pos):
        key[(round(x / tol), round(y / tol))] = a
    sigma = np.empty(len(pos), dtype=np.int64)
    for a, (x, y) in enumerate(pos):
        b = key.get((round((W - x) / tol), round(y / tol)))
        if b is None:
            return None
        sigma[a] = b
    return sigma


class Mirror:
    """The mirror x -> W - x of a packing with particle permutation ``sigma``: the symmetric and
    antisymmetric bases S, A (module docstring) and the restricted problem."""

    def __init__(self, sigma, W):
        sigma = np.asarray(sigma, np.int64)
        n = len(sigma)
        if not np.array_equal(sigma[sigma], np.arange(n)):
            raise ValueError("sigma must be an involution (sigma[sigma[a]] == a)")
        self.sigma, self.W, self.n_dof = sigma, float(W), 2 * n
        r = 1.0 / math.sqrt(2.0)
        s_rows, s_cols, s_vals, a_rows, a_cols, a_vals = [], [], [], [], [], []
        ns = na = 0
        for a in range(n):
            b = int(sigma[a])
            if b < a:
                continue
            if b == a:  # on the mirror line: y free, x fixed at W/2
                s_rows.append(2 * a + 1), s_cols.append(ns), s_vals.append(1.0)
                a_rows.append(2 * a), a_cols.append(na), a_vals.append(1.0)
                ns, na = ns + 1, na + 1
                continue
            s_rows += [2 * a, 2 * b, 2 * a + 1, 2 * b + 1]
            s_cols += [ns, ns, ns + 1, ns + 1]
            s_vals += [r, -r, r, r]
            a_rows += [2 * a, 2 * b, 2 * a + 1, 2 * b + 1]
            a_cols += [na, na, na + 1, na + 1]
            a_vals += [r, r, r, -r]
            ns, na = ns + 2, na + 2
        self.S = scipy.sparse.csr_matrix((s_vals, (s_rows, s_cols)), shape=(2 * n, ns))
        self.A = scipy.sparse.csr_matrix((a_vals, (a_rows, a_cols)), shape=(2 * n, na))
        self.x_c = np.tile([0.5 * self.W, 0.0], n)

    def reflect(self, x):
        """The mirror image of the state x (2N,)."""
        pos = np.reshape(x, (-1, 2))
        out = np.column_stack([self.W - pos[self.sigma, 0], pos[self.sigma, 1]])
        return out.ravel()

    def asymmetry(self, x):
        """max_a |M(x_a) - x_sigma(a)| (0 for a symmetric state), units of R."""
        d = np.reshape(self.reflect(x) - np.asarray(x, float), (-1, 2))
        return float(np.max(np.hypot(d[:, 0], d[:, 1])))

    def to_z(self, x):
        return self.S.T @ (np.asarray(x, float) - self.x_c)

    def to_x(self, z):
        return self.x_c + self.S @ z

    def anti_block(self, packing, z, eps):
        """A^T H A at the symmetric state x(z)."""
        return (self.A.T @ packing.jacobian(self.to_x(z), eps) @ self.A).tocsr()

    def anti_index(self, packing, z, eps):
        """Negative eigenvalues of A^T H A below the zero-mode floor."""
        h = packing.hessian(self.to_x(z), eps)
        block = self.anti_block(packing, z, eps)
        return MatrixFactor(block, packing.floor(h)).n_negative

    def anti_gradient(self, packing, fd_step=1e-7, fd_step_p=1e-7):
        """(grad_z, d/deps) of w^T (A^T H A) w at fixed w (module docstring), central differences."""
        def gradient(z, eps, w):
            x = self.to_x(z)
            u = self.A @ w
            h = fd_step / max(float(np.max(np.abs(u))), 1e-300)
            gx = (packing.jacobian(x + h * u, eps) @ u - packing.jacobian(x - h * u, eps) @ u) / (2 * h)
            gp = float(u @ (packing.jacobian(x, eps + fd_step_p) @ u
                            - packing.jacobian(x, eps - fd_step_p) @ u)) / (2 * fd_step_p)
            return self.S.T @ gx, gp
        return gradient

    def system(self, packing, z0, fd_step=1e-7) -> System:
        """The problem restricted to the symmetric states, in z."""
        def residual(z, eps):
            return self.S.T @ packing.gradient(self.to_x(z), eps)

        def jacobian(z, eps):
            return (self.S.T @ packing.jacobian(self.to_x(z), eps) @ self.S).tocsr()

        def factor(z, eps):
            h = packing.hessian(self.to_x(z), eps)
            return MatrixFactor(jacobian(z, eps), packing.floor(h))

        def norm(g):
            return packing.residual_norm(self.S @ g)

        return System(residual, jacobian, lambda z, eps: self.S.T @ packing.dgrad_deps(
            self.to_x(z), eps), factor=factor, norm=norm,
            weight=packing.weight(self.to_x(z0)), fd_step=fd_step)
