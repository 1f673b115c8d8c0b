"""The records of the branch study (validation.branches): located special points, continued
branches, the eigenvalue scaling at a fold, one scene's branches and the run of a minimizer without
the minimum check. Frozen, read by attribute, written with ``to_json`` (the cache entry's JSON)
and read back with ``from_json``.

Strains are fractions, energies E R^2, forces E R, eigenvalues E. A :class:`SpecialPoint`'s
``kind`` and ``converged`` are not stored: read back, ``kind`` is the slot's (a fold or the
pitchfork) and ``converged`` None.
"""
from __future__ import annotations

from dataclasses import dataclass

from sim.store.files import json_safe


def _tuple(v):
    return None if v is None else tuple(v)


@dataclass(frozen=True)
class SpecialPoint:
    """A located fold or pitchfork: strain (fraction), error estimate (last Newton correction of
    the strain: the numerical error of the located point, not a model error), energy U, residual
    (largest force), piston force, and what kind of point it is."""

    kind: str
    value: float
    error: float
    energy: float
    residual: float
    piston_force: float
    converged: bool | None

    def to_json(self) -> dict:
        return dict(value=self.value, error=self.error, energy=self.energy, residual=self.residual,
                    piston_force=self.piston_force)

    @classmethod
    def from_json(cls, d, kind="fold"):
        if d is None:
            return None
        return cls(kind, d["value"], d["error"], d["energy"], d["residual"], d["piston_force"],
                   None)


@dataclass(frozen=True)
class BranchPoint:
    """One point of a continued branch: strain, energy, piston force, the lowest Hessian
    eigenvalue (None when not asked for) and the Morse index (None when unknown)."""

    strain: float
    energy: float
    piston_force: float
    lowest_eigenvalue: float | None
    morse_index: int | None

    def to_json(self) -> dict:
        return dict(strain=self.strain, energy=self.energy, piston_force=self.piston_force,
                    lowest_eigenvalue=self.lowest_eigenvalue, morse_index=self.morse_index)

    @classmethod
    def from_json(cls, d):
        return cls(d["strain"], d["energy"], d["piston_force"], d["lowest_eigenvalue"],
                   d["morse_index"])


@dataclass(frozen=True)
class BranchRecord:
    """One continued branch: its points, whether it is the mirror-symmetric branch, the located
    folds on it, and why the continuation stopped."""

    points: tuple
    symmetric: bool
    folds: tuple
    stop_reason: str

    def to_json(self) -> dict:
        return dict(points=[p.to_json() for p in self.points], symmetric=self.symmetric,
                    folds=[f.to_json() for f in self.folds], stop_reason=self.stop_reason)

    @classmethod
    def from_json(cls, d):
        return cls(tuple(BranchPoint.from_json(p) for p in d["points"]), d["symmetric"],
                   tuple(SpecialPoint.from_json(f) for f in d["folds"]), d["stop_reason"])


@dataclass(frozen=True)
class FoldScaling:
    """lambda_min ~ (eps_c - eps)^slope on the stable side of a fold: the fitted ``slope``, its
    standard ``error``, the number of points, and the ``distances`` eps_c - eps and
    ``eigenvalues`` fitted."""

    slope: float
    error: float
    n_points: int
    distances: tuple
    eigenvalues: tuple

    def to_json(self) -> dict:
        return dict(slope=self.slope, error=self.error, n_points=self.n_points,
                    distances=list(self.distances), eigenvalues=list(self.eigenvalues))

    @classmethod
    def from_json(cls, d):
        if d is None:
            return None
        return cls(d["slope"], d["error"], d["n_points"], tuple(d["distances"]),
                   tuple(d["eigenvalues"]))


#: the special points of a scene, each with the kind of point it is
POINT_KINDS = {"fold_stable": "fold", "pitchfork": "pitchfork", "fold_symmetric": "fold"}


@dataclass(frozen=True)
class Branches:
    """The special points and branches of one scene (strains as fractions). ``vanish_pushes``:
    the protocol's pushes (lo, hi) across which the rows dropped; fold_stable is None when no
    fold lies there (the rows then drop continuously along a stable branch, no instability)."""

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

    def point(self, name: str) -> SpecialPoint | None:
        """The special point ``name`` (one of POINT_KINDS)."""
        return getattr(self, name)

    def to_json(self) -> dict:
        j = lambda p: None if p is None else p.to_json()  # noqa: E731
        return dict(scene=self.scene, m=self.m, seed=self.seed, fold_stable=j(self.fold_stable),
                    pitchfork=j(self.pitchfork), fold_symmetric=j(self.fold_symmetric),
                    folds=[f.to_json() for f in self.folds],
                    branches=[b.to_json() for b in self.branches],
                    fold_scaling=j(self.fold_scaling),
                    vanish_pushes=None if self.vanish_pushes is None else list(self.vanish_pushes),
                    wall_s=self.wall_s)

    @classmethod
    def from_json(cls, d) -> Branches:
        return cls(d["scene"], d["m"], d["seed"],
                   *(SpecialPoint.from_json(d[k], kind) for k, kind in POINT_KINDS.items()),
                   tuple(SpecialPoint.from_json(f) for f in d["folds"]),
                   tuple(BranchRecord.from_json(b) for b in d["branches"]),
                   FoldScaling.from_json(d["fold_scaling"]), _tuple(d["vanish_pushes"]),
                   d["wall_s"])


@dataclass(frozen=True)
class UncheckedRun:
    """A minimizer's protocol from the exactly symmetric start without the minimum check
    (validation.branches.unchecked_symmetric_run): the pushes (lo, hi) between which the mirror
    asymmetry first exceeds the threshold, or None; the first energy drop (lo, hi), or None;
    every step (strain, energy, asymmetry); and the scene (``Scene.to_dict()``)."""

    minimizer: str
    left_symmetry: tuple | None
    first_drop: tuple | None
    steps: tuple
    scene: dict

    def to_json(self) -> dict:
        return json_safe(dict(minimizer=self.minimizer, left_symmetry=self.left_symmetry,
                              first_drop=self.first_drop, steps=self.steps, scene=self.scene))

    @classmethod
    def from_json(cls, d) -> UncheckedRun:
        return cls(d["minimizer"], _tuple(d["left_symmetry"]), _tuple(d["first_drop"]),
                   tuple(tuple(s) for s in d["steps"]), d["scene"])


@dataclass(frozen=True)
class Mechanism:
    """The special point (or first push after one) nearest a paper's strain
    (validation.branches.mechanism): its name and strain, the paper's value's relative distance
    from it, whether that is within the tolerance, and every candidate (name -> strain). None
    fields when there is no candidate."""

    candidate: str | None
    value: float | None
    relative_distance: float | None
    explains: bool
    candidates: dict

    def to_json(self) -> dict:
        return dict(candidate=self.candidate, value=self.value,
                    relative_distance=self.relative_distance, explains=self.explains,
                    candidates=dict(self.candidates))

    @classmethod
    def from_json(cls, d) -> Mechanism:
        return cls(d["candidate"], d["value"], d["relative_distance"], d["explains"],
                   dict(d["candidates"]))
