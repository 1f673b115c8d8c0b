"""Every equilibrium branch the quasi-static path of a scene runs on, and its special points.

The protocol's path (sim.protocol, verified minima) is a chain of stable segments, each ending in
a fold (the branch of minima ends and the protocol jumps, however little) or in a branch point
(the mirror-symmetric state turned into a saddle and the minimum check left it). From a verified
minimum of the protocol the branch is continued (sim.continuation on sim.equilibria) until it
folds, where the fold is located exactly, or meets a branch point; then the continuation starts
again from the protocol's first minimum beyond that strain (:func:`stable_path`). ``folds`` lists
the folds met, ``fold_stable`` is the last one at or before the push after which the packing has
fewer rows than at the start (the vanishing of the vacancy, validation.analysis.critical's eps_vanish).

The scene's jitter breaks the mirror symmetry of the start only: the energy is mirror symmetric, so
the symmetric branch is an exact branch of equilibria and its loss of stability is a true
pitchfork. For a mirror-symmetric scene the symmetric branch is continued from the exactly
symmetric start (no jitter) inside the mirror-invariant subspace (sim.equilibria.Mirror), to its
own fold (``fold_symmetric``); the ``pitchfork`` is where the lowest eigenvalue of its
antisymmetric Hessian block crosses zero, located by the same minimally augmented system.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from sim.continuation import continue_branch, corrector, newton_fixed, point_at
from sim.equilibria import Mirror, Packing, mirror_partner
from sim.lattice import lattice_positions
from sim.minimizers.minimize import relax
from sim.singular import locate_singular, refine_zero
from sim.protocol import blas_threads, energy_drops, run

from .branch_records import (BranchPoint, BranchRecord, Branches, FoldScaling,  # noqa: F401
                             Mechanism, SpecialPoint, UncheckedRun)
from .analysis.order import count_rows
from .analysis.topology import ASYMMETRY_THRESHOLD

#: the strain range continuation may explore (fractions)
STRAIN_LIMITS = (0.0, 0.9)
#: default arclength step (weighted norm, ~ sqrt(2) x the strain increment where the packing
#: deforms affinely) and the residual tolerance (largest force, E R)
DEFAULT_STEP = 0.004
RESIDUAL_TOL = 1e-11


def check_strain_range(lo, hi):
    """0 < lo < hi < 0.9 (ValueError naming the parameter)."""
    a, b = STRAIN_LIMITS
    for name, v in (("strain_start", lo), ("strain_max", hi)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and a < v < b):
            raise ValueError(f"{name} must be a strain in ({a}, {b}), got {v!r}")
    if not lo < hi:
        raise ValueError(f"strain_max must exceed strain_start = {lo}, got {hi!r}")


def _special(packing, sp, to_x=lambda x: x) -> SpecialPoint:
    energy, piston = packing.energy_piston(to_x(sp.x), sp.p)
    return SpecialPoint(sp.kind, float(sp.p), float(sp.error), float(energy), float(sp.residual),
                        float(piston), bool(sp.converged))


def _records(packing, branch, to_x, index, eigenvalues):
    """BranchPoints of a continued branch: energy and piston force at each point, the Morse index
    ``index(point)``, the lowest Hessian eigenvalue when asked for (warm-started)."""
    out, v = [], None
    for pt in branch.points:
        x = to_x(pt.x)
        energy, piston = packing.energy_piston(x, pt.p)
        lam = None
        if eigenvalues:
            lam, v = packing.lowest_eigenvalue(x, pt.p, v0=v)
            lam = float(lam)
        out.append(BranchPoint(float(pt.p), float(energy), float(piston), lam, index(pt)))
    return tuple(out)


def _sweep_steps(scene, state):
    """The recorded steps with positions, their positions, and the index of the first step whose
    packing has fewer rows than at the start (the vacancy has vanished), or None."""
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    steps = [s for s in state.steps if s.step in frames]
    rows0 = count_rows(frames[steps[0].step], scene.R)
    vanish = next((k for k in range(len(steps)) if count_rows(frames[steps[k].step], scene.R)
                   < rows0), None)
    return steps, frames, vanish


def stable_path(scene, packing, state, *, ds=DEFAULT_STEP, strain_max=None, eigenvalues=True):
    """The quasi-static path of the sweep ``state`` as a chain of continued branches: from a
    verified minimum of the protocol, continue until the branch folds (or loses stability at a
    branch point, where the protocol left a saddle), then start again from the protocol's first
    minimum beyond that strain; a jump of the protocol of any size is found this way. Returns
    (branch records, folds, fold_stable, its eigenvalue scaling or None). fold_stable is the fold between the last minimum before the vanishing and
    the push after it, from the chain or, where the chain missed it, by continuation from that
    last minimum."""
    steps, frames, vanish = _sweep_steps(scene, state)
    p_end = steps[-1].strain if strain_max is None else min(steps[-1].strain, strain_max)
    records, found = [], []  # found: (SpecialPoint, the located point, its system)
    k = 0
    while k < len(steps) - 1 and steps[k].strain < p_end:
        x0 = frames[steps[k].step].ravel()
        sysm = packing.system(x0)
        br = continue_branch(sysm, x0, steps[k].strain, ds=ds, p_max=p_end, max_folds=1,
                             steps_after_fold=3, tol=RESIDUAL_TOL, stop_at_branch_point=True)
        located = tuple(_special(packing, f) for f in br.folds if f is not None)
        records.append(BranchRecord(_records(packing, br, lambda x: x, lambda pt: pt.n_negative,
                                             eigenvalues), False, located, br.stop_reason))
        if located:
            end = located[0].value
            found.append((located[0], br.folds[0], sysm))
        elif br.stop_reason.startswith("p left"):
            break  # the branch reaches the end of the sweep
        else:  # a branch point, or the corrector gave up (a contact change): start again
            end = max(p.p for p in br.points)
        nxt = next((j for j in range(k + 1, len(steps)) if steps[j].strain > end), None)
        if nxt is None:
            break
        k = nxt
    fold_stable = scaling = None
    if vanish is not None and vanish > 0:
        lo, hi = steps[vanish - 1].strain, steps[vanish].strain
        hit = [f for f in found if lo < f[0].value <= hi]
        if not hit:  # the chain missed the vanishing fold: continue from the last minimum before
            x0 = frames[steps[vanish - 1].step].ravel()
            sysm = packing.system(x0)
            br = continue_branch(sysm, x0, lo, ds=ds / 8, p_max=hi + scene.strain_step,
                                 max_folds=1, tol=RESIDUAL_TOL)
            hit = [(_special(packing, f), f, sysm) for f in br.folds[:1] if f is not None]
            found = sorted(found + hit, key=lambda f: f[0].value)
            records.append(BranchRecord(  # drawn with the others: the fold lies on it
                _records(packing, br, lambda x: x, lambda pt: pt.n_negative, eigenvalues), False,
                tuple(h[0] for h in hit), br.stop_reason))
        if hit:
            fold_stable = hit[-1][0]
            if eigenvalues:
                scaling = fold_scaling(packing, hit[-1][2], hit[-1][1])
    return tuple(records), tuple(f[0] for f in found), fold_stable, scaling


def scene_mirror(scene) -> Mirror:
    """The mirror x -> W - x of the scene's lattice; ValueError naming ``symmetric`` when its
    vacancies break the symmetry (no symmetric branch then)."""
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    sigma = mirror_partner(pos, scene.W)
    if sigma is None:
        raise ValueError(f"symmetric: scene {scene.name!r} has no mirror symmetry x -> W - x "
                         f"(vacancies {list(scene.vacancies)}); its symmetric branch does not exist")
    return Mirror(sigma, scene.W)


def symmetric_start(scene, packing, eps0):
    """The exactly mirror-symmetric relaxed state at strain eps0 from the unjittered lattice:
    relaxed by the scene's own Newton, projected on the symmetric subspace and corrected there.
    Returns (mirror, z0) or raises ValueError when the scene has no mirror symmetry."""
    mirror = scene_mirror(scene)
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    H = packing.height(eps0)
    start = pos.copy()
    start[:, 1] *= H / scene.H0
    rel = relax(start, scene.W, H, packing.law, method="newton", tol_abs=1e-10, skin=scene.skin)
    z0 = mirror.to_z(rel.pos_n2.ravel())
    z0, _, _ = newton_fixed(mirror.system(packing, z0), z0, eps0, tol=RESIDUAL_TOL)
    return mirror, z0


def _anti_lowest(mirror, packing, z, eps):
    """The lowest eigenpair of the antisymmetric block (dense: the block is small)."""
    lam, vec = np.linalg.eigh(mirror.anti_block(packing, z, eps).toarray())
    return float(lam[0]), vec[:, 0]


def _locate_pitchfork(packing, mirror, sysm, a, b):
    """The pitchfork between the symmetric-branch points a (antisymmetric block positive definite)
    and b (not): the zero of the block's lowest eigenvalue refined on the branch (regula falsi),
    then located by the minimally augmented system from there; kept only if it lands between a
    and b (else the refined point, its error the last change of the strain)."""
    ds = math.sqrt(sysm.weight * float((b.x - a.x) @ (b.x - a.x)) + (b.p - a.p) ** 2)
    ref, change = refine_zero(sysm, a, ds, lambda pt: _anti_lowest(mirror, packing, pt.x, pt.p)[0],
                              tol=RESIDUAL_TOL, value_tol=1e-12)
    start = ref or a
    sp = locate_singular(sysm, start.x, start.p, _anti_lowest(mirror, packing, start.x, start.p)[1],
                         matrix=lambda z, e: mirror.anti_block(packing, z, e),
                         gradient=mirror.anti_gradient(packing), kind="pitchfork",
                         tol_res=RESIDUAL_TOL, max_step=ds)
    lo, hi = min(a.p, b.p), max(a.p, b.p)
    if (sp.converged and lo - 1e-12 <= sp.p <= hi + 1e-12) or ref is None:
        return sp
    return replace(sp, p=ref.p, x=ref.x, residual=ref.residual, error=change, converged=False)


#: the symmetric branch is followed through up to this many folds, each a window of points
#: apart at most (a contact switching makes a pair of folds 1e-5 apart in strain: a tiny
#: hysteresis loop after which the branch goes on, stable again)
SYMMETRIC_MAX_FOLDS = 8
FOLD_WINDOW = 12


def branch_end(branch):
    """Index into branch.folds of the fold where the branch of minima really ends: the first fold
    after which the branch does not turn forward again at a later fold to become stable (index
    0) again; a fold pair that does is a small hysteresis loop, passed by a quasi-static path with a
    tiny jump. None if the branch has no such fold."""
    pts = branch.points
    flips = [k for k in range(1, len(pts)) if (pts[k].t_p < 0.0) != (pts[k - 1].t_p < 0.0)]
    flips = flips[:len(branch.folds)]
    j = 0
    while j < len(flips):
        back = j + 1 < len(flips) and pts[flips[j + 1]].t_p > 0.0 \
            and pts[flips[j + 1]].n_negative == 0
        if not back:
            return j if branch.folds[j] is not None else None
        j += 2
    return None


def symmetric_branch(scene, packing, *, ds=DEFAULT_STEP, strain_start=None, strain_max=0.6,
                     eigenvalues=True):
    """The mirror-symmetric branch from the exactly symmetric start to its fold, with its
    pitchfork. Returns (record, pitchfork, fold_symmetric)."""
    eps0 = scene.strain_step if strain_start is None else strain_start
    check_strain_range(eps0, strain_max)
    mirror, z0 = symmetric_start(scene, packing, eps0)
    sysm = mirror.system(packing, z0)
    anti = {}

    def monitor(z, eps, fac):
        k = mirror.anti_index(packing, z, eps)
        anti[eps] = (k, fac.n_negative)
        return 0.5 - k  # > 0 while the antisymmetric block is positive definite

    br = continue_branch(sysm, z0, eps0, ds=ds, p_max=strain_max, max_folds=SYMMETRIC_MAX_FOLDS,
                         steps_after_fold=3, fold_window=FOLD_WINDOW, tol=RESIDUAL_TOL,
                         monitors={"anti": monitor})
    pitchfork = None
    for name, i, j in br.crossings:
        if name == "anti" and br.points[i].monitors["anti"] > 0:
            sp = _locate_pitchfork(packing, mirror, sysm, br.points[i], br.points[j])
            pitchfork = _special(packing, sp, mirror.to_x)
            break
    end = branch_end(br)
    fold = _special(packing, br.folds[end], mirror.to_x) if end is not None else None

    def index(pt):
        k, n_s = anti[pt.p]
        return None if n_s is None else k + n_s
    rec = BranchRecord(_records(packing, br, mirror.to_x, index, eigenvalues), True,
                       tuple(_special(packing, f, mirror.to_x) for f in br.folds if f is not None),
                       br.stop_reason)
    return rec, pitchfork, fold, mirror, br


#: arclengths (weighted norm, sim.continuation) from a fold at which its stable side is sampled
SCALING_ARCLENGTHS = tuple(float(s) for s in np.geomspace(1e-3, 1e-6, 7))


def fold_scaling(packing, system, fold, arclengths=SCALING_ARCLENGTHS) -> FoldScaling | None:
    """Near a fold lambda_min ~ sqrt(eps_c - eps). The branch is sampled on both sides of the
    located fold (x_f, eps_c) along its null vector v: the pseudo-arclength corrector with tangent
    (v, 0) from x_f + s v (regular at the fold, where Newton at fixed strain is not), s from
    ``arclengths``; on the stable side (Hessian positive definite) log lambda_min is fitted against
    log(eps_c - eps) by least squares. Returns the :class:`FoldScaling` or None (fewer than 4
    points)."""
    t_x = fold.null_vector / (math.sqrt(system.weight) * np.linalg.norm(fold.null_vector))
    best = None
    for sign in (1.0, -1.0):
        d_ok, lam, v = [], [], None
        for s in arclengths:
            x, p, _, ok = corrector(system, fold.x + sign * s * t_x, fold.p, sign * t_x, 0.0,
                                    tol=RESIDUAL_TOL, max_iter=20)
            if not ok or not fold.p - p > 0 or packing.factor(x, p).n_negative != 0:
                continue
            l, v = packing.lowest_eigenvalue(x, p, v0=v)
            if l > 0:
                d_ok.append(float(fold.p - p))
                lam.append(float(l))
        if best is None or len(d_ok) > len(best[0]):
            best = (d_ok, lam)
    d_ok, lam = best
    if len(d_ok) < 4:
        return None
    (slope, _), cov = np.polyfit(np.log(d_ok), np.log(lam), 1, cov=True)
    return FoldScaling(float(slope), float(math.sqrt(cov[0, 0])), len(d_ok), tuple(d_ok),
                       tuple(lam))


def sweep_for_branches(scene, after=3):
    """The scene's quasi-static sweep with positions recorded, stopped ``after`` steps after the
    rows first fell below their starting count."""
    from .analysis.scene import rows_stop_rule
    sc = scene.replace(observables=tuple(sorted(set(scene.observables) | {"positions"})),
                       stop="strain_max")
    return sc, run(sc, should_stop=rows_stop_rule(sc, after))


def scene_branches(scene, *, ds=DEFAULT_STEP, strain_max=0.6, symmetric=None,
                   eigenvalues=True) -> Branches:
    """The special points and branches of ``scene`` (module docstring). ``symmetric``: also the
    symmetric branch (default: when the scene is mirror symmetric; True for a scene without the
    symmetry is refused). ``ds``: the continuation step (> 0)."""
    if not (isinstance(ds, (int, float)) and math.isfinite(ds) and ds > 0):
        raise ValueError(f"ds (continuation step) must be finite and > 0, got {ds!r}")
    check_strain_range(scene.strain_step, strain_max)
    if symmetric is None:
        pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R,
                                   scene.first_row_long)
        symmetric = mirror_partner(pos, scene.W) is not None
    elif symmetric:
        scene_mirror(scene)  # refused here, before any work, when there is no mirror
    t0 = time.perf_counter()
    with blas_threads(1):
        packing = Packing.from_scene(scene, force_tol=RESIDUAL_TOL)
        sc, state = sweep_for_branches(scene)
        records, folds, fold_stable, scaling = stable_path(
            sc, packing, state, ds=ds, strain_max=strain_max, eigenvalues=eigenvalues)
        steps, _, vanish = _sweep_steps(sc, state)
        pushes = (steps[vanish - 1].strain, steps[vanish].strain) if vanish else None
        pitchfork = fold_sym = None
        if symmetric:
            rec, pitchfork, fold_sym, _, _ = symmetric_branch(scene, packing, ds=ds,
                                                              strain_max=strain_max,
                                                              eigenvalues=eigenvalues)
            records = records + (rec,)
    return Branches(scene.name, scene.m, scene.seed, fold_stable, pitchfork, fold_sym, folds,
                    records, scaling, pushes, time.perf_counter() - t0)


def unchecked_symmetric_run(scene, minimizer="newton", strain_max=0.2,
                            **overrides) -> UncheckedRun:
    """The mechanism test of the saddle branch: the scene's protocol from the exactly symmetric
    start (jitter 0) relaxed by ``minimizer`` *without* the minimum check (verify off), as the
    peers and the paper relax. Returns the :class:`UncheckedRun` (its scene ``scene``'s). A minimizer that stays
    on the symmetric branch past the pitchfork ends there at the branch's fold (fold_symmetric)."""
    mirror = scene_mirror(scene)
    check_strain_range(scene.strain_step, strain_max)
    sc = scene.replace(jitter=0.0, verify=False, minimizer=minimizer, observables=("positions",),
                       stop="after_drop", stop_after=1, strain_max=strain_max, **overrides)
    state = run(sc)
    frames = {f.step: f.pos_n2 for f in state.frames}
    steps = [(s.strain, s.energy, mirror.asymmetry(frames[s.step].ravel())) for s in state.steps]
    thr = ASYMMETRY_THRESHOLD
    left = next(((a[0], b[0]) for a, b in zip(steps, steps[1:]) if b[2] > thr >= a[2]), None)
    drops = energy_drops([s[0] for s in steps], [s[1] for s in steps])
    return UncheckedRun(minimizer, left, (drops[0][0], drops[0][1]) if drops else None,
                        tuple(steps), scene.to_dict())


def mechanism(paper_value, record: Branches, push=None, rel_tol=None) -> Mechanism:
    """Which special point of ``record`` produces the paper's ``paper_value``
    (a strain): every fold of the path, fold_stable, the pitchfork, fold_symmetric and, with the
    paper's ``push`` (its strain resolution, e.g. 0.01), the first push after each of them (a
    protocol of pushes records an event at the first push beyond it). Returns the nearest as a
    :class:`Mechanism` (``explains``: within rel_tol, default the claims' 10 %)."""
    from .vocabulary import ABOUT_RTOL
    rel_tol = ABOUT_RTOL if rel_tol is None else rel_tol
    cands = {}
    for key in ("fold_stable", "pitchfork", "fold_symmetric"):
        if record.point(key) is not None:
            cands[key] = record.point(key).value
    for k, f in enumerate(record.folds):
        cands.setdefault(f"fold {k + 1} of the path", f.value)
    if push:
        for key, v in list(cands.items()):
            cands[f"first {100 * push:g} % push after {key}"] = push * math.floor(v / push + 1.0)
    if not cands:
        return Mechanism(None, None, None, False, {})
    best = min(cands, key=lambda k: abs(cands[k] - paper_value))
    dist = abs(cands[best] - paper_value) / abs(paper_value)
    return Mechanism(best, cands[best], dist, bool(dist <= rel_tol), cands)
