"""The mechanism test of the saddle branch: a minimizer's protocol from the exactly symmetric start
without the minimum check, as the peers and the paper relax, and where it leaves the mirror
symmetry."""
from __future__ import annotations

import numpy as np

from sim.lattice import lattice_positions
from sim.protocol import energy_drops, run
from sim.symmetry import X_MIRROR, involution, mirror_partner

from ..analysis.topology import ASYMMETRY_THRESHOLD
from .records import UncheckedRun
from .scene import check_strain_range


def scene_mirror(scene):
    """The x-mirror x -> W - x of the scene's lattice (a sim.continuation.symmetry.Involution);
    ValueError naming ``symmetric`` when its vacancies break it."""
    pos, _ = lattice_positions(scene.m, scene.n, scene.vacancies, scene.R, scene.first_row_long)
    sigma = mirror_partner(pos, scene.W)
    if sigma is None:
        raise ValueError(f"symmetric: scene {scene.name!r} has no mirror symmetry x -> W - x "
                         f"(vacancies {list(scene.vacancies)}); its symmetric branch does not exist")
    return involution(X_MIRROR, sigma, True, False, scene.W, scene.H0)


def asymmetry(mirror, pos_n2) -> float:
    """max_a |M(x)_a - x_a| of the positions (N, 2) under the x-mirror (0 when symmetric), R."""
    x = np.ravel(pos_n2)
    d = np.reshape(mirror.apply(x, 0.0) - x, (-1, 2))
    return float(np.max(np.hypot(d[:, 0], d[:, 1])))


def unchecked_symmetric_run(scene, minimizer="newton", strain_max=0.2,
                            **overrides) -> UncheckedRun:
    """The scene's protocol from the exactly symmetric start (jitter 0) relaxed by ``minimizer``
    *without* the minimum check (verify off). Returns the :class:`UncheckedRun` (its scene
    ``scene``'s). A minimizer that stays on the symmetric branch past the pitchfork ends there at
    the branch's fold (fold_symmetric)."""
    mirror = scene_mirror(scene)
    check_strain_range(scene.strain_step, strain_max)
    sc = scene.replace(jitter=0.0, verify=False, minimizer=minimizer, observables=("positions",),
                       stop="after_drop", stop_after=1, strain_max=strain_max, **overrides)
    state = run(sc)
    frames = {f.step: f.pos_n2 for f in state.frames}
    steps = tuple((s.strain, s.energy, asymmetry(mirror, frames[s.step])) for s in state.steps)
    thr = ASYMMETRY_THRESHOLD
    left = next(((a[0], b[0]) for a, b in zip(steps, steps[1:]) if b[2] > thr >= a[2]), None)
    drops = energy_drops([s[0] for s in steps], [s[1] for s in steps])
    return UncheckedRun(minimizer, left, (drops[0][0], drops[0][1]) if drops else None, steps,
                        scene.to_dict())
