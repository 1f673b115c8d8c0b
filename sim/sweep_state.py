"""The records of a quasi-static sweep (:mod:`sim.protocol`): each recorded step (:class:`Step`,
its fields in STEP_FIELDS, the columns of steps.csv), the per-particle data a scene asks for
(:class:`Frame`), everything a checkpoint stores to continue (:class:`SweepState`) and what one
process keeps between steps to save time (:class:`SweepCache`). Units R = E = 1."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .linalg.factor import Factor
from .linalg.sparsity import PatternCache


STEP_FIELDS = ("step", "strain", "H", "energy", "piston_force", "fmax", "n_iter", "n_force_evals",
               "converged", "reason", "is_minimum", "lowest_eigenvalue", "saddle_escapes",
               "n_zero_modes", "wall_s")


@dataclass(frozen=True)
class Step:
    """One recorded state of the sweep (units R = E = 1).

    strain eps_y; H piston height; energy U; piston_force (E R); fmax max residual force;
    n_iter, n_force_evals of the relaxation(s) of this step; converged, reason as in
    :class:`sim.minimizers.minimize.Relaxation`; is_minimum: Hessian positive definite (None if not checked);
    lowest_eigenvalue of the Hessian (None unless the scene asks for "eigenvalues");
    saddle_escapes: how many times a saddle was left along its unstable mode; n_zero_modes: dofs of
    rattlers; wall_s: wall time of this step.
    """

    step: int
    strain: float
    H: float
    energy: float
    piston_force: float
    fmax: float
    n_iter: int
    n_force_evals: int
    converged: bool
    reason: str
    is_minimum: bool | None
    lowest_eigenvalue: float | None
    saddle_escapes: int
    n_zero_modes: int
    wall_s: float


@dataclass(frozen=True)
class Frame:
    """Per-particle data of one step, only what the scene asked for (others None).

    pos_n2 (N, 2); e_n (N,); virial_n22 (N, 2, 2) tension-positive, stress x area (E R^2)."""

    step: int
    pos_n2: np.ndarray | None = None
    e_n: np.ndarray | None = None
    virial_n22: np.ndarray | None = None


@dataclass
class SweepState:
    """Everything needed to continue a sweep (what a checkpoint stores)."""

    step: int
    pos_n2: np.ndarray
    steps: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    mode_v: np.ndarray | None = None
    last_drop: int | None = None
    chord_at: tuple | None = None
    finished: bool = False
    stop_reason: str = ""


@dataclass
class SweepCache:
    """What :func:`run` keeps between the steps of one process: the factor of the last step's
    chord operator and the sparse factorizations' pattern cache. It only saves time: without it
    :func:`chord_factor` rebuilds the same factor from ``SweepState.chord_at``."""

    step: int | None = None
    factor: Factor | None = None
    patterns: PatternCache = field(default_factory=PatternCache)
