"""Scenes: a frozen, validated, hashable description of one simulation (geometry, contact law,
vacancies, symmetry-breaking jitter, quasi-static protocol, minimizer and observables).

A scene is validated when it is built: a bad field raises ``ValueError`` naming the field and its
valid range, before any work. ``Scene.key()`` is a stable content hash (sha256 of the canonical
JSON of the fields); it keys the result caches.

The paper's cases are built in by name (:func:`named_scene`); a scene also loads from TOML
(:func:`sim.scene_file.load_scene_toml`), whose keys are the field names (plus an optional ``base`` naming a
built-in case to start from).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass

from . import lattice
from .minimizers.relax_readings import PUSHES, SD_ORDERS, check_readings  # noqa: F401 (the API)

MINIMIZERS = ("newton", "fire", "sd")
OBSERVABLES = ("energy_per_particle", "virial", "positions", "eigenvalues", "piston_force")
STOP_RULES = ("strain_max", "after_drop")
#: where each push starts: every y scaled by H_new / H_old ("affine"), or the previous minimum
#: moved along the branch's tangent dx/deps = -H^-1 dG/deps ("tangent", sim.protocol)
PREDICTORS = ("affine", "tangent")
NAMED = ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point", "perfect")

#: Ranges of the fields that are not plain "> 0" (each with its reason).
#: E, R: any consistent units; the products (forces ~ E R^(alpha - 1/2), energies ~ E R^(alpha + 1/2),
#: their squares in the minimizers) stay far inside the floating-point range.
E_RANGE = (1e-12, 1e12)
R_RANGE = (1e-6, 1e6)
#: alpha: 5/2 is Hertz, 7/2 the paper's stiff law; above 8 the contact forces at the strains of a
#: sweep fall below any tolerance the relaxations can meet.
ALPHA_MAX = 8.0
#: tol_abs, a max force in units of the contact force scale E R^(alpha - 1/2) (``Scene.force_unit``):
#: below 1e-18 it is under the round-off of the force sums, above 1e-5 within a factor ~20 of the
#: contact forces at 1 % strain (an unrelaxed state would pass as relaxed).
TOL_ABS_RANGE = (1e-18, 1e-5)
#: fire_through (units of force_unit): from the tolerances' floor to a max force at which the
#: packing is well past any slide (the Hertz scenes' pushes start at 1e-4 to 1e-2)
FIRE_THROUGH_RANGE = (1e-18, 1e-3)
#: tol_rel, the paper's tau: it explored 1e-3 to 1e-1; above, a relaxation stops unrelaxed.
TOL_REL_RANGE = (1e-12, 0.1)
#: Pushes per sweep (strain_max / strain_step): every step is recorded.
MAX_PUSHES = 10 ** 6
#: Sites per scene, whatever the machine: positions alone take 16 bytes each.
MAX_SITES = 10 ** 8
#: Memory of a sweep per particle (bytes, measured: peak RSS above the interpreter's ~180 MB at
#: N = 14 220 and 39 700 with Newton and verification; the sparse factor grows ~ N log N) and for
#: the minimizers that never factorize (FIRE, sd without verification: positions, forces, pairs).
BYTES_PER_PARTICLE_FACTOR = 30_000
BYTES_PER_PARTICLE_PLAIN = 2_000
BASE_BYTES = 200 * 2 ** 20
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,63}")


def _finite(name, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    try:
        if isinstance(value, (bool, str)):
            raise TypeError
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must be finite and in {lb}{lo:g}, {hi:g}{rb}, got {value!r}")
    return v


def _integer(name, value, lo, hi=None):
    if isinstance(value, bool) or not isinstance(value, int) and not (
            isinstance(value, float) and value.is_integer()):
        raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}")
    return v


def n_sites(m: int, n: int, first_row_long: bool = True) -> int:
    """Sites of the m x n lattice, counted without building them (rows alternate m and m - 1)."""
    long_rows = (n + 1) // 2 if first_row_long else n // 2
    return long_rows * m + (n - long_rows) * (m - 1)


def physical_memory() -> int | None:
    """Bytes of physical memory of this machine, or None if unknown."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _gb(b):
    return f"{b / 2 ** 30:.3g} GB"


@dataclass(frozen=True)
class Scene:
    """One simulation, fully specified. Units: R = E = 1 unless set; strains are fractions.

    Geometry: ``m`` (>= 2) particles in a long row, ``n`` (>= 1) rows, ``first_row_long`` says row 0
    holds m particles. ``vacancies``: removed sites (k, j): row k from the floor (k = 0 at y = R),
    index j from the left wall, long rows at x = R + 2 R j, short ones at x = 2 R + 2 R j, row k at
    y = R + k sqrt(3) R (``sim.lattice.SITE_CONVENTION``); the centre site, at x = W/2 in the
    middle row or the row below, is ``sim.lattice.centre_site`` ((13, 14) for m = 30, n = 29).
    Contact law: exponent ``alpha`` in (2, 8], ``E`` in [1e-12, 1e12], ``nu`` (-1 < nu < 1), radius
    ``R`` in [1e-6, 1e6]; any consistent units (energies scale as E R^(alpha + 1/2), forces as
    ``force_unit`` = E R^(alpha - 1/2), lengths as R: results in these units do not depend on E, R).
    Symmetry breaking: every particle is displaced by ``jitter`` R times a seeded uniform random
    vector in [-1, 1]^2 (seed ``seed``) before the first push.
    Protocol: pushes of ``strain_step`` (fraction of H0) up to ``strain_max``; with
    ``stop = "after_drop"`` the run ends ``stop_after`` steps after the last energy drop (the
    vacancy's vanishing), or at ``strain_max``.
    Relaxation: ``minimizer`` in {newton, fire, sd}; stop at max force <= ``tol_abs`` (in units of
    ``force_unit``, in [1e-18, 1e-5]; ``force_tol_abs`` is the force) or <= ``tol_rel`` (in
    [1e-12, 0.1]) times the max force at the start of that relaxation (the paper's tau);
    at least one must be set; ``max_iter`` iterations at most; ``step_size`` is the paper's s (sd),
    in R, and so is the Verlet ``skin``.
    ``predictor``: the start of each push's relaxation, one of PREDICTORS (sim.protocol).
    ``push``: one of PUSHES, how each push moves the piston and the particles (the start of each
    relaxation; "piston" cannot be combined with predictor "tangent").
    ``sd_order``: one of SD_ORDERS, the order of the sd minimizer's individual sweep (set only
    with minimizer "sd"; "random" draws its permutations from the scene's seed and the step).
    ``fire_through``: None (default: Newton alone), or, with minimizer newton, a max force (units
    of ``force_unit``, in FIRE_THROUGH_RANGE) down to which FIRE slides through the first
    indefinite Hessian of each relaxation (a rearrangement) before Newton finishes
    (:func:`sim.minimizers.newton.newton`): about twice as fast at 1e5 particles, where Newton's slides
    cost a solve a step; it may end in another minimum of a glassy landscape.
    ``verify``: check every recorded state is a minimum (Hessian positive definite) and leave saddles.
    ``observables``: what to record besides energy and strain, a subset of OBSERVABLES.
    ``allow_unconverged``: record and go on instead of stopping with an error.
    """

    name: str = "custom"
    m: int = 20
    n: int = 19
    alpha: float = 2.5
    E: float = 1.0
    nu: float = 1.0 / 3.0
    R: float = 1.0
    vacancies: tuple = ()
    first_row_long: bool = True
    jitter: float = 1e-6
    seed: int = 0
    strain_step: float = 1e-3
    strain_max: float = 0.10
    stop: str = "strain_max"
    stop_after: int = 10
    minimizer: str = "newton"
    tol_abs: float | None = 1e-9
    tol_rel: float | None = None
    max_iter: int = 200000
    step_size: float = 1e-3
    skin: float = 0.3
    predictor: str = "affine"
    push: str = "affine"
    sd_order: str = "index"
    fire_through: float | None = None
    verify: bool = True
    observables: tuple = ()
    allow_unconverged: bool = False

    def __post_init__(self):
        s = object.__setattr__
        if not isinstance(self.name, str) or not NAME_RE.fullmatch(self.name):
            raise ValueError(f"name must be 1 to 64 characters from A-Z a-z 0-9 . _ + - starting "
                             f"with a letter or digit (it names files), got {self.name!r}")
        s(self, "m", _integer("m", self.m, 2, MAX_SITES))
        s(self, "n", _integer("n", self.n, 1, MAX_SITES))
        if not isinstance(self.first_row_long, bool):
            raise ValueError(f"first_row_long must be true or false, got {self.first_row_long!r}")
        sites = n_sites(self.m, self.n, self.first_row_long)
        if sites > MAX_SITES:
            raise ValueError(f"m, n: m={self.m}, n={self.n} make {sites:.3g} sites; valid: at most "
                             f"{MAX_SITES:.0e} sites (m x n)")
        s(self, "alpha", _finite("alpha", self.alpha, 2.0, ALPHA_MAX, lo_open=True))
        s(self, "E", _finite("E", self.E, *E_RANGE))
        s(self, "nu", _finite("nu", self.nu, -1.0, 1.0, lo_open=True, hi_open=True))
        s(self, "R", _finite("R", self.R, *R_RANGE))
        vac = []
        try:
            items = list(self.vacancies)
        except TypeError:
            raise ValueError(f"vacancies must be a list of (row, index) pairs, got {self.vacancies!r}") from None
        for site in items:
            try:
                k, j = site
            except (TypeError, ValueError):
                raise ValueError(f"vacancies: each site must be a (row, index) pair, got {site!r}") from None
            k = _integer("vacancies row k", k, 0)
            j = _integer("vacancies index j", j, 0)
            if not lattice.has_site(k, j, self.m, self.n, self.first_row_long):
                ln = lattice.row_length(min(k, self.n - 1), self.m, self.first_row_long)
                raise ValueError(
                    f"vacancies: site (k={k}, j={j}) is outside the lattice: rows k in [0, {self.n - 1}], "
                    f"indices j in [0, {ln - 1}] for row {min(k, self.n - 1)}")
            if (k, j) in vac:
                raise ValueError(f"vacancies: site (k={k}, j={j}) is listed twice")
            vac.append((k, j))
        if len(vac) >= sites:
            raise ValueError(f"vacancies: {len(vac)} vacancies leave no particle ({sites} sites)")
        s(self, "vacancies", tuple(sorted(vac)))
        s(self, "jitter", _finite("jitter", self.jitter, 0.0, 0.5))
        s(self, "seed", _integer("seed", self.seed, 0, 2**63 - 1))
        s(self, "strain_step", _finite("strain_step", self.strain_step, 0.0, 0.5, lo_open=True))
        s(self, "strain_max", _finite("strain_max", self.strain_max, 0.0, 0.9, lo_open=True))
        if self.strain_step > self.strain_max:
            raise ValueError(f"strain_step must be at most strain_max = {self.strain_max!r}, got "
                             f"{self.strain_step!r}")
        if self.strain_max / self.strain_step > MAX_PUSHES:
            raise ValueError(f"strain_step: strain_max / strain_step must be at most {MAX_PUSHES:.0e} "
                             f"pushes, got {self.strain_max!r} / {self.strain_step!r}")
        if self.stop not in STOP_RULES:
            raise ValueError(f"stop must be one of {STOP_RULES}, got {self.stop!r}")
        s(self, "stop_after", _integer("stop_after", self.stop_after, 0))
        if self.minimizer not in MINIMIZERS:
            raise ValueError(f"minimizer must be one of {MINIMIZERS}, got {self.minimizer!r}")
        if self.tol_abs is None and self.tol_rel is None:
            raise ValueError("tol_abs and tol_rel: at least one stopping tolerance must be set")
        if self.tol_abs is not None:
            s(self, "tol_abs", _finite("tol_abs (units of E R^(alpha - 1/2))", self.tol_abs,
                                       *TOL_ABS_RANGE))
        if self.tol_rel is not None:
            s(self, "tol_rel", _finite("tol_rel", self.tol_rel, *TOL_REL_RANGE))
        s(self, "max_iter", _integer("max_iter", self.max_iter, 1, 10 ** 9))
        s(self, "step_size", _finite("step_size", self.step_size, 0.0, 1.0, lo_open=True))
        s(self, "skin", _finite("skin", self.skin, 0.0, 2.0, lo_open=True))
        if self.predictor not in PREDICTORS:
            raise ValueError(f"predictor must be one of {PREDICTORS}, got {self.predictor!r}")
        check_readings(self.push, self.sd_order, self.predictor, self.minimizer)
        if self.fire_through is not None:
            s(self, "fire_through", _finite("fire_through (units of E R^(alpha - 1/2))",
                                            self.fire_through, *FIRE_THROUGH_RANGE))
            if self.minimizer != "newton":
                raise ValueError(f"fire_through: set only with minimizer = \"newton\" (FIRE slides, "
                                 f"Newton finishes), got minimizer {self.minimizer!r}")
        if not isinstance(self.verify, bool):
            raise ValueError(f"verify must be true or false, got {self.verify!r}")
        if not isinstance(self.allow_unconverged, bool):
            raise ValueError(f"allow_unconverged must be true or false, got {self.allow_unconverged!r}")
        if isinstance(self.observables, str):
            obs = (self.observables,)
        else:
            try:
                obs = tuple(self.observables)
            except TypeError:
                raise ValueError(f"observables must be a list of names from {OBSERVABLES}, got "
                                 f"{self.observables!r}") from None
        for o in obs:
            if o not in OBSERVABLES:
                raise ValueError(f"observables: unknown observable {o!r}; valid: {OBSERVABLES}")
        s(self, "observables", tuple(sorted(set(obs))))

    # -- derived quantities ------------------------------------------------------------------------
    @property
    def W(self) -> float:
        """Box width W = 2 R m."""
        return lattice.box_width(self.m, self.R)

    @property
    def H0(self) -> float:
        """Stress-free height H0 = 2 R + (n - 1) sqrt(3) R."""
        return lattice.stress_free_height(self.n, self.R)

    @property
    def n_particles(self) -> int:
        return n_sites(self.m, self.n, self.first_row_long) - len(self.vacancies)

    @property
    def force_unit(self) -> float:
        """The contact force scale E R^(alpha - 1/2) (a pair overlapping by R pushes with
        ~ this force; E R^2 for Hertz). Exactly 1 at E = R = 1."""
        return self.E * self.R ** (self.alpha - 0.5)

    @property
    def force_tol_abs(self) -> float | None:
        """The absolute max-force tolerance as a force: tol_abs x force_unit (None if unset)."""
        return None if self.tol_abs is None else self.tol_abs * self.force_unit

    @property
    def skin_length(self) -> float:
        """The Verlet skin as a length, skin x R."""
        return self.skin * self.R

    @property
    def step_length(self) -> float:
        """The steepest descent's first move s as a length, step_size x R."""
        return self.step_size * self.R

    def memory_estimate(self) -> int:
        """Bytes a sweep of this scene needs, estimated (see BYTES_PER_PARTICLE_*)."""
        factor = self.minimizer == "newton" or self.verify or "eigenvalues" in self.observables
        per = BYTES_PER_PARTICLE_FACTOR if factor else BYTES_PER_PARTICLE_PLAIN
        return BASE_BYTES + per * self.n_particles

    def check_memory(self, available: int | None = None) -> None:
        """Refuse (ValueError) a scene whose sweep would not fit in ``available`` bytes (default:
        this machine's physical memory), before anything is allocated."""
        available = physical_memory() if available is None else available
        need = self.memory_estimate()
        if available is not None and need > available:
            per = (need - BASE_BYTES) / self.n_particles
            n_max = max(int((available - BASE_BYTES) / per), 0)
            raise ValueError(
                f"m, n: m={self.m}, n={self.n} ({self.n_particles:.3g} particles) need an estimated "
                f"{_gb(need)} of memory, more than this machine's {_gb(available)}; valid: up to "
                f"about {n_max:.2g} particles here ({per / 1000:.0f} kB each with {self.minimizer})")

    def height(self, strain: float) -> float:
        """Piston height H = H0 (1 - eps_y) at strain eps_y."""
        return self.H0 * (1.0 - strain)

    def wants(self, observable: str) -> bool:
        if observable not in OBSERVABLES:
            raise ValueError(f"observable must be one of {OBSERVABLES}, got {observable!r}")
        return observable in self.observables

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["vacancies"] = [list(v) for v in self.vacancies]
        d["observables"] = list(self.observables)
        if d["predictor"] == "affine":  # the default is left out: scene keys from before it stay
            del d["predictor"]
        if d["fire_through"] is None:  # likewise
            del d["fire_through"]
        for name, default in (("push", "affine"), ("sd_order", "index")):  # likewise
            if d[name] == default:
                del d[name]
        return d

    def key(self) -> str:
        """Stable content hash of the scene (hex sha256 of its canonical JSON), for caches."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _vacancy_sites(case: str, m: int, n: int, first_row_long: bool) -> tuple:
    """The vacancy sites of a named case (the paper's cases around the centre site)."""
    if case == "perfect":
        return ()
    k, j = lattice.centre_site(m, n, first_row_long)
    if case in ("one-point", "stiff-one-point"):
        return ((k, j),)
    if case == "two-point":
        return ((k, j), (k, j + 1))
    if case == "three-point":
        return ((k, j), (k, j + 1), lattice.site_above_between(k, j, j + 1, m, n, first_row_long))
    if case == "two-vacancies":
        return ((k, j), (k, j + 4))
    raise ValueError(f"scene name must be one of {NAMED}, got {case!r}")


def named_scene(name: str, /, m: int | None = None, **overrides) -> Scene:
    """The paper's cases by name: one-point, two-point, three-point, two-vacancies,
    stiff-one-point (alpha = 7/2) and perfect (no vacancy). Default m = 20, n = 19; giving ``m``
    selects the size series n = m - 1. The sweep goes up to 25 % and stops 10 steps after the
    energy drop (the vanishing). Other fields may be overridden, ``name`` among them (the case is
    positional only, so a TOML scene's ``base`` and ``name`` both apply).

    >>> s = named_scene("one-point")
    >>> (s.m, s.n, s.vacancies, s.n_particles)
    (20, 19, ((9, 9),), 370)
    """
    if name not in NAMED:
        raise ValueError(f"scene name must be one of {NAMED}, got {name!r}")
    if m is None:
        m_, n_ = 20, 19
    else:
        m_ = _integer("m", m, 2)
        n_ = m_ - 1
    m_ = overrides.pop("m", m_)
    n_ = overrides.pop("n", n_)
    frl = overrides.get("first_row_long", True)
    _integer("m", m_, 2)
    _integer("n", n_, 1)
    base = dict(name=name, m=m_, n=n_, vacancies=_vacancy_sites(name, m_, n_, frl),
                strain_max=0.25, stop="after_drop", stop_after=10)
    if name == "stiff-one-point":
        base["alpha"] = 3.5
    if name == "two-vacancies":  # the second vacancy fissions later: keep going after the first
        base["stop_after"] = 40
    if name == "one-point":  # long enough after the vanishing to see the square belt heal
        base["stop_after"] = 50
    base.update(overrides)
    return Scene(**base)
