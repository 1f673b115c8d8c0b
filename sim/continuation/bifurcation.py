"""The branch points of a branch continued in the fixed space of a symmetry group
(:class:`.symmetry.Symmetric`): detected from the spectra of the Hessian's isotypic blocks,
located by the minimally augmented system, classified, and the pitchforks' normal forms.

Along the branch every block's count of negative eigenvalues is monitored (the stepper's
``spectra``). A change of the trivial block's count where p turns back is a fold (located by the
stepper); one where p does not turn is a symmetry-keeping branch point ("branch point"); a change
in the block of a non-trivial character chi is a symmetry-breaking pitchfork, breaking the
elements g with chi(g) = -1. A pitchfork is located as the zero of the crossing eigenvalue of its
block: first refined on the branch (regula falsi), then by the minimally augmented system with the
block as test matrix, kept where it lands between its two bracketing points.

Normal form of a pitchfork (Lyapunov-Schmidt on the energy, v the unit null vector in chi's
component, the branch at parameter p* + mu): the reduced equation is g(a, mu) = c1 mu a + c3 a^3
with c1 = d lambda / dp along the branch (lambda the crossing eigenvalue, by the bordering lemma
grad (w^T B w) . (z', 1), z' the branch's tangent) and

    c3 = U_vvvv / 6 - q . H_s^-1 q / 2,    q = S^T T(v, v, .),

T the third derivative of the energy (T(v, v, .) = d/da J(x + a v) v), U_vvvv = v^T d^2/da^2 J(x +
a v) v (both by central differences) and H_s the restricted Jacobian (the coupling of v v to the
symmetric modes; U_vvv = 0 and U_vw = 0 by symmetry). The tines satisfy mu = -(c3 / c1) a^2; they
lie where the branch is unstable in the block (supercritical) when c3 > 0, where it is stable
(subcritical) when c3 < 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import morse_index
from .singular import Special, locate_singular, refine_zero
from .spectrum import block_summary, lowest_pairs
from .symmetry import Group, Symmetric, broken, subgroup_kept

FOLD, PITCHFORK, OTHER = "fold", "pitchfork", "branch point"
SUPERCRITICAL, SUBCRITICAL = "supercritical", "subcritical"


@dataclass(frozen=True, eq=False)
class Bifurcation:
    """A located branch point of a branch: ``kind`` (fold, pitchfork, branch point), the located
    point ``special`` (in the branch's restricted coordinates), the full state ``x`` and unit null
    vector ``null_vector`` (full coordinates), the ``character`` of the block that turned
    singular (the trivial one for a fold), the names of the ``broken`` elements, the group
    ``kept`` by the branches it starts (None for a fold), the Morse index (before, after) along
    the branch, the bracketing point indices, and for a pitchfork the normal form's ``slope`` c1,
    ``cubic`` c3 and the ``criticality`` they give (None otherwise)."""

    kind: str
    special: Special
    x: np.ndarray
    null_vector: np.ndarray
    character: tuple
    broken: tuple
    kept: Group | None
    morse_index: tuple
    bracket: tuple
    slope: float | None = None
    cubic: float | None = None
    criticality: str | None = None

    @property
    def p(self) -> float:
        return self.special.p


def spectra_of(sym: Symmetric, trivial_summary=None):
    """The stepper's ``spectra`` for a branch in ``sym``: {character: (negative count below the
    floor, lowest eigenvalue)} of every block, the trivial one (the restricted Jacobian) first;
    ``trivial_summary(x, p, factor)``, when given, gives the trivial block's pair (e.g. from the
    factor's inertia and an inverse iteration of a large full problem)."""
    trivial = sym.group.characters[0]
    last = {}  # block -> (lowest, vector) at the previous point: the large blocks' warm start

    def summary(chi, matrix, floor):
        guess, v0 = last.get(chi, (0.0, None))
        n, lam, v = block_summary(matrix, floor, guess, v0, with_vector=True)
        last[chi] = (lam, v)
        return n, lam

    def spectra(z, p, fac):
        x = sym.to_x(z, p)
        jac = sym.full.jacobian(x, p) if trivial_summary is None or sym.blocks else None
        floor = sym.floor(x, p)
        if trivial_summary is not None:
            out = {trivial: trivial_summary(x, p, fac)}
        elif getattr(fac, "eigenvalues", None) is not None:  # the restricted Jacobian's, dense
            out = {trivial: (fac.n_negative, float(fac.eigenvalues[0]))}
        else:
            out = {trivial: summary(trivial, (sym.S.T @ jac @ sym.S).tocsr(), floor)}
        for chi in sym.blocks:
            out[chi] = summary(chi, sym.block(chi, z, p, jac), floor)
        return out
    return spectra


def _distance(system, a, b):
    return math.sqrt(system.weight * float((b.x - a.x) @ (b.x - a.x)) + (b.p - a.p) ** 2)


def _count(pt, chi):
    return pt.spectra[chi][0] if chi in pt.spectra else pt.n_negative


def locate_crossing(sym: Symmetric, system, chi, a, b, *, tol=1e-10, kind=PITCHFORK) -> Special:
    """The singular point of the block ``chi`` between the branch points a and b (``system`` the
    restricted problem, a and b Points continued with :func:`spectra_of`, or without spectra for
    the trivial block, counted by their factors): the crossing eigenvalue (the k-th lowest, k the
    smaller count) refined on the branch, then located by the minimally augmented system; kept if
    it lands between a and b, else the refined point (its error the last change of p, not
    converged)."""
    k = min(_count(a, chi), _count(b, chi))
    trivial = chi == sym.group.characters[0]
    matrix = ((lambda z, p: system.jacobian(z, p)) if trivial else
              (lambda z, p: sym.block(chi, z, p)))

    def pair(pt):
        lam, vec = lowest_pairs(matrix(pt.x, pt.p), k + 1, pt.spectra.get(chi, (0, 0.0))[1])
        return float(lam[k]), vec[:, k]
    ds = _distance(system, a, b)
    ref, change = refine_zero(system, a, ds, lambda pt: pair(pt)[0], tol=tol, value_tol=1e-12)
    start = ref or a
    sp = locate_singular(system, start.x, start.p, pair(start)[1],
                         matrix=None if trivial else matrix,
                         gradient=None if trivial else sym.block_gradient(chi), kind=kind,
                         tol_res=tol, max_step=ds)
    lo, hi = min(a.p, b.p), max(a.p, b.p)
    if (sp.converged and lo - 1e-12 <= sp.p <= hi + 1e-12) or ref is None:
        return sp
    return Special(kind, ref.p, ref.x, ref.residual, change, math.nan, sp.null_vector,
                   sp.transversality, sp.n_iter, False, sp.history + (("refined", change),))


def normal_form(sym: Symmetric, system, chi, sp: Special, fd_step=1e-4):
    """(c1, c3) of the pitchfork ``sp`` of block ``chi`` (module docstring); ``fd_step``: the
    largest displacement of a coordinate in the central differences along v."""
    full, a = sym.full, sym.blocks[chi]
    w = sp.null_vector / np.linalg.norm(sp.null_vector)
    gx, gp = sym.block_gradient(chi)(sp.x, sp.p, w)
    fac = system.factorize(sp.x, sp.p)
    zdot = -fac.solve(system.dfdp(sp.x, sp.p))
    c1 = float(gx @ zdot + gp)
    x, p = sym.to_x(sp.x, sp.p), sp.p
    v = a @ w
    h = fd_step / max(float(np.max(np.abs(v))), 1e-300)
    jp, j0, jm = full.jv(x + h * v, p, v), full.jv(x, p, v), full.jv(x - h * v, p, v)
    u4 = float(v @ (jp - 2.0 * j0 + jm)) / (h * h)
    q = sym.S.T @ ((jp - jm) / (2.0 * h))
    c3 = u4 / 6.0 - 0.5 * float(q @ fac.solve(q))
    return c1, c3


def criticality(c1, c3, rtol=1e-9) -> str | None:
    """"supercritical" for c3 > 0, "subcritical" for c3 < 0 (None when c3 vanishes to
    ``rtol`` of |c1| or is not finite)."""
    if not (math.isfinite(c3) and math.isfinite(c1)) or abs(c3) <= rtol * max(abs(c1), 1e-300):
        return None
    return SUPERCRITICAL if c3 > 0 else SUBCRITICAL


def _fold_pairs(branch):
    """The (i - 1, i) point pairs across which t_p changes sign, in order (one per located
    fold)."""
    pts = branch.points
    return [(i - 1, i) for i in range(1, len(pts)) if (pts[i].t_p < 0.0) != (pts[i - 1].t_p < 0.0)]


def _unit(v):
    return v / np.linalg.norm(v)


def branch_points(sym: Symmetric, system, branch, *, tol=1e-10) -> list:
    """Every branch point of ``branch`` (continued in ``sym`` with :func:`spectra_of`, ``system``
    its restricted problem) as :class:`Bifurcation` records in the order of the branch: its
    located folds, and each change of a block's count located and classified (module
    docstring)."""
    pts, group = branch.points, sym.group
    trivial = group.characters[0]
    out = []
    pairs = _fold_pairs(branch)
    for (i, j), f in zip(pairs, branch.folds):
        if f is None:
            continue
        out.append(Bifurcation(FOLD, f, sym.to_x(f.x, f.p), _unit(sym.S @ f.null_vector),
                               trivial, (), None, (morse_index(pts[i]), morse_index(pts[j])),
                               (i, j)))
    near_fold = {(i + d, j + d) for i, j in pairs for d in (-1, 0, 1)}
    for name, i, j in branch.crossings:
        if isinstance(name, tuple) and name[0] == "spectrum":
            chi = name[1]
        elif name == "index" and not pts[i].spectra:
            chi = trivial  # a branch without blocks: its factor's count changed
        else:
            continue
        if chi == trivial and (i, j) in near_fold:
            continue  # the fold itself (the count may change a point before or after the turn)
        kind = OTHER if chi == trivial else PITCHFORK
        sp = locate_crossing(sym, system, chi, pts[i], pts[j], tol=tol, kind=kind)
        basis = sym.S if chi == trivial else sym.blocks[chi]
        index = (morse_index(pts[i]), morse_index(pts[j]))
        if kind == OTHER:
            out.append(Bifurcation(kind, sp, sym.to_x(sp.x, sp.p), _unit(basis @ sp.null_vector),
                                   chi, (), group, index, (i, j)))
            continue
        c1, c3 = normal_form(sym, system, chi, sp)
        out.append(Bifurcation(kind, sp, sym.to_x(sp.x, sp.p), _unit(basis @ sp.null_vector),
                               chi, broken(group, chi), subgroup_kept(group, chi), index, (i, j),
                               c1, c3, criticality(c1, c3)))
    return sorted(out, key=lambda b: (b.bracket, b.p))
