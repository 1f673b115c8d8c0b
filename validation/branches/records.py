"""The records of the branch study: located and classified special points, continued branches, the
eigenvalue scaling at a fold, one scene's branches and the run of a minimizer without the minimum
check. Frozen, read by attribute, written with ``to_json`` and read back with ``from_json``
losslessly and key-checked (:mod:`.record`).

Strains are fractions, energies E R^2, forces E R, eigenvalues E, lengths R.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..record import Record

#: the kinds of special point (sim.continuation.bifurcation)
KINDS = ("fold", "pitchfork", "branch point")
#: the named special points of a scene, each with its kind
POINT_KINDS = {"fold_stable": "fold", "pitchfork": "pitchfork", "fold_symmetric": "fold"}


@dataclass(frozen=True)
class SpecialPoint(Record):
    """A located fold or pitchfork: its kind, strain (fraction), error estimate (last Newton
    correction of the strain: the numerical error of the located point, not a model error),
    energy U, residual (largest force), piston force, and whether the location converged."""

    kind: str
    value: float
    error: float
    energy: float
    residual: float
    piston_force: float
    converged: bool | None


@dataclass(frozen=True)
class BranchPoint(Record):
    """One point of a continued branch: strain, energy, piston force, the lowest Hessian
    eigenvalue (None when not asked for), the Morse index (None when unknown), the order
    parameter (the amplitude along the primary pitchfork's null vector, R; None without one) and
    ``blocks``: block label -> (negative eigenvalues, lowest eigenvalue) of each isotypic block
    of a symmetric branch (empty elsewhere)."""

    TUPLES = ("blocks",)

    strain: float
    energy: float
    piston_force: float
    lowest_eigenvalue: float | None
    morse_index: int | None
    order_parameter: float | None = None
    blocks: dict | None = None


@dataclass(frozen=True)
class BranchRecord(Record):
    """One continued branch: its points, whether it is the scene's fully symmetric branch, the
    located folds on it, why the continuation stopped, the symmetries its states keep (element
    names), the index in Branches.branch_points of the pitchfork it was switched from
    (``from_point``, JSON key "from"; None for a branch continued from a state) and the tine's
    sign (+1 / -1 along that pitchfork's null vector; None)."""

    NESTED = {"points": ("tuple", BranchPoint), "folds": ("tuple", SpecialPoint)}
    TUPLES = ("symmetry",)
    JSON_KEYS = {"from_point": "from"}

    points: tuple
    symmetric: bool
    folds: tuple
    stop_reason: str
    symmetry: tuple = ()
    from_point: int | None = None
    tine: int | None = None


@dataclass(frozen=True)
class ContactSwitch(Record):
    """Contacts that open or close near a located point: within ``window`` (weighted arclength,
    sim.continuation) on either side along the branch, the contacts (pairs (i, j), or (i, wall)
    with wall one of "floor", "piston", "left", "right") that ``opening`` / ``closing`` lists;
    ``switched`` when any; ``nearest``: the contact nearest tangency at the point and its
    ``nearest_gap`` (R; negative: an overlap)."""

    TUPLES = ("opening", "closing", "nearest")

    switched: bool
    window: float
    opening: tuple
    closing: tuple
    nearest: tuple | None
    nearest_gap: float | None


@dataclass(frozen=True)
class Localisation(Record):
    """Where a null vector v lives: the participation ratio (sum |v_a|^2)^2 / (N sum |v_a|^4)
    (1 / N for one particle, 1 for all alike), the distance of its weight centroid (weights
    |v_a|^2) from the vacancy (or the box centre), the weighted mean distance from it and that
    mean for a uniform mode (the box's), and the centre used (x, y)."""

    TUPLES = ("centre",)

    participation_ratio: float
    centroid_distance: float
    mean_distance: float
    box_mean_distance: float
    centre: tuple


@dataclass(frozen=True)
class NormalForm(Record):
    """A pitchfork's normal form g = c1 mu a + c3 a^3 (sim.continuation.bifurcation): ``slope``
    c1 = d lambda / d eps, ``cubic`` c3, the tines' (eps - eps*) / a^2 it predicts (-c3 / c1) and
    that measured at the first point of each tine, and whether the signs agree."""

    TUPLES = ("measured_ratio",)

    slope: float
    cubic: float
    predicted_ratio: float | None
    measured_ratio: tuple
    agrees: bool | None


@dataclass(frozen=True)
class LocatedPoint(Record):
    """A located, classified special point of the diagram: strain ``value``; ``kind`` (fold,
    pitchfork, branch point); the names of the symmetries it breaks; "supercritical" /
    "subcritical" (pitchforks) or None; the Morse index (before, after) along its branch; the
    contacts switching near it; its null vector's localisation; the location's error, residual
    and convergence; energy and piston force; the index of its branch in Branches.branches; the
    normal form (pitchforks), whether it is a corner of the branch (non-smooth: the
    continuation stepped across it with the state as parameter) and the number of tines
    continued from it (0: not switched; validation.branches.diagram says which are); ``bracket``:
    the numbers of the two points of its branch it lies between."""

    NESTED = {"contact_switch": ContactSwitch, "localisation": Localisation,
              "normal_form": NormalForm}
    TUPLES = ("broken_symmetry", "morse_index", "bracket")

    value: float
    kind: str
    broken_symmetry: tuple
    criticality: str | None
    morse_index: tuple
    contact_switch: ContactSwitch | None
    localisation: Localisation | None
    error: float
    residual: float
    converged: bool
    energy: float
    piston_force: float
    branch: int
    normal_form: NormalForm | None = None
    corner: bool = False
    tines: int = 0
    bracket: tuple = ()

    @property
    def identity(self) -> tuple:
        """The point across branches (a point met on both tines of a pitchfork, or on the stable
        path and a tine, is one point): kind, strain to 1e-9, index change."""
        return (self.kind, round(self.value, 9), tuple(self.morse_index))


def distinct_points(points) -> list:
    """Indices of the located ``points`` that differ (LocatedPoint.identity), first copy of
    each, in order."""
    seen, out = set(), []
    for k, p in enumerate(points):
        if p.identity not in seen:
            seen.add(p.identity)
            out.append(k)
    return out


@dataclass(frozen=True)
class NullMode(Record):
    """The null vector of one located point as a map: ``point`` (index in
    Branches.branch_points), particle positions (N, 2) and the vector per particle (N, 2), both
    rounded to 1e-6 (figure data)."""

    TUPLES = ("positions", "vector")

    point: int
    positions: tuple
    vector: tuple


@dataclass(frozen=True)
class FoldScaling(Record):
    """lambda_min ~ (eps_c - eps)^slope on the stable side of a fold (validation.branches.scaling):
    the fitted ``slope`` and its standard ``error`` (None: fewer than 4 smooth samples), the
    number of points fitted, their ``distances`` eps_c - eps and ``eigenvalues``; ``smooth``:
    whether every stable sample was smooth (no contact switched, no overlap changed by more than
    10 %), ``dropped``: the samples left out, ``switch_distance``: eps_c - eps of the nearest of
    them (None), ``nearest_overlap``: the smallest overlap of a contact at the fold (R);
    ``slope_all``, ``error_all``, ``n_all``: the same fit over every stable sample, smooth or not
    (what a fit blind to the contacts gives: the anomaly the smooth window explains)."""

    TUPLES = ("distances", "eigenvalues")

    slope: float | None
    error: float | None
    n_points: int
    distances: tuple
    eigenvalues: tuple
    smooth: bool = True
    dropped: int = 0
    switch_distance: float | None = None
    nearest_overlap: float | None = None
    slope_all: float | None = None
    error_all: float | None = None
    n_all: int = 0


@dataclass(frozen=True)
class Branches(Record):
    """The special points and branches of one scene (strains as fractions). ``vanish_pushes``:
    the protocol's pushes (lo, hi) across which the rows dropped; fold_stable is None when no
    fold lies there (the rows then drop continuously along a stable branch, no instability).
    ``symmetry``: the scene's symmetries (element names); ``branch_points``: every located
    point of the diagram; ``modes``: the null vectors of the distinct ones as maps; ``closure``: the largest
    distance (R) of a protocol minimum between the pitchfork and the path's first fold after it
    from the stable part of a tine, over the minima a tine reaches (None: not checked or none);
    ``closure_missed``: the minima there no tine reaches; ``closure_window``: (lo, hi) the
    strains between which the minima were compared (None: not checked)."""

    NESTED = {"fold_stable": SpecialPoint, "pitchfork": SpecialPoint,
              "fold_symmetric": SpecialPoint, "folds": ("tuple", SpecialPoint),
              "branches": ("tuple", BranchRecord), "fold_scaling": FoldScaling,
              "branch_points": ("tuple", LocatedPoint), "modes": ("tuple", NullMode)}
    TUPLES = ("vanish_pushes", "symmetry", "closure_window")

    scene: str
    m: int
    seed: int
    fold_stable: SpecialPoint | None
    pitchfork: SpecialPoint | None
    fold_symmetric: SpecialPoint | None
    folds: tuple
    branches: tuple
    fold_scaling: FoldScaling | None
    vanish_pushes: tuple | None
    wall_s: float
    symmetry: tuple = ()
    branch_points: tuple = ()
    modes: tuple = ()
    closure: float | None = None
    closure_missed: int = 0
    closure_window: tuple | None = None

    def point(self, name: str) -> SpecialPoint | None:
        """The special point ``name`` (one of POINT_KINDS)."""
        return getattr(self, name)


@dataclass(frozen=True)
class UncheckedRun(Record):
    """A minimizer's protocol from the exactly symmetric start without the minimum check
    (validation.branches.unchecked_symmetric_run): the pushes (lo, hi) between which the mirror
    asymmetry first exceeds the threshold, or None; the first energy drop (lo, hi), or None;
    every step (strain, energy, asymmetry); and the scene (``Scene.to_dict()``)."""

    TUPLES = ("left_symmetry", "first_drop", "steps")

    minimizer: str
    left_symmetry: tuple | None
    first_drop: tuple | None
    steps: tuple
    scene: dict


@dataclass(frozen=True)
class Mechanism(Record):
    """The special point (or first push after one) nearest a paper's strain
    (validation.branches.mechanism): its name and strain, the paper's value's relative distance
    from it, whether that is within the tolerance, and every candidate (name -> strain). None
    fields when there is no candidate."""

    candidate: str | None
    value: float | None
    relative_distance: float | None
    explains: bool
    candidates: dict
