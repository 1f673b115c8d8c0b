"""Critical strains, separated and bracketed.

The paper's "critical strain" mixes events that a precise tool must separate. For one scene:

symmetry_break
    the relaxed state loses the mirror symmetry x -> W - x (asymmetry > ASYMMETRY_THRESHOLD);
    only for mirror-symmetric scenes.
split
    the vacancy's dislocations leave it: a dislocation proper (5-7 pair with b != 0) lies farther
    than ``split_distance`` (default 3 lattice spacings, 6 R) from every vacancy site. (Distances
    between dislocations would not do: the pairs of two vacancies are apart from the start.)
    In a small box the dislocations may cross from the vacancy to the walls within one push; then
    the split is the vanishing (marked ``coincides_with``).
vanish
    the dislocations reach the walls and the vacancy is gone: the number of rows falls below its
    value at the start (the paper's layering transition 19 -> 18), with the energy drop.
instability
    the branch of minima that carries the vacancy ends (saddle-node): relaxing from the last state
    before it, a push lands far away (some particle moves more than ``jump_distance`` = 0.2 R
    beyond the affine map). Earlier jumps (the reconfigurations of a two- or three-point hole) are
    listed as ``reconfigurations``; the instability is the last jump at or before the vanishing
    (or the first jump if nothing vanishes).
    The fold itself is located exactly by continuation (validation.branches), whose check of
    lambda ~ sqrt(eps_c - eps) near it replaces an extrapolation from the sweep's eigenvalues.

Each event is first seen between two recorded steps, then refined by bisection on strain from the
last state before it (each trial pushes that state to the mid strain and relaxes it with the scene's
own minimizer and verification), down to ``resolution`` (default 1e-4 in strain). The bracket
[lo, hi] is returned with the value (lo + hi)/2: the event has not happened at lo and has at hi.
"""
from __future__ import annotations

import math

import numpy as np

from sim.contact import Law
from sim.protocol import blas_threads, relax_verified

from ..vocabulary import DEFAULT_RESOLUTION, EVENTS
from .topology import ASYMMETRY_THRESHOLD, describe_state, mirror_permutation

SPLIT_SPACINGS = 3.0
JUMP_DISTANCE = 0.2


def _event_first_step(rows, event, rows0, split_distance):
    for a in range(1, len(rows)):
        r = rows[a]
        if event == "symmetry_break" and r.get("asymmetry", math.nan) > ASYMMETRY_THRESHOLD:
            return a
        if event == "split" and r.get("max_dislocation_distance_from_vacancy", 0.0) > split_distance:
            return a
        if event == "vanish" and r.get("n_rows", rows0) < rows0:
            return a
    return None


def _predicate(event, scene, H, pos_new, pos_start_scaled, sigma, rows0, split_distance):
    if event == "instability":
        return float(np.max(np.hypot(*(pos_new - pos_start_scaled).T))) > JUMP_DISTANCE * scene.R
    d = describe_state(scene, pos_new, H, sigma)
    if event == "symmetry_break":
        return d["asymmetry"] > ASYMMETRY_THRESHOLD
    if event == "split":
        return d["max_dislocation_distance_from_vacancy"] > split_distance
    if event == "vanish":
        return d["n_rows"] < rows0
    raise ValueError(f"event must be one of {EVENTS}, got {event!r}")


def bisect_event(scene, event, pos_lo, eps_lo, eps_hi, *, rows0, resolution=DEFAULT_RESOLUTION,
                 split_distance=None, law=None):
    """Refine an event known to lie in (eps_lo, eps_hi] starting from the relaxed state ``pos_lo``
    (N, 2) at eps_lo. Returns (lo, hi, n_trials), hi - lo <= resolution."""
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a finite strain > 0, got {resolution!r}")
    with blas_threads(1):
        return _bisect(scene, event, pos_lo, eps_lo, eps_hi, rows0, resolution, split_distance, law)


def _bisect(scene, event, pos_lo, eps_lo, eps_hi, rows0, resolution, split_distance, law):
    law = law or Law.from_scene(scene)
    split_distance = split_distance or SPLIT_SPACINGS * 2 * scene.R
    sigma = mirror_permutation(scene)
    lo, hi = float(eps_lo), float(eps_hi)
    pos = np.array(pos_lo, float)
    trials = 0
    while hi - lo > resolution * (1.0 + 1e-9):  # a bracket of one push at resolution = push: done
        mid = 0.5 * (lo + hi)
        H_lo, H_mid = scene.height(lo), scene.height(mid)
        start = pos.copy()
        start[:, 1] *= H_mid / H_lo  # the affine map: the reference of a jump
        rel, _ = relax_verified(scene, pos if scene.push == "piston" else start, H_mid, law,
                                step=10_000 + trials)
        trials += 1
        if _predicate(event, scene, H_mid, rel.pos_n2, start, sigma, rows0, split_distance):
            hi = mid
        else:
            lo, pos = mid, rel.pos_n2
    return lo, hi, trials


def critical_strains(scene, state, rows, *, resolution=DEFAULT_RESOLUTION, events=EVENTS,
                     split_distance=None, law=None) -> dict:
    """Every event of ``events`` as {"value", "bracket": [lo, hi], "seen_at_step"} or None (the
    fold where the branch of minima ends is located exactly by validation.branches).

    ``state``: the finished sweep (with positions); ``rows``: :func:`describe_sweep` of it.
    """
    law = law or Law.from_scene(scene)
    split_distance = split_distance or SPLIT_SPACINGS * 2 * scene.R
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    rows0 = rows[0]["n_rows"] if rows and "n_rows" in rows[0] else scene.n
    van = _event_first_step(rows, "vanish", rows0, split_distance)
    out = {}
    for ev in events:
        if ev == "symmetry_break" and mirror_permutation(scene) is None:
            out[ev] = None
            continue
        if ev == "instability":
            jumps = []
            for k in range(1, len(rows)):
                pk = frames.get(rows[k]["step"])
                pp = frames.get(rows[k - 1]["step"])
                if pk is None or pp is None:
                    continue
                scaled = pp.copy()
                scaled[:, 1] *= rows[k]["H"] / rows[k - 1]["H"]
                if float(np.max(np.hypot(*(pk - scaled).T))) > JUMP_DISTANCE * scene.R:
                    jumps.append(k)
            upto = [k for k in jumps if van is None or k <= van]
            a = (upto[-1] if upto else None) if van is not None else (jumps[0] if jumps else None)
            out["reconfigurations"] = [rows[k]["strain"] for k in jumps if a is None or k < a]
        else:
            a = _event_first_step(rows, ev, rows0, split_distance)
            if ev == "split" and a is not None and van is not None and a > van:
                a = None  # dislocations far away after the vanishing are new ones, not the split
        if a is None:
            out[ev] = None
            continue
        lo_row, hi_row = rows[a - 1], rows[a]
        lo, hi, n = bisect_event(scene, ev, frames[lo_row["step"]], lo_row["strain"],
                                 hi_row["strain"], rows0=rows0, resolution=resolution,
                                 split_distance=split_distance, law=law)
        out[ev] = {"value": 0.5 * (lo + hi), "bracket": [lo, hi], "seen_at_step": hi_row["step"],
                   "bisection_trials": n}
    if "split" in events and out.get("split") is None and out.get("vanish") is not None:
        # the dislocations reached the walls within one push: the split is the vanishing
        out["split"] = dict(out["vanish"], coincides_with="vanish")
    return out
