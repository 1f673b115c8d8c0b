"""Scenes: a frozen, validated, hashable description of one simulation (geometry, contact law,
vacancies, symmetry-breaking jitter, quasi-static protocol, minimizer and observables).

A scene is validated when it is built: a bad field raises ``ValueError`` naming the field and its
valid range, before any work. ``Scene.key()`` is a stable content hash (sha256 of the canonical
JSON of the fields); it keys the result caches.

The paper's cases are built in by name (:func:`named_scene`); a scene also loads from TOML
(:func:`load_scene_toml`), whose keys are the field names (plus an optional ``base`` naming a
built-in case to start from).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass

from . import lattice

MINIMIZERS = ("newton", "fire", "sd")
OBSERVABLES = ("energy_per_particle", "virial", "positions", "eigenvalues", "piston_force")
STOP_RULES = ("strain_max", "after_drop")
NAMED = ("one-point", "two-point", "three-point", "two-vacancies", "stiff-one-point", "perfect")


def _finite(name, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must be finite and in {lb}{lo}, {hi}{rb}, got {value!r}")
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


@dataclass(frozen=True)
class Scene:
    """One simulation, fully specified. Units: R = E = 1 unless set; strains are fractions.

    Geometry: ``m`` (>= 2) particles in a long row, ``n`` (>= 1) rows, ``first_row_long`` says row 0
    holds m particles (SCENE.md convention). ``vacancies``: removed sites (row k, index j).
    Contact law: exponent ``alpha`` (> 2), ``E`` (> 0), ``nu`` (-1 < nu < 1), radius ``R`` (> 0).
    Symmetry breaking: every particle is displaced by ``jitter`` R times a seeded uniform random
    vector in [-1, 1]^2 (seed ``seed``) before the first push.
    Protocol: pushes of ``strain_step`` (fraction of H0) up to ``strain_max``; with
    ``stop = "after_drop"`` the run ends ``stop_after`` steps after the last energy drop (the
    vacancy's vanishing), or at ``strain_max``.
    Relaxation: ``minimizer`` in {newton, fire, sd}; stop at max force <= ``tol_abs`` (absolute, units
    E R) or <= ``tol_rel`` times the max force at the start of that relaxation (the paper's tau);
    at least one must be set; ``max_iter`` iterations at most; ``step_size`` is the paper's s (sd).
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
    verify: bool = True
    observables: tuple = ()
    allow_unconverged: bool = False

    def __post_init__(self):
        s = object.__setattr__
        if not isinstance(self.name, str):
            raise ValueError(f"name must be a string, got {self.name!r}")
        s(self, "m", _integer("m", self.m, 2))
        s(self, "n", _integer("n", self.n, 1))
        s(self, "alpha", _finite("alpha", self.alpha, 2.0, math.inf, lo_open=True, hi_open=True))
        s(self, "E", _finite("E", self.E, 0.0, math.inf, lo_open=True, hi_open=True))
        s(self, "nu", _finite("nu", self.nu, -1.0, 1.0, lo_open=True, hi_open=True))
        s(self, "R", _finite("R", self.R, 0.0, math.inf, lo_open=True, hi_open=True))
        if not isinstance(self.first_row_long, bool):
            raise ValueError(f"first_row_long must be true or false, got {self.first_row_long!r}")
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
        n_sites = len(lattice.all_sites(self.m, self.n, self.first_row_long))
        if len(vac) >= n_sites:
            raise ValueError(f"vacancies: {len(vac)} vacancies leave no particle ({n_sites} sites)")
        s(self, "vacancies", tuple(sorted(vac)))
        s(self, "jitter", _finite("jitter", self.jitter, 0.0, 0.5))
        s(self, "seed", _integer("seed", self.seed, 0, 2**63 - 1))
        s(self, "strain_step", _finite("strain_step", self.strain_step, 0.0, 0.5, lo_open=True))
        s(self, "strain_max", _finite("strain_max", self.strain_max, 0.0, 0.9, lo_open=True))
        if self.stop not in STOP_RULES:
            raise ValueError(f"stop must be one of {STOP_RULES}, got {self.stop!r}")
        s(self, "stop_after", _integer("stop_after", self.stop_after, 0))
        if self.minimizer not in MINIMIZERS:
            raise ValueError(f"minimizer must be one of {MINIMIZERS}, got {self.minimizer!r}")
        if self.tol_abs is None and self.tol_rel is None:
            raise ValueError("tol_abs and tol_rel: at least one stopping tolerance must be set")
        if self.tol_abs is not None:
            s(self, "tol_abs", _finite("tol_abs", self.tol_abs, 0.0, math.inf, lo_open=True))
        if self.tol_rel is not None:
            s(self, "tol_rel", _finite("tol_rel", self.tol_rel, 0.0, 1.0, lo_open=True, hi_open=True))
        s(self, "max_iter", _integer("max_iter", self.max_iter, 1))
        s(self, "step_size", _finite("step_size", self.step_size, 0.0, 1.0, lo_open=True))
        s(self, "skin", _finite("skin", self.skin, 0.0, 2.0, lo_open=True))
        if not isinstance(self.verify, bool):
            raise ValueError(f"verify must be true or false, got {self.verify!r}")
        if not isinstance(self.allow_unconverged, bool):
            raise ValueError(f"allow_unconverged must be true or false, got {self.allow_unconverged!r}")
        obs = tuple(self.observables) if not isinstance(self.observables, str) else (self.observables,)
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
        return len(lattice.all_sites(self.m, self.n, self.first_row_long)) - len(self.vacancies)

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
        return d

    def key(self) -> str:
        """Stable content hash of the scene (hex sha256 of its canonical JSON), for caches."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:20]


def _vacancy_sites(case: str, m: int, n: int, first_row_long: bool) -> tuple:
    """The vacancy sites of a named case (SCENE.md conventions)."""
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


def named_scene(name: str, m: int | None = None, **overrides) -> Scene:
    """The paper's cases by name: one-point, two-point, three-point, two-vacancies,
    stiff-one-point (alpha = 7/2) and perfect (no vacancy). Default m = 20, n = 19; giving ``m``
    selects the size series n = m - 1. The sweep goes up to 25 % and stops 10 steps after the
    energy drop (the vanishing). Other fields may be overridden.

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


def scene_from_dict(d: dict) -> Scene:
    """Build a scene from a mapping of field names (plus optional ``base``: a built-in case)."""
    d = dict(d)
    fields = {f.name for f in dataclasses.fields(Scene)}
    unknown = sorted(set(d) - fields - {"base"})
    if unknown:
        raise ValueError(f"unknown scene key(s) {unknown}; valid keys: ['base'] + {sorted(fields)}")
    if "vacancies" in d:
        d["vacancies"] = tuple(tuple(v) if not isinstance(v, (int, float)) else v for v in d["vacancies"])
    if "observables" in d:
        d["observables"] = tuple(d["observables"])
    base = d.pop("base", None)
    if base is not None:
        return named_scene(base, **d)
    return Scene(**d)


def load_scene_toml(path) -> Scene:
    """Load a scene from a TOML file whose top-level keys are Scene fields (and ``base``)."""
    with open(path, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not valid TOML: {exc}") from None
    if "scene" in data and isinstance(data["scene"], dict) and len(data) == 1:
        data = data["scene"]
    return scene_from_dict(data)
