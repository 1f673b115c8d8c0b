"""The bifurcation diagram of a symmetric scene: its fully symmetric branch and the tines of every
pitchfork met, as continued branches with their located, classified branch points.

The scene's symmetry group G (sim.symmetry: x-mirror, y-mirror where rows, vacancies and walls
allow, both: D2) fixes the lattice; the energy is G-invariant, so the G-symmetric states form an
exact branch. It is continued from the exactly symmetric start (the unjittered lattice relaxed at
the first push) in G's fixed space (sim.continuation.symmetry), with the negative count and lowest
eigenvalue of every isotypic block of the Hessian monitored at each point; every change is a
located, classified branch point (sim.continuation.bifurcation). From every pitchfork both tines
are continued (sim.continuation.switching) in the fixed space of the symmetries they keep, with
their own blocks monitored, to their terminal fold (small hysteresis loops of contact switchings
passed, as on the symmetric branch), the end of the symmetric branch's strain range, or their
return to the parent branch (their amplitude along the pitchfork's null vector changes sign: they
have met another pitchfork of the parent). Pitchforks on tines are followed the same way, up to
``depth`` switchings from the symmetric branch and only where the branch has Morse index
<= ``max_index`` on one side of the pitchfork (the minima, and the saddles that bound their
basins) and the pitchfork lies within the quasi-static path's strain range (``switch_max``, the
sweep's last push); every other pitchfork is still located and classified.

A branch point where the continuation had to step across a corner (sim.continuation.stepper: a
contact opening or closing turned the tangent within the smallest step) is a non-smooth point;
validation.branches.classify says which contacts switch there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.continuation import march, newton_fixed
from sim.continuation.bifurcation import PITCHFORK, branch_points, spectra_of
from sim.continuation.stepper import continue_branch
from sim.continuation.switching import predicted_ratio, tine_start
from sim.continuation.symmetry import Group, Symmetric
from sim.lattice import lattice_positions
from sim.minimizers.minimize import relax

#: the symmetric branch and the tines are followed through up to this many folds, each a window of
#: points apart at most (a contact switching makes a pair of folds 1e-5 apart in strain: a tiny
#: hysteresis loop after which the branch goes on, stable again)
MAX_FOLDS = 8
FOLD_WINDOW = 12
#: ... and, for the tines, while the strain stays within FOLD_RETREAT of the fold (a loop of many
#: small steps: one-point m = 32's subcritical tines turn back stable 3e-4 below their fold after
#: 16 points)
FOLD_RETREAT = 1e-3
#: the largest first step of a tine along the null vector (R; the vector is a unit vector over
#: all 2N coordinates)
TINE_AMPLITUDE = 0.05
#: branches of the diagram at most (the symmetric branch and its tines)
MAX_BRANCHES = 24


@dataclass(frozen=True, eq=False)
class Continued:
    """One continued branch of the diagram: its symmetry ``sym`` and restricted ``system``, the
    sim Branch, its located Bifurcations, the (branch, point) of the pitchfork it leaves (None for
    the symmetric branch), the tine's sign and its first point's measured (p - p*) / a^2."""

    sym: Symmetric
    system: object
    branch: object
    located: tuple
    parent: tuple | None
    sign: int | None
    ratio: float | None

    def state(self, point):
        """The full state (2N,) of one of its points."""
        return self.sym.to_x(point.x, point.p)


@dataclass(frozen=True, eq=False)
class Diagram:
    """The symmetric branch (first) and the tines, in the order continued."""

    group: Group
    branches: tuple

    @property
    def symmetric(self) -> Continued:
        return self.branches[0]

    def primary(self):
        """The first pitchfork of the symmetric branch (a Bifurcation) or None."""
        return next((b for b in self.symmetric.located if b.kind == PITCHFORK), None)


def spectra_for(packing):
    """``sym`` -> the stepper's spectra for a branch in ``sym``: the blocks' (count, lowest); a
    branch without symmetry (the full problem) counts by its factor and finds its lowest
    eigenvalue by inverse iteration warm-started from the previous point's mode."""
    def make(sym):
        if sym.group.generators:
            return spectra_of(sym)
        last = {}

        def trivial(x, p, fac):
            lam, v = packing.lowest_eigenvalue(x, p, v0=last.get("v"))
            last["v"] = v
            return fac.n_negative, float(lam)
        return spectra_of(sym, trivial)
    return make


def floor_of(packing):
    """The zero-mode floor of the packing's Hessian at (x, eps)."""
    return lambda x, p: packing.floor(packing.hessian(x, p))


def symmetric_start(scene, packing, group, eps0, tol):
    """The exactly G-symmetric relaxed state at strain eps0 from the unjittered lattice, relaxed by
    the scene's Newton, projected on G's fixed space and corrected there. Returns (sym, system,
    z0)."""
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    H = packing.height(eps0)
    start = pos.copy()
    start[:, 1] *= H / scene.H0
    rel = relax(start, scene.W, H, packing.law, method="newton", tol_abs=1e-10, skin=scene.skin)
    x0 = rel.pos_n2.ravel()
    sym = Symmetric(packing.system(x0), group, floor_of(packing))
    system = sym.system()
    z0, _, _ = newton_fixed(system, sym.to_z(x0, eps0), eps0, tol=tol)
    return sym, system, z0


def _options(tol, ds, p_min, p_max):
    return dict(ds=ds, p_min=p_min, p_max=p_max, max_folds=MAX_FOLDS, steps_after_fold=3,
                fold_window=FOLD_WINDOW, fold_retreat=FOLD_RETREAT, tol=tol)


def _amplitude(bif):
    """The monitor of a tine: its amplitude v . (x - x*) along the pitchfork's null vector."""
    v, x_star = bif.null_vector, bif.x
    return lambda sym: {"amplitude": lambda z, p, fac: float(v @ (sym.to_x(z, p) - x_star))}


def _follow(parent: Continued, bif, k, sign, spectra, opts):
    """The tine of sign ``sign`` from the pitchfork ``bif`` (point k of ``parent``'s located)."""
    ts = tine_start(parent.sym, bif, sign, ds=opts["ds"], a_max=TINE_AMPLITUDE, tol=opts["tol"],
                    spectra=spectra, monitors=_amplitude(bif))
    br = march(ts.system, ts.point, spectra=spectra(ts.sym), monitors=_amplitude(bif)(ts.sym),
               stop_on=("amplitude",), corner_direction=ts.sym.S.T @ bif.null_vector, **opts)
    located = tuple(branch_points(ts.sym, ts.system, br, tol=opts["tol"]))
    return Continued(ts.sym, ts.system, br, located, None, sign, ts.ratio), k


def diagram(scene, packing, group, *, eps0, strain_max, ds, tol, switch_max=None, depth=2,
            max_index=1, max_branches=MAX_BRANCHES) -> Diagram:
    """The diagram of ``scene`` (module docstring): the symmetric branch from eps0 to its
    terminal fold or strain_max, then breadth first the tines of its pitchforks at strains up to
    ``switch_max`` (default: all), each within the symmetric branch's strain range or up to
    switch_max, whichever is larger.
    Signature: the scene, its packing and group, the strain range and step, then the three limits
    of branch switching (switch_max, depth, max_index) and the cap on branches, each a keyword
    with a default the report's study sets."""
    spectra = spectra_for(packing)
    sym, system, z0 = symmetric_start(scene, packing, group, eps0, tol)
    # stable among the symmetric states (its own restricted problem's count), as the minimizer
    # riding it sees it: its small loops are passed as before the blocks were monitored
    # (its window in points only, as before the tines: with FOLD_RETREAT too, one-point m = 20's
    # symmetric branch would pass its 8.786 / 8.725 % fold pair and end at 10.96 %)
    br = continue_branch(system, z0, eps0, spectra=spectra(sym), index=lambda pt: pt.n_negative,
                         **(_options(tol, ds, -math.inf, strain_max) | {"fold_retreat": None}))
    first = Continued(sym, system, br, tuple(branch_points(sym, system, br, tol=tol)), None,
                      None, None)
    out = [first]
    p_hi = max([p.p for p in br.points] + ([] if switch_max is None else [switch_max]))
    opts = _options(tol, ds, eps0, min(p_hi, strain_max))
    queue = [(0, 0)]  # (branch index, depth)
    while queue:
        b, level = queue.pop(0)
        if level >= depth:
            continue
        for k, bif in enumerate(out[b].located):
            if not followed(bif, switch_max, max_index):
                continue
            for sign in (1, -1):
                if len(out) >= max_branches:
                    return Diagram(group, tuple(out))
                try:
                    tine, _ = _follow(out[b], bif, k, sign, spectra, opts)
                except RuntimeError:
                    continue  # no tine point found: the pitchfork stays located, unswitched
                out.append(Continued(tine.sym, tine.system, tine.branch, tine.located, (b, k),
                                     sign, tine.ratio))
                queue.append((len(out) - 1, level + 1))
    return Diagram(group, tuple(out))


def followed(bif, switch_max, max_index) -> bool:
    """Whether the tines of the located point ``bif`` are followed: a pitchfork at a strain up
    to ``switch_max`` (None: any) where its branch has Morse index <= ``max_index`` on one
    side."""
    return (bif.kind == PITCHFORK and min(bif.morse_index) <= max_index
            and (switch_max is None or bif.p <= switch_max))


def measured_ratios(dia: Diagram, b, k) -> tuple:
    """The tines' measured (p - p*) / a^2 of the pitchfork (branch b, point k)."""
    return tuple(c.ratio for c in dia.branches if c.parent == (b, k))


def agrees(bif, ratios) -> bool | None:
    """Whether the tines go where the normal form says: (p - p*) / a^2 of the sign of -c3 / c1
    at the first point of every tine (None: no tine or no prediction)."""
    pred = predicted_ratio(bif)
    if not ratios or not math.isfinite(pred) or pred == 0.0:
        return None
    return all(np.sign(r) == np.sign(pred) for r in ratios)
