"""One scene's sweep, read topologically: defects, rows, square order and mirror asymmetry at
every recorded step. Pure functions of a finished :class:`sim.sweep_state.SweepState`."""
from __future__ import annotations

import math

import numpy as np

from sim.lattice import lattice_positions, row_length, site_position

from .defects import find_defects
from .order import count_rows, square_belt

#: Mirror asymmetry (units of R) above which a state counts as having lost the x -> W - x symmetry:
#: symmetric states relax to ~1e-10 R (the 1e-6 R jitter relaxes away); a broken one is > 1e-3 R.
ASYMMETRY_THRESHOLD = 1e-4


def mirror_permutation(scene) -> np.ndarray | None:
    """Index map sigma with site(sigma[i]) = mirror of site(i) under x -> W - x, (N,) int; None
    when the vacancies are not mirror symmetric (then the scene has no mirror symmetry)."""
    _, sites = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    index = {(int(k), int(j)): a for a, (k, j) in enumerate(sites)}
    sigma = np.empty(len(sites), dtype=np.int64)
    for a, (k, j) in enumerate(sites):
        mj = row_length(int(k), scene.m, scene.first_row_long) - 1 - int(j)
        b = index.get((int(k), mj))
        if b is None:
            return None
        sigma[a] = b
    return sigma


def mirror_asymmetry(pos_n2, W, sigma) -> float:
    """max_i |M(x_i) - x_sigma(i)| with M(x, y) = (W - x, y), units of R (0 for a mirror-symmetric
    state); nan when sigma is None."""
    if sigma is None:
        return math.nan
    mirrored = np.column_stack([W - pos_n2[:, 0], pos_n2[:, 1]])
    return float(np.max(np.hypot(*(mirrored - pos_n2[sigma]).T)))


def vacancy_positions(scene, H) -> np.ndarray:
    """Centres (V, 2) of the vacancy sites, mapped affinely to height H."""
    out = [site_position(k, j, scene.m, scene.R, scene.first_row_long) for k, j in scene.vacancies]
    a = np.array(out, float).reshape(-1, 2)
    a[:, 1] *= H / scene.H0
    return a


def describe_state(scene, pos_n2, H, sigma=None) -> dict:
    """Topological reading of one relaxed state (JSON-friendly).

    ``dislocations`` lists every matched 5-7 pair with its Burgers vector; ``n_dislocations``
    counts those with b != 0 (the dislocations proper), ``n_pairs57`` all of them: the two pairs
    of a compressed vacancy read b = 0 while the hole is open (the circuit crosses it), and the
    cocircular cells of a square belt give b = 0 Delaunay artefacts.
    ``max_dislocation_separation`` is over all 5-7 pairs (so the bound pair of the open vacancy
    counts); ``max_dislocation_distance_from_vacancy``: the farthest dislocation proper (b != 0)
    from its nearest vacancy site (sites mapped affinely to the current height), units of R.
    """
    d = find_defects(pos_n2, scene.W, H, scene.R)
    dis = [dict(position=[float(v) for v in x.position_2], burgers=[float(v) for v in x.burgers_2],
                b=float(x.b_magnitude), angle_deg=float(math.degrees(x.angle)) if x.b_magnitude else None)
           for x in d.dislocations]
    vac = vacancy_positions(scene, H)
    far = 0.0
    if len(vac):
        for x in dis:
            if x["b"] > 0:
                dv = np.hypot(*(vac - np.array(x["position"])).T)
                far = max(far, float(dv.min()))
    sep = 0.0
    if len(dis) >= 2:
        p = np.array([x["position"] for x in dis])
        sep = float(np.max(np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))))
    return dict(
        n_disclinations=int(len(d.disclination_i)),
        n_fivefold=int(np.sum(d.disclination_q == 1)),
        n_sevenfold=int(np.sum(d.disclination_q == -1)),
        n_pairs57=len(dis),
        n_dislocations=int(sum(1 for x in dis if x["b"] > 0)),
        n_unpaired=int(len(d.unpaired_i)),
        n_boundary_defects=int(len(d.boundary_defect_i)),
        max_dislocation_separation=sep,
        max_dislocation_distance_from_vacancy=far,
        dislocations=dis,
        n_rows=int(count_rows(pos_n2, scene.R)),
        n_square=int(len(square_belt(pos_n2, scene.R))),
        asymmetry=mirror_asymmetry(pos_n2, scene.W, sigma),
    )


def describe_sweep(scene, state) -> list[dict]:
    """Per recorded step: the step record (strain, energy, ...) merged with its topology. Needs
    the sweep to have recorded positions (observable "positions")."""
    sigma = mirror_permutation(scene)
    frames = {f.step: f for f in state.frames if f.pos_n2 is not None}
    out = []
    for s in state.steps:
        row = dict(step=s.step, strain=s.strain, H=s.H, energy=s.energy,
                   piston_force=s.piston_force, is_minimum=s.is_minimum,
                   lowest_eigenvalue=s.lowest_eigenvalue, saddle_escapes=s.saddle_escapes,
                   n_iter=s.n_iter, wall_s=s.wall_s)
        if s.step in frames:
            row.update(describe_state(scene, frames[s.step].pos_n2, s.H, sigma))
        out.append(row)
    return out
