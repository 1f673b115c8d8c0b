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

The scene's symmetries (x-mirror, y-mirror, half-turn) and the problems restricted to the states
they fix are in :mod:`sim.symmetry` and :mod:`sim.continuation.symmetry`.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse

from .contact import Law, piston_strain_derivative
from .continuation import System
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
