"""eps_split read closely: the vacancy's dislocations glide away steadily, and the split strain is
where that glide crosses a distance threshold.

validation.analysis.critical calls the vacancy split when a dislocation (b != 0) lies more than
``split_distance`` (3 lattice spacings) from every vacancy site. Along the protocol's path this
module records that distance at every push (with the largest particle move beyond the affine
map, so that a jump would show), bisects the split for several thresholds (1 to 4 spacings, each
as validation.analysis.critical does), and relaxes the state of a larger push's grid directly at strains
between the small-push split and the vanishing, to compare with the small-push states there:
two different minima at one strain would make the split depend on the push; the same minimum
says that a push of 1 % only steps over the split, whose event is then read at the vanishing.

Distances in R (a spacing is 2 R), strains as fractions.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.contact import Law
from sim.protocol import blas_threads
from sim.scene import named_scene
from sim.version import code_version

from ..branches import sweep_for_branches
from ..analysis.critical import critical_strains
from .jumps import JUMP_DISTANCE, relax_at
from ..vocabulary import DEFAULT_RESOLUTION
from ..record import Record, write_json
from ..analysis.topology import describe_state, describe_sweep

THRESHOLDS = (1.0, 2.0, 3.0, 4.0)


@dataclass(frozen=True)
class GlideStep(Record):
    """One push of the path: strain, the farthest dislocation's distance from the vacancy (R; 0
    when none is read), the number of dislocations (b != 0), the largest particle move beyond the
    affine map from the previous push (R) and the rows."""

    strain: float
    distance: float
    n_dislocations: int
    move: float
    n_rows: int


@dataclass(frozen=True)
class StateMatch(Record):
    """The state relaxed at ``strain`` from the coarse grid's last state (at ``start``) against
    the small-push path's state relaxed there: their largest particle distance (R), energy
    difference (coarse - fine), both verified minima, and the dislocation distances."""

    strain: float
    start: float
    max_distance: float
    energy_difference: float
    both_minima: bool
    distance_fine: float
    distance_coarse: float


@dataclass(frozen=True)
class SplitGlide(Record):
    """The path's glide steps, eps_split per threshold (spacings -> (lo, hi) bracket, or None),
    the thresholds not crossed before the vanishing (``at_vanish``: their split is read at the
    vanishing, as validation.analysis.critical does), eps_vanish's bracket, and the state matches between
    the split and the vanishing."""

    NESTED = {"steps": ("tuple", GlideStep), "matches": ("tuple", StateMatch)}
    KEYED = {"thresholds": float}
    TUPLES = ("at_vanish", "vanish")
    DERIVED = ("onset",)

    name: str
    m: int
    n: int
    steps: tuple
    thresholds: dict
    at_vanish: tuple
    vanish: tuple
    matches: tuple

    @property
    def onset(self) -> float | None:
        """The first strain at which a dislocation is read farther than one spacing from the
        vacancy (the pair has left the hole's ring), or None."""
        return next((s.strain for s in self.steps if s.distance > 2.0), None)


def threshold_crossing(strains, distances, threshold):
    """The first strain whose distance exceeds ``threshold``, and the one before it: (before,
    after), or None when never exceeded (a pure reading of a recorded path).

    >>> threshold_crossing([0.01, 0.02, 0.03], [1.0, 3.0, 5.0], 2.5)
    (0.01, 0.02)
    """
    for i in range(1, len(strains)):
        if distances[i] > threshold:
            return (strains[i - 1], strains[i])
    return None


def split_glide(scene, *, thresholds=THRESHOLDS, coarse_step=0.01, n_matches=5,
                resolution=DEFAULT_RESOLUTION) -> SplitGlide:
    """The :class:`SplitGlide` of ``scene`` (module docstring). ``coarse_step``: the larger push
    whose grid state (the last multiple of it below the small-push split at 3 spacings) is
    relaxed directly at ``n_matches`` strains between that split and the vanishing."""
    with blas_threads(1):
        sc, state = sweep_for_branches(scene, after=1)
        law = Law.from_scene(sc)
        rows = describe_sweep(sc, state)
        frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
        steps, prev = [], None
        for r in rows:
            p = frames[r["step"]]
            move = 0.0
            if prev is not None:
                scaled = prev[1].copy()
                scaled[:, 1] *= r["H"] / prev[0]["H"]
                move = float(np.max(np.hypot(*(p - scaled).T))) / sc.R
            steps.append(GlideStep(float(r["strain"]), float(r["max_dislocation_distance_from_vacancy"]),
                                   int(r["n_dislocations"]), move, int(r["n_rows"])))
            prev = (r, p)
        found, at_vanish = {}, []
        van = None
        for k in thresholds:
            crit = critical_strains(sc, state, rows, resolution=resolution,
                                    events=("split", "vanish"), split_distance=2.0 * k * sc.R)
            sp = crit.get("split")
            found[float(k)] = None if sp is None else tuple(sp["bracket"])
            if sp is not None and sp.get("coincides_with"):
                at_vanish.append(float(k))
            van = tuple(crit["vanish"]["bracket"]) if crit.get("vanish") else van
        matches = []
        sp3 = found.get(3.0)
        if sp3 is not None and van is not None:
            start = np.floor(sp3[0] / coarse_step + 1e-9) * coarse_step
            by_strain = {round(s.strain, 12): i for i, s in enumerate(steps)}
            i0 = by_strain.get(round(start, 12))
            if i0 is not None:
                p0 = frames[rows[i0]["step"]]
                for e in np.linspace(sp3[1], van[0], n_matches):
                    i = max(j for j, s in enumerate(steps) if s.strain <= e + 1e-12)
                    pf, uf, _, minf, _ = relax_at(sc, frames[rows[i]["step"]], steps[i].strain, e, law)
                    pc, uc, _, minc, _ = relax_at(sc, p0, start, e, law)
                    H = sc.height(e)
                    df = describe_state(sc, pf, H)["max_dislocation_distance_from_vacancy"]
                    dc = describe_state(sc, pc, H)["max_dislocation_distance_from_vacancy"]
                    matches.append(StateMatch(float(e), float(start),
                                              float(np.max(np.hypot(*(pf - pc).T))),
                                              float(uc - uf), bool(minf and minc), float(df), float(dc)))
    return SplitGlide(sc.name, sc.m, sc.n, tuple(steps), found, tuple(at_vanish), van,
                      tuple(matches))


def glide_is_steady(sg: SplitGlide) -> bool:
    """No push between the onset of the glide and the vanishing moves a particle by more than
    JUMP_DISTANCE: the dislocations glide through minima that follow the load."""
    if sg.onset is None or sg.vanish is None:
        return False
    return all(s.move <= JUMP_DISTANCE for s in sg.steps if sg.onset <= s.strain <= sg.vanish[0])


#: the study: the size series' m = 20 and 40
STUDY_SIZES = (20, 40)
RESULT_FILE = "split-glide.json"


@dataclass(frozen=True)
class SplitGlideStudy(Record):
    """``split-glide.json``: the one-point vacancy's :class:`SplitGlide` per size, the code
    version."""

    NESTED = {"results": ("tuple", SplitGlide)}

    code_version: str
    results: tuple


def write_split_glide(folder, sizes=STUDY_SIZES) -> tuple:
    """``folder/split-glide.json``: the one-point vacancy's :class:`SplitGlide` at each size
    (n = m - 1, seed 0), with the code version (atomic write)."""
    out = tuple(split_glide(named_scene("one-point", m=m)) for m in sizes)
    write_json(Path(folder) / RESULT_FILE, SplitGlideStudy(code_version(), out))
    return out
