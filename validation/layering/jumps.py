"""A branch of minima of the box followed in strain: a state pushed to another strain and relaxed
(:func:`relax_at`), the end of its branch bisected on the jump (:func:`bisect_jump`: some particle
moves more than JUMP_DISTANCE beyond the affine map) and located by pseudo-arclength continuation
(:func:`continued_fold`: a fold, or a branch point where the Hessian's index changes). The
layering studies (hysteresis, failure_site, split_glide, rigidity) stand on these.

Units: strains are fractions of H0, lengths R, energies E R^(alpha + 1/2).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.continuation import continue_branch
from sim.contact import Law
from sim.equilibria import Packing
from sim.forcefield import energy_forces_piston
from sim.protocol import relax_verified

from ..branches import RESIDUAL_TOL
from ..vocabulary import DEFAULT_RESOLUTION


#: largest particle move beyond the affine map (R) that is still the same branch
JUMP_DISTANCE = 0.2


def _energy_piston(scene, law, rel, pairs, H):
    return energy_forces_piston(rel.pos_n2, *pairs, scene.W, H, *law.args(),
                                np.empty_like(rel.pos_n2))


def relax_at(scene, pos_n2, eps_from, eps_to, law=None, step=0):
    """The state ``pos_n2`` at strain eps_from pushed affinely to eps_to and relaxed with the
    scene's minimizer and verification: (positions, energy, piston force, is_minimum, move), move
    the largest particle displacement beyond the affine map in units of R."""
    law = law or Law.from_scene(scene)
    H0, H = scene.height(eps_from), scene.height(eps_to)
    start = np.array(pos_n2, float)
    start[:, 1] *= H / H0
    rel, check = relax_verified(scene, start, H, law, step)
    energy, piston = _energy_piston(scene, law, rel, check.pairs, H)
    move = float(np.max(np.hypot(*(rel.pos_n2 - start).T))) / scene.R
    return rel.pos_n2, float(energy), float(piston), check.is_minimum, move


def bisect_jump(scene, pos_n2, eps_keep, eps_lost, *, resolution=DEFAULT_RESOLUTION, law=None):
    """The end of the branch through the state ``pos_n2`` at eps_keep, known to jump (some
    particle moves more than JUMP_DISTANCE R beyond the affine map) on the way to eps_lost,
    either side of eps_keep: bisection on strain, each trial relaxed from the last state that
    stayed. Returns (bracket (lo, hi), positions at the kept end)."""
    law = law or Law.from_scene(scene)
    keep, lost = float(eps_keep), float(eps_lost)
    pos = np.array(pos_n2, float)
    trial = 0
    while abs(lost - keep) > resolution:
        mid = 0.5 * (keep + lost)
        new, _, _, _, move = relax_at(scene, pos, keep, mid, law, step=20_000 + trial)
        trial += 1
        if move <= JUMP_DISTANCE:
            keep, pos = mid, new
        else:
            lost = mid
    return (min(keep, lost), max(keep, lost)), pos


@dataclass(frozen=True, eq=False)
class BranchEnd:
    """Where a continued branch of minima ends: ``kind`` "fold" or "branch point", its strain,
    error and residual force (see :func:`continued_fold`), the state there x (2N,) and the mode
    the packing leaves along (2N,), unit: the fold's null vector, or the lowest Hessian
    eigenvector just past the branch point."""

    kind: str
    strain: float
    error: float
    residual: float
    x: np.ndarray
    mode: np.ndarray


def continued_fold(scene, pos_n2, eps0, direction, eps_limit, ds=5e-4):
    """The end of stability of the branch through the verified minimum ``pos_n2`` at eps0,
    followed by pseudo-arclength continuation in the direction of strain ``direction`` (+1
    loading, -1 unloading) up to eps_limit: (:class:`BranchEnd`, how it ended). A fold is located
    (error: its last Newton correction); a branch point (the Hessian's index changes without a
    fold: the branch goes on as a saddle, a symmetry breaking) is given as the midpoint of the two
    continuation points around it (error: half their distance, residual: the larger of theirs).
    None with the reason when the continuation stopped before either (a contact switching can
    end it)."""
    packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
    x0 = np.ascontiguousarray(pos_n2, float).ravel()
    system = packing.system(x0)
    lo, hi = (eps0, eps_limit) if direction > 0 else (eps_limit, eps0)
    try:
        br = continue_branch(system, x0, eps0, ds=ds, direction=direction, p_min=lo, p_max=hi,
                             max_folds=1, tol=RESIDUAL_TOL, max_steps=200,
                             stop_at_branch_point=True)
    except RuntimeError as exc:  # the start is not an equilibrium to the residual tolerance
        return None, f"continuation did not start: {exc}"
    fold = next((f for f in br.folds if f is not None), None)
    if fold is not None:
        v = np.asarray(fold.null_vector, float)
        return BranchEnd("fold", float(fold.p), float(fold.error), float(fold.residual),
                         np.asarray(fold.x, float), v / np.linalg.norm(v)), "fold"
    index = [(i, j) for name, i, j in br.crossings if name == "index"]
    if index:
        a, b = br.points[index[0][0]], br.points[index[0][1]]
        _, v = packing.lowest_eigenvalue(b.x, b.p)
        return (BranchEnd("branch point", 0.5 * (a.p + b.p), 0.5 * abs(b.p - a.p),
                          max(a.residual, b.residual), np.asarray(a.x, float),
                          None if v is None else v / np.linalg.norm(v)),
                f"branch point (index {a.n_negative} -> {b.n_negative})")
    return None, br.stop_reason
