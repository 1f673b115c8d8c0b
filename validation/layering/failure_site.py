"""Where a packing fails first: the site of its first rearrangement under loading.

The loading path (the scene's protocol, verified minima) is followed to its first jump (some
particle moves more than JUMP_DISTANCE R beyond the affine map between two pushes: a branch of
minima ended, or the push left it before its end). The jump is bisected to 1e-4 (each trial
relaxed from the last state that did not jump) and the branch of the kept state continued to its
end (validation.layering.jumps.continued_fold), passing small folds whose probe moves no particle by
JUMP_DISTANCE, until the end state relaxed PROBE beyond it jumps (where the continuation stops
short, the bisected bracket stands): the end's mode v (the fold's null vector, or the unstable
eigenvector past a branch point) says where the packing first gives way; the jump's displacement
field d (the relaxed state after the jump minus the affinely pushed state before it) says what
moved. For each field, per particle the weight w_i = |v_i|^2 / sum |v|^2 (|d_i|^2 / sum |d|^2),
and its share in the regions of the box:

- ``corners``: within CORNER_DEPTH of a side wall and of the floor or the piston;
- ``side walls``: within WALL_DEPTH (two rows of particles, 4 R) of x = 0 or x = W, not a corner;
- ``floor``, ``piston``: within WALL_DEPTH of y = 0 or y = H, not a corner;
- ``vacancy``: within VACANCY_RADIUS of a vacancy site (mapped affinely), not the above;
- ``bulk``: the rest.

Each share is compared with the region's share of the particles (``area`` = its fraction of N):
a share far above it says the mode lives there. ``participation`` = 1 / (N sum w_i^2) (1: every
particle alike; 1/N: one particle). Lengths in R.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.contact import Law
from sim.protocol import blas_threads
from sim.scene import named_scene
from sim.version import code_version

from .hysteresis import loading_path
from .jumps import JUMP_DISTANCE, bisect_jump, continued_fold, relax_at
from ..vocabulary import DEFAULT_RESOLUTION
from ..record import Record, write_json
from ..analysis.topology import vacancy_positions
from ..analysis.order import count_rows

#: the end of the branch is looked for up to this strain past the push that jumped; the jump is
#: probed by relaxing the end state PROBE past it
FOLD_WINDOW = 2e-3
PROBE = 1e-5
REGIONS = ("corners", "side walls", "floor", "piston", "vacancy", "bulk")
WALL_DEPTH = 4.0
CORNER_DEPTH = 6.0
VACANCY_RADIUS = 6.0


def region_of(pos_n2, W, H, vacancies_v2=(), R=1.0) -> np.ndarray:
    """Region index (N,) into REGIONS of each particle (module docstring)."""
    pos = np.asarray(pos_n2, float)
    x, y = pos[:, 0], pos[:, 1]
    side = np.minimum(x, W - x)
    vert = np.minimum(y, H - y)
    reg = np.full(len(pos), REGIONS.index("bulk"), dtype=np.int64)
    vac = np.asarray(vacancies_v2, float).reshape(-1, 2)
    if len(vac):
        dv = np.min(np.hypot(x[:, None] - vac[None, :, 0], y[:, None] - vac[None, :, 1]), axis=1)
        reg[dv <= VACANCY_RADIUS * R] = REGIONS.index("vacancy")
    reg[y <= WALL_DEPTH * R] = REGIONS.index("floor")
    reg[H - y <= WALL_DEPTH * R] = REGIONS.index("piston")
    reg[side <= WALL_DEPTH * R] = REGIONS.index("side walls")
    reg[(side <= CORNER_DEPTH * R) & (vert <= CORNER_DEPTH * R)] = REGIONS.index("corners")
    return reg


@dataclass(frozen=True)
class FieldSite(Record):
    """Where a per-particle field (a mode or a displacement) lives: the share of its weight in
    each region (dict region -> share), each region's share of the particles, the participation
    ratio, the weighted centroid (x, y) and the particle of largest weight (index, x, y)."""

    TUPLES = ("centroid", "peak")
    DERIVED = ("dominant",)

    shares: dict
    areas: dict
    participation: float
    centroid: tuple
    peak: tuple

    @property
    def dominant(self) -> str:
        """The region whose share most exceeds its share of the particles (largest ratio)."""
        return max(self.shares, key=lambda r: self.shares[r] / self.areas[r] if self.areas[r] else 0)


def field_site(field_n2, pos_n2, region_n) -> FieldSite:
    """The :class:`FieldSite` of the per-particle vectors ``field_n2`` (N, 2)."""
    f = np.asarray(field_n2, float).reshape(-1, 2)
    w = np.sum(f * f, axis=1)
    w = w / w.sum()
    n = len(w)
    shares, areas = {}, {}
    for k, name in enumerate(REGIONS):
        sel = region_n == k
        shares[name] = float(w[sel].sum())
        areas[name] = float(sel.sum()) / n
    pos = np.asarray(pos_n2, float)
    i = int(np.argmax(w))
    return FieldSite(shares, areas, float(1.0 / (n * np.sum(w * w))),
                     (float(w @ pos[:, 0]), float(w @ pos[:, 1])),
                     (i, float(pos[i, 0]), float(pos[i, 1])))


@dataclass(frozen=True)
class FailureSite(Record):
    """The first rearrangement of one scene: the strain bracket of the first jump ((end, end +
    PROBE) where the branch end was located, else the bisected one), the branch end (kind,
    strain, or None), the sites of its mode and of the jump's
    displacement, the largest particle move of the jump (R), the rows before and after, and the
    snapshot (positions before, mode and displacement per particle) for the figures."""

    TUPLES = ("bracket", "rows", "vacancies", "pos", "mode_n2", "jump_n2")
    NESTED = {"mode": FieldSite, "jump": FieldSite}

    name: str
    m: int
    n: int
    W: float
    H: float
    bracket: tuple
    end_kind: str | None
    end_strain: float | None
    mode: FieldSite | None
    jump: FieldSite
    max_move: float
    rows: tuple
    vacancies: tuple
    pos: tuple
    mode_n2: tuple | None
    jump_n2: tuple
    wall_s: float


#: decimals of the snapshot arrays (positions, mode, displacement) kept in the record
SNAPSHOT_DECIMALS = 6


def _snapshot(a_n2):
    return tuple(map(tuple, np.round(np.asarray(a_n2, float), SNAPSHOT_DECIMALS).tolist()))


def _first_large_fold(scene, pos_n2, eps0, eps_limit, law, max_segments=8):
    """From the minimum ``pos_n2`` at eps0, the first branch end (validation.layering.jumps.
    continued_fold) from which a relaxation PROBE beyond it jumps by more than JUMP_DISTANCE:
    small folds on the way (a contact switching, a few particles settling) are passed, each
    probed state continued again. Returns (BranchEnd, the state the probe reached) or (None,
    None) when a continuation stops short."""
    x, eps = np.asarray(pos_n2, float), float(eps0)
    for _ in range(max_segments):
        end, _ = continued_fold(scene, x, eps, +1, eps_limit)
        if end is None:
            return None, None
        after, _, _, _, move = relax_at(scene, end.x.reshape(-1, 2), end.strain,
                                        end.strain + PROBE, law)
        if move > JUMP_DISTANCE:
            return end, after
        x, eps = after, end.strain + PROBE
    return None, None


def failure_site(scene, *, resolution=DEFAULT_RESOLUTION) -> FailureSite:
    """The :class:`FailureSite` of ``scene`` (module docstring): its first jump under loading."""
    t0 = time.perf_counter()
    with blas_threads(1):
        sc, load, pos = loading_path(scene, after=1)
        law = Law.from_scene(sc)
        first = next((i for i, q in enumerate(load.points) if q.jumped), None)
        if first is None:
            raise ValueError(f"scene {sc.name!r}: no rearrangement up to strain "
                             f"{load.points[-1].strain:.4g}")
        eps_keep, eps_jump = load.points[first - 1].strain, load.points[first].strain
        bracket, keep = bisect_jump(sc, pos[first - 1], eps_keep, eps_jump,
                                    resolution=resolution, law=law)
        end, after = _first_large_fold(sc, keep, bracket[0], eps_jump + FOLD_WINDOW, law)
        if end is not None:
            keep = end.x.reshape(-1, 2)
            bracket = (end.strain, end.strain + PROBE)
        else:  # no end located (a contact switching stopped the continuation): the bisection's
            after, *_ = relax_at(sc, keep, bracket[0], bracket[1], law)
        H = sc.height(bracket[1])
        pushed = keep.copy()
        pushed[:, 1] *= H / sc.height(bracket[0])
        jump = after - pushed
        vac = vacancy_positions(sc, H) if sc.vacancies else np.zeros((0, 2))
        reg = region_of(pushed, sc.W, H, vac, sc.R)
        mode = None if end is None or end.mode is None else end.mode.reshape(-1, 2)
    return FailureSite(sc.name, sc.m, sc.n, sc.W, H, tuple(bracket),
                       None if end is None else end.kind, None if end is None else end.strain,
                       None if mode is None else field_site(mode, pushed, reg),
                       field_site(jump, pushed, reg), float(np.max(np.hypot(*jump.T)) / sc.R),
                       (count_rows(pushed, sc.R), count_rows(after, sc.R)),
                       tuple(map(tuple, vac.tolist())), _snapshot(pushed),
                       None if mode is None else _snapshot(mode), _snapshot(jump),
                       time.perf_counter() - t0)


#: the boxes of the study: (base, m, n): the size series' m = 20, 40 and a wide and a tall box
STUDY = (("perfect", 20, 19), ("one-point", 20, 19), ("perfect", 40, 39), ("one-point", 40, 39),
         ("perfect", 40, 11), ("one-point", 40, 11), ("perfect", 14, 55), ("one-point", 14, 55))
RESULT_FILE = "failure-sites.json"


@dataclass(frozen=True)
class FailureSites(Record):
    """``failure-sites.json``: the sites of the study, the code version and the jump distance."""

    NESTED = {"sites": ("tuple", FailureSite)}

    code_version: str
    sites: tuple
    jump_distance: float


def write_failure_sites(folder, study=STUDY, progress=None) -> tuple:
    """``folder/failure-sites.json``: the :class:`FailureSite` of each (base, m, n) of ``study``
    (seed 0) with the code version (atomic write)."""
    out = []
    for base, m, n in study:
        site = failure_site(named_scene(base, m=m, n=n, strain_max=0.4))
        out.append(site)
        if progress is not None:
            progress(site)
    write_json(Path(folder) / RESULT_FILE, FailureSites(code_version(), tuple(out), JUMP_DISTANCE),
               indent=None)
    return tuple(out)
