"""Is a state that a relaxation accepted an equilibrium? The checks of an unchecked run.

The paper's steepest descent stops when the largest force has fallen to tau times its value at
the start of the relaxation, and nothing checks what it stopped at (``Scene.verify = false``).
A relative stop can accept three kinds of state: a minimum (up to its residual), a saddle (an
unstable equilibrium the descent slowed down at), or no equilibrium at all: past a saddle-node
fold the branch of minima has ended, the force is small but nowhere zero (the fold's "ghost"),
the descent crawls through that bottleneck, and a stop at tau f_max0 above the smallest force
there accepts a state that is still moving. For every accepted state this module records

- ``antisymmetry``: the norm of the mirror-odd part of the displacement,
  ||u_odd||_2 with u_odd_i = (x_i - M x_sigma(i)) / 2, M(x, y) = (W - x, y) and sigma the mirror
  permutation of the sites (R; 0 for a mirror-symmetric state; NaN for a scene without the mirror
  symmetry), and its largest particle value;
- the lowest Hessian eigenvalue and the Morse index: the number of eigenvalues below the
  zero-mode floor :func:`sim.protocol.zero_mode_floor` taken at the state's own residual force
  (curvatures the residual cannot resolve count as zero modes), from the inertia of an LDL^T
  factorization (Sylvester's law), not from a few eigenvalues;
- the minimum Newton reaches from it (:func:`sim.protocol.relax_verified` with Newton, the minimum
  check and the saddle escape, tol_abs 1e-9): its energy, how far it lies (the largest particle
  displacement) and its rows;
- the Newton step from it, d = (H - floor I)^-1 F (its largest particle length): how far the
  nearest stationary point lies to first order;
- a verdict (:func:`verdict`): "minimum", "saddle" or "not an equilibrium".

Only computed when asked: :func:`check_sweep` of a finished sweep that recorded positions, or
``python -m validation.paper.accepted SCENE.toml`` (runs the scene with positions, checks every state,
prints a table or writes JSON with ``--out``).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from sim.contact import Law
from sim.linalg.factor import hessian, lowest_mode
from sim.neighbours import cell_list_pairs
from sim.forcefield import energy_forces, fmax
from sim.protocol import relax_verified, run, zero_mode_floor
from sim.scene_file import load_scene_toml
from sim.store.files import atomic_write_text, json_safe

from ..analysis.critical import JUMP_DISTANCE
from ..analysis.order import count_rows
from ..analysis.topology import mirror_permutation
from ..record import Record

#: Newton's minimum farther than this from the accepted state (largest particle displacement,
#: units of R) means the state was on no branch of minima: the jump of validation.analysis.critical's
#: instability (a push that lands this far from the affine map has left its branch).
GHOST_DISTANCE = JUMP_DISTANCE
VERDICTS = ("minimum", "saddle", "not an equilibrium")


def verdict(morse_index: int, newton_step: float, newton_distance: float,
            ghost_distance: float = GHOST_DISTANCE) -> str:
    """What an accepted state is. "not an equilibrium" when no stationary point lies within
    ``ghost_distance`` of it: its Newton step (the distance to the nearest stationary point, to
    first order) is longer, or, with no unstable direction, the minimum Newton reaches from it
    lies farther (a descent that slowed down without an equilibrium nearby: the ghost of a
    fold). Else "saddle" with ``morse_index`` >= 1 unstable directions, and "minimum" without.

    >>> verdict(0, 1e-6, 1e-6), verdict(1, 1e-6, 1.5), verdict(0, 1e-6, 1.5), verdict(2, 3.0, 1.5)
    ('minimum', 'saddle', 'not an equilibrium', 'not an equilibrium')
    """
    if not newton_step <= ghost_distance:
        return "not an equilibrium"
    if morse_index >= 1:
        return "saddle"
    if not newton_distance <= ghost_distance:
        return "not an equilibrium"
    return "minimum"


def morse_count(eigenvalues, floor: float) -> int:
    """The Morse index from eigenvalues: how many lie below ``floor`` (<= 0; those above it are
    zero modes). The particle check gets the same number from an inertia (:func:`morse_index`).

    >>> morse_count([-1.0, -1e-12, 2.0], -1e-9)
    1
    """
    return int(np.sum(np.asarray(eigenvalues, float) < floor))


def antisymmetry(pos_n2, W, sigma) -> tuple[float, float]:
    """(||u_odd||_2, max_i |u_odd_i|) of the mirror-odd part of the displacement (module
    docstring), units of R; (nan, nan) when ``sigma`` is None (no mirror symmetry)."""
    if sigma is None:
        return math.nan, math.nan
    mirrored = np.column_stack([W - pos_n2[sigma, 0], pos_n2[sigma, 1]])
    odd = 0.5 * (pos_n2 - mirrored)
    per = np.hypot(odd[:, 0], odd[:, 1])
    return float(np.sqrt(np.sum(per ** 2))), float(per.max())


def morse_index(hess, floor: float) -> int:
    """The number of eigenvalues of ``hess`` (a :class:`sim.linalg.factor.Hessian`) below ``floor`` < 0:
    the negative pivots of the LDL^T factorization of H - floor I (Sylvester's law of inertia);
    -1 if that matrix is exactly singular."""
    return int(hess.factor(shift=-floor, inertia=True).n_negative)


def newton_step(hess, forces, floor: float) -> float:
    """The largest particle length of the Newton step (H - floor I)^-1 F from a state with forces
    ``forces`` (N, 2) (floor <= 0: the zero modes' shift); inf if that matrix is singular."""
    try:
        d = hess.factor(shift=-floor, inertia=True).solve(np.ravel(forces)).reshape(-1, 2)
    except RuntimeError:
        return math.inf
    return float(np.max(np.hypot(d[:, 0], d[:, 1])))


def lowest_eigenvalue(hess) -> float:
    """The lowest eigenvalue of ``hess`` (a :class:`sim.linalg.factor.Hessian`), by inverse iteration
    on the smallest Levenberg shift that makes it positive definite; nan if none does."""
    fac, shift = hess.factor_shifted()
    if fac is None:
        return math.nan
    return float(lowest_mode(fac, shift=shift)[0])


@dataclass(frozen=True)
class AcceptedState(Record):
    """The checks of one accepted state (units R = E = 1): step, strain, energy, fmax (its residual
    max force), antisymmetry and antisymmetry_max (R), lowest_eigenvalue, morse_index,
    zero_mode_floor (the eigenvalue below which a direction counts as unstable), newton_step (R,
    to the nearest stationary point to first order), rows; Newton's minimum from it:
    newton_energy, newton_distance (largest particle displacement, R), newton_rows,
    newton_is_minimum (certified); and the :func:`verdict`."""

    step: int
    strain: float
    energy: float
    fmax: float
    antisymmetry: float
    antisymmetry_max: float
    lowest_eigenvalue: float
    morse_index: int
    zero_mode_floor: float
    newton_step: float
    rows: int
    newton_energy: float
    newton_distance: float
    newton_rows: int
    newton_is_minimum: bool | None
    verdict: str


def newton_scene(scene):
    """The scene whose relaxation finds the minimum an accepted state belongs to: Newton to
    tol_abs 1e-9 (the suite's default), every state checked, saddles left."""
    return scene.replace(minimizer="newton", tol_abs=1e-9, tol_rel=None, verify=True,
                         sd_order="index", fire_through=None, allow_unconverged=True,
                         max_iter=200000)


def check_state(scene, pos_n2, H, step=0, strain=None, law=None, sigma=None) -> AcceptedState:
    """The :class:`AcceptedState` of the state ``pos_n2`` (N, 2) at piston height H."""
    law = law or Law.from_scene(scene)
    strain = (scene.H0 - H) / scene.H0 if strain is None else strain
    i_p, j_p = cell_list_pairs(pos_n2, scene.W, H, 2.0 * scene.R + scene.skin_length)
    f = np.zeros_like(pos_n2)
    e = energy_forces(pos_n2, i_p, j_p, scene.W, H, *law.args(), f)
    fm = float(fmax(f))
    hess = hessian(pos_n2, i_p, j_p, scene.W, H, *law.args())
    diag = float(np.max(np.abs(hess.vals))) if hess.vals.size else 1.0
    floor = zero_mode_floor(diag, fm, scene.R)
    a2, amax = antisymmetry(pos_n2, scene.W, sigma)
    rel, chk = relax_verified(newton_scene(scene), pos_n2, H, law, step)
    dist = float(np.max(np.hypot(*(rel.pos_n2 - pos_n2).T)))
    mi = morse_index(hess, floor)
    step_len = newton_step(hess, f, floor)
    return AcceptedState(
        step=int(step), strain=float(strain), energy=float(e), fmax=fm, antisymmetry=a2,
        antisymmetry_max=amax, lowest_eigenvalue=lowest_eigenvalue(hess), morse_index=mi,
        zero_mode_floor=float(floor), newton_step=step_len, rows=count_rows(pos_n2, scene.R),
        newton_energy=float(rel.energy), newton_distance=dist,
        newton_rows=count_rows(rel.pos_n2, scene.R), newton_is_minimum=chk.is_minimum,
        verdict=verdict(mi, step_len, dist))


def check_sweep(scene, state) -> tuple[AcceptedState, ...]:
    """The :class:`AcceptedState` of every recorded state of a finished sweep of ``scene`` (it
    must have recorded positions: observable "positions")."""
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    if not frames:
        raise ValueError("check_sweep needs the sweep's positions: run the scene with the "
                         "observable \"positions\"")
    law = Law.from_scene(scene)
    sigma = mirror_permutation(scene)
    return tuple(check_state(scene, frames[s.step], s.H, s.step, s.strain, law, sigma)
                 for s in state.steps if s.step in frames)


def _table(rows) -> str:
    head = (f"{'strain %':>8s} {'fmax':>9s} {'|u_odd|':>9s} {'lambda_min':>11s} {'Morse':>5s} "
            f"{'step R':>8s} {'rows':>4s} {'Newton dU':>10s} {'moved R':>8s} {'rows':>4s}  verdict")
    out = [head]
    for r in rows:
        out.append(f"{100 * r.strain:8.3f} {r.fmax:9.2e} {r.antisymmetry:9.2e} "
                   f"{r.lowest_eigenvalue:11.3e} {r.morse_index:5d} {r.newton_step:8.3g} {r.rows:4d} "
                   f"{r.energy - r.newton_energy:10.3e} {r.newton_distance:8.3g} "
                   f"{r.newton_rows:4d}  {r.verdict}")
    return "\n".join(out)


def main(argv=None) -> int:
    """``python -m validation.paper.accepted SCENE.toml [--out FILE.json]``: run the scene (positions
    recorded), check every accepted state, print the table (and write the JSON)."""
    p = argparse.ArgumentParser(prog="python -m validation.paper.accepted",
                                description="check every state an unchecked run accepts")
    p.add_argument("scene_file", metavar="SCENE.toml")
    p.add_argument("--out", default=None, help="write the checks as JSON here")
    args = p.parse_args(argv)
    try:
        scene = load_scene_toml(args.scene_file)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    sc = scene.replace(observables=tuple(sorted(set(scene.observables) | {"positions"})))
    state = run(sc)
    rows = check_sweep(sc, state)
    print(_table(rows))
    if args.out:
        atomic_write_text(args.out, json.dumps(json_safe(
            {"scene": sc.to_dict(), "scene_key": sc.key(),
             "states": [r.to_json() for r in rows]}), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
