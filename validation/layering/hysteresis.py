"""Is the vanishing a spinodal? The layering transition n -> n - 1 rows loaded and unloaded.

The loading path (the scene's quasi-static protocol, verified minima) keeps n rows up to the fold
where its branch of minima ends (eps_up, validation.analysis.critical's eps_vanish); the packing then jumps
to a state with n - 1 rows. If the transition is first order, the (n - 1)-row state exists below
eps_up too: unloading it (the piston raised in the protocol's own steps, each state relaxed and
verified a minimum) follows its branch down to the branch's own end eps_down, the first jump of
the unloading path (a fold: some particle moves more than JUMP_DISTANCE beyond the affine map).
Between the two ends both states are minima, and the Maxwell strain eps_M, where they have equal
energy, is where the transition would happen with an infinitesimal barrier; eps_up - eps_down is
the width of the hysteresis loop. The unloading goes on past eps_down, through whatever the
packing jumps to, until it is back on the loading path (n rows, the loading path's energy to
REJOIN_RTOL) or at UNLOAD_FLOOR: where its rows come back (``rows_back``) and where it rejoins
(``rejoin``) are read off the path.

Each end is located twice: bisected on the jump (resolution 1e-4 by default, from the last state
before the jump, as validation.analysis.critical does for the events) and, where the branch allows it, by
pseudo-arclength continuation from that state to the fold (sim.continuation, located by the
minimally augmented system, residual force < 1e-11). eps_M is the first zero of
U_(n-1)(eps) - U_n(eps) met on unloading, U_n the loading path's energy, U_(n-1) that of the
unloading path while it keeps its n - 1 rows (through every branch it passes on the way): on the
protocol's grid the sign change is bracketed, and where both neighbouring grid states lie on one
branch each the zero is refined by Brent's method, each energy that of a state relaxed at eps from
its own branch's grid state (so each stays on its branch).

Units: strains are fractions of H0, energies E R^(alpha + 1/2) (E R^3 for Hertz; the report's
tables say E R^2 for the paper's R = 1), piston forces E R^(alpha - 1/2).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from sim.contact import Law
from sim.protocol import blas_threads
from sim.scene import named_scene
from sim.version import code_version

from ..branches import sweep_for_branches
from ..analysis.order import count_rows
from ..vocabulary import DEFAULT_RESOLUTION
from ..record import Record, read_json, write_json
from .jumps import JUMP_DISTANCE, bisect_jump, continued_fold, relax_at

#: the unloading stops at this strain at the latest (a state that never jumps back)
UNLOAD_FLOOR = 1e-3
#: an unloaded n-row state is back on the loading path when its energy equals the loading path's
#: at the same strain to this relative tolerance (both are minima relaxed to 1e-9 E R)
REJOIN_RTOL = 1e-6


@dataclass(frozen=True)
class PathPoint(Record):
    """One verified state of a loading or unloading path (units: module docstring)."""

    strain: float
    energy: float
    piston_force: float
    n_rows: int
    is_minimum: bool | None
    move: float

    @property
    def jumped(self) -> bool:
        """A particle moved more than JUMP_DISTANCE R beyond the affine map from the previous
        point: this point lies on another branch."""
        return self.move > JUMP_DISTANCE


@dataclass(frozen=True)
class StrainPath(Record):
    """A quasi-static path: ``direction`` "load" (strain rising) or "unload", its start strain and
    its points in the order they were visited."""

    NESTED = {"points": ("tuple", PathPoint)}

    direction: str
    start_strain: float
    points: tuple

    def arrays(self):
        """(strain, energy, piston_force, n_rows) as arrays in visiting order."""
        p = self.points
        return (np.array([q.strain for q in p]), np.array([q.energy for q in p]),
                np.array([q.piston_force for q in p]), np.array([q.n_rows for q in p]))


@dataclass(frozen=True)
class Spinodal(Record):
    """One end of a branch: the bisected bracket [lo, hi] (the state exists at one end, not at the
    other), its midpoint, and the continuation's fold (strain, its error, residual force) or None
    where the continuation did not reach one."""

    TUPLES = ("bracket",)

    bracket: tuple
    value: float
    fold: float | None = None
    fold_error: float | None = None
    fold_residual: float | None = None
    note: str = ""

    @property
    def best(self) -> float:
        """The fold where located inside the bracket (to 1e-6), else the bracket's midpoint."""
        lo, hi = self.bracket
        if self.fold is not None and lo - 1e-6 <= self.fold <= hi + 1e-6:
            return self.fold
        return self.value


@dataclass(frozen=True)
class Hysteresis(Record):
    """The loop of one scene (module docstring): ``rows`` (n, n - 1), the loading end ``up``, the
    unloading end ``down`` of the (n - 1)-row branch unloaded from ``start_strain``, the Maxwell
    strain and its error (None when the two branches never cross on the overlap), the loop's width
    up - down, the energy the jump at the loading end releases at fixed strain (``gap_up``: U_n -
    U_(n-1) at the bracket's kept end), the first unloading strain with n rows again
    (``rows_back``) and the first back on the loading path (``rejoin``; None: not before the
    floor), and the paths."""

    TUPLES = ("rows",)
    NESTED = {"up": Spinodal, "down": Spinodal, "loading": StrainPath, "unloading": StrainPath}

    name: str
    m: int
    n: int
    rows: tuple
    up: Spinodal
    down: Spinodal | None
    maxwell: float | None
    maxwell_error: float | None
    width: float | None
    gap_up: float
    rows_back: float | None
    rejoin: float | None
    start_strain: float
    loading: StrainPath
    unloading: StrainPath
    wall_s: float


# -- pure functions of the paths -----------------------------------------------------------------
def branch_crossings(strain_a, u_a, strain_b, u_b, decimals=12):
    """Sign changes of u_b - u_a on the strains both branches share (rounded to ``decimals``):
    a list of (eps_lo, eps_hi, du_lo, du_hi), eps_lo < eps_hi neighbours on the shared grid.

    >>> branch_crossings([0.1, 0.2, 0.3], [1.0, 2.0, 3.0], [0.2, 0.3], [2.5, 2.5])
    [(0.2, 0.3, 0.5, -0.5)]
    """
    a = {round(float(e), decimals): float(u) for e, u in zip(strain_a, u_a)}
    b = {round(float(e), decimals): float(u) for e, u in zip(strain_b, u_b)}
    common = sorted(set(a) & set(b))
    du = [b[e] - a[e] for e in common]
    return [(common[i], common[i + 1], du[i], du[i + 1]) for i in range(len(common) - 1)
            if (du[i] < 0.0) != (du[i + 1] < 0.0)]


def grid_crossing(strain, du):
    """The zero of du(eps) (sampled at increasing ``strain``, one sign change) by the cubic through
    the four samples around the sign change (fewer: a lower degree), with an error estimate, the
    distance to the linear interpolation's zero. Returns (eps_0, error).

    >>> e = np.linspace(0.0, 1.0, 11); round(grid_crossing(e, e ** 2 - 0.2)[0], 6)
    0.447214
    """
    x = np.asarray(strain, float)
    y = np.asarray(du, float)
    k = int(np.flatnonzero(np.sign(y[:-1]) != np.sign(y[1:]))[0])
    lin = x[k] - y[k] * (x[k + 1] - x[k]) / (y[k + 1] - y[k])
    sel = slice(max(k - 1, 0), min(k + 3, len(x)))
    xs, ys = x[sel], y[sel]
    if len(xs) < 3:
        return float(lin), float(x[k + 1] - x[k])
    poly = np.polynomial.Polynomial.fit(xs, ys, len(xs) - 1)
    roots = [r.real for r in poly.roots() if abs(r.imag) < 1e-12 and x[k] <= r.real <= x[k + 1]]
    if not roots:
        return float(lin), float(x[k + 1] - x[k])
    best = min(roots, key=lambda r: abs(r - lin))
    return float(best), float(abs(best - lin))


def _spinodal(scene, pos_keep, eps_keep, eps_lost, resolution, law):
    bracket, pos = bisect_jump(scene, pos_keep, eps_keep, eps_lost, resolution=resolution, law=law)
    kept = bracket[1] if eps_lost < eps_keep else bracket[0]
    direction = 1 if eps_lost > eps_keep else -1
    limit = kept + direction * 4 * resolution
    end, why = continued_fold(scene, pos, kept, direction, limit)
    value = 0.5 * (bracket[0] + bracket[1])
    if end is None:
        return Spinodal(bracket, value, note=why)
    return Spinodal(bracket, value, end.strain, end.error, end.residual, note=why)


# -- the loop ------------------------------------------------------------------------------------
def loading_path(scene, after=3):
    """The scene's protocol with positions, stopped ``after`` pushes past the row drop: (the
    scene it ran, the StrainPath, the positions of each point)."""
    sc, state = sweep_for_branches(scene, after=after)
    frames = {f.step: f.pos_n2 for f in state.frames if f.pos_n2 is not None}
    steps = [s for s in state.steps if s.step in frames]
    pts, pos = [], []
    prev = None
    for s in steps:
        p = frames[s.step]
        move = 0.0
        if prev is not None:
            scaled = prev[1].copy()
            scaled[:, 1] *= s.H / prev[0].H
            move = float(np.max(np.hypot(*(p - scaled).T))) / sc.R
        pts.append(PathPoint(float(s.strain), float(s.energy), float(s.piston_force),
                             count_rows(p, sc.R), s.is_minimum, move))
        pos.append(p)
        prev = (s, p)
    return sc, StrainPath("load", float(steps[0].strain), tuple(pts)), pos


def unloading_path(scene, pos_n2, k_start, load, law=None, floor=UNLOAD_FLOOR):
    """Unload the state ``pos_n2`` at strain k_start x strain_step in the protocol's own steps
    (the strains k x strain_step, so its energies compare with the loading StrainPath ``load`` point by
    point) until it is back on the loading path (its rows and its energy to REJOIN_RTOL) or the
    strain reaches ``floor``: (StrainPath, positions)."""
    law = law or Law.from_scene(scene)
    d = scene.strain_step
    s_l, u_l, _, r_l = load.arrays()
    on_load = {round(float(e), 12): (float(u), int(r)) for e, u, r in zip(s_l, u_l, r_l)}
    pos = np.array(pos_n2, float)
    pts, out = [], []
    k = k_start
    while k - 1 >= 1 and (k - 1) * d >= floor - 1e-12:
        eps_from, eps_to = k * d, (k - 1) * d
        pos, energy, piston, is_min, move = relax_at(scene, pos, eps_from, eps_to, law,
                                                     step=30_000 + k)
        rows = count_rows(pos, scene.R)
        pts.append(PathPoint(float(eps_to), energy, piston, rows, is_min, move))
        out.append(pos)
        k -= 1
        ref = on_load.get(round(float(eps_to), 12))
        if ref is not None and rows == r_l[0] and abs(energy - ref[0]) <= REJOIN_RTOL * abs(ref[0]):
            break
    return StrainPath("unload", float(k_start * d), tuple(pts)), out


def rejoin_strain(load, unload):
    """The first unloading strain at which the state is back on the loading path (its rows, its
    energy to REJOIN_RTOL), or None."""
    s_l, u_l, _, r_l = load.arrays()
    on_load = {round(float(e), 12): float(u) for e, u in zip(s_l, u_l)}
    for q in unload.points:
        ref = on_load.get(round(q.strain, 12))
        if ref is not None and q.n_rows == r_l[0] and abs(q.energy - ref) <= REJOIN_RTOL * abs(ref):
            return q.strain
    return None


def maxwell_strain(scene, load_pos, load_path, unload_pos, unload_path, law=None, xtol=1e-9):
    """The strain where U_(n-1) = U_n (module docstring), the first crossing met on unloading
    (the largest strain), of the n-row states of ``load_path`` and the (n-1)-row states of
    ``unload_path`` (the unloading's first run of states with its first point's row count, over
    every branch it passes): (eps_M, error). Between two grid points on one branch each the zero
    is refined by Brent's method (error: its tolerance); where the unloading jumped between the
    two, the grid's zero is kept (error: the grid spacing); (None, None) when the energies do not
    cross."""
    law = law or Law.from_scene(scene)
    sa, ua, _, ra = load_path.arrays()
    sb, ub, _, rb = unload_path.arrays()
    ka = ra == ra[0]
    run = int(np.argmax(rb != rb[0])) if np.any(rb != rb[0]) else len(rb)
    cross = branch_crossings(sa[ka], ua[ka], sb[:run], ub[:run])
    if not cross:
        return None, None
    lo, hi, du_lo, du_hi = cross[-1]
    ia = {round(float(e), 12): i for i, e in enumerate(sa)}
    ib = {round(float(e), 12): i for i, e in enumerate(sb)}
    if unload_path.points[ib[lo]].jumped or load_path.points[ia[hi]].jumped:
        return grid_crossing([lo, hi], [du_lo, du_hi])[0], float(hi - lo)
    pa, pb = load_pos[ia[lo]], unload_pos[ib[hi]]

    def du(eps):
        _, u_a, *_ = relax_at(scene, pa, lo, eps, law, step=40_000)
        _, u_b, *_ = relax_at(scene, pb, hi, eps, law, step=40_001)
        return u_b - u_a
    try:
        root = brentq(du, lo, hi, xtol=xtol)
    except ValueError:  # the relaxed ends disagree in sign with the grid: keep the grid's zero
        e0, err = grid_crossing([lo, hi], [du_lo, du_hi])
        return e0, err
    return float(root), float(xtol)


def hysteresis_loop(scene, *, resolution=DEFAULT_RESOLUTION, start_after=0, after=3,
                    floor=UNLOAD_FLOOR) -> Hysteresis:
    """The loop of ``scene`` (module docstring). The loading path runs ``after`` pushes past the
    row drop; the unloading starts from its ``start_after``-th state past the drop (0: the first
    state with n - 1 rows)."""
    t0 = time.perf_counter()
    with blas_threads(1):
        sc, load, pos = loading_path(scene, after=max(after, start_after + 1))
        law = Law.from_scene(sc)
        _, _, _, rows = load.arrays()
        n_rows = int(rows[0])
        drop = next((i for i in range(len(rows)) if rows[i] < n_rows), None)
        if drop is None:
            raise ValueError(f"scene {sc.name!r}: the rows never drop below {n_rows} up to strain "
                             f"{load.points[-1].strain:.4g}; no loop to unload")
        up = _spinodal(sc, pos[drop - 1], load.points[drop - 1].strain, load.points[drop].strain,
                       resolution, law)
        i0 = min(drop + start_after, len(pos) - 1)
        k0 = int(round(load.points[i0].strain / sc.strain_step))
        rows_after = int(rows[i0])
        unload, upos = unloading_path(sc, pos[i0], k0, load, law, floor)
        first = next((i for i, q in enumerate(unload.points) if q.jumped), None)
        down = None
        if first is not None:
            keep_pos = upos[first - 1] if first > 0 else pos[i0]
            keep_eps = unload.points[first - 1].strain if first > 0 else load.points[i0].strain
            down = _spinodal(sc, keep_pos, keep_eps, unload.points[first].strain, resolution, law)
        load_pre = StrainPath("load", load.start_strain, load.points[:drop])
        eps_m, eps_m_err = maxwell_strain(sc, pos[:drop], load_pre, upos, unload, law)
        # the energy the jump at the loading end releases at fixed strain: U_n at the last
        # strain of the branch (the bracket's kept end) minus the (n-1)-row state there
        _, u_n, *_ = relax_at(sc, pos[drop - 1], load.points[drop - 1].strain, up.bracket[0], law)
        _, u_m, *_ = relax_at(sc, pos[drop], load.points[drop].strain, up.bracket[0], law)
    width = None if down is None else up.best - down.best
    back = next((q.strain for q in unload.points if q.n_rows == n_rows), None)
    return Hysteresis(sc.name, sc.m, sc.n, (n_rows, rows_after), up, down, eps_m, eps_m_err,
                      width, float(u_n - u_m), back, rejoin_strain(load, unload),
                      float(load.points[i0].strain), load, unload, time.perf_counter() - t0)


# -- the study (committed as scans/results/hysteresis.json) --------------------------------------
#: the sizes of the study (n = m - 1), one-point vacancy and perfect lattice
STUDY_SIZES = (10, 14, 20, 28, 40, 57, 80)
STUDY_BASES = ("one-point", "perfect")
RESULT_FILE = "hysteresis.json"


def hysteresis_study(sizes=STUDY_SIZES, bases=STUDY_BASES, progress=None) -> tuple:
    """The loop of every base scene at every size (n = m - 1, seed 0), smallest first;
    ``progress(loop)`` after each."""
    out = []
    for m in sorted(sizes):
        for b in bases:
            loop = hysteresis_loop(named_scene(b, m=m))
            out.append(loop)
            if progress is not None:
                progress(loop)
    return tuple(out)


@dataclass(frozen=True)
class HysteresisStudy(Record):
    """``hysteresis.json``: the loops of the study with the sizes, bases and the code version."""

    NESTED = {"loops": ("tuple", Hysteresis)}
    TUPLES = ("sizes", "bases")

    code_version: str
    sizes: tuple
    bases: tuple
    loops: tuple


def write_hysteresis(folder, sizes=STUDY_SIZES, bases=STUDY_BASES, progress=None) -> tuple:
    """``folder/hysteresis.json``: the study's loops with the code version (atomic write)."""
    loops = hysteresis_study(sizes, bases, progress)
    write_json(Path(folder) / RESULT_FILE,
               HysteresisStudy(code_version(), tuple(sizes), tuple(bases), loops))
    return loops


def read_hysteresis(folder) -> tuple:
    """The loops of ``folder/hysteresis.json`` (empty when it is not there)."""
    data = read_json(Path(folder) / RESULT_FILE)
    return () if data is None else HysteresisStudy.from_json(data).loops
