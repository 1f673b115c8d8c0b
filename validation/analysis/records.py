"""The records of one scene's analysis (:func:`validation.analysis.scene.analyse_scene`) and of a scene
that failed: frozen, read by attribute, written with ``to_json`` (the cache entry's JSON, the
numbers as computed) and read back with ``from_json``.

Strains are fractions, energies E R^2, times seconds. A record built from a fresh run keeps its
numbers as computed (a NaN asymmetry stays NaN); ``to_json`` makes them JSON-ready
(:func:`sim.store.json_safe`: NaN to None, tuples to lists), as the cache stores them.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

from sim.store import json_safe


@dataclass(frozen=True)
class EventValue:
    """A bisected critical strain: ``value`` = (lo + hi)/2 and its ``bracket`` (lo, hi), the
    event not yet happened at lo and happened at hi."""

    value: float
    bracket: tuple

    def to_json(self) -> dict:
        return {"value": self.value, "bracket": list(self.bracket)}

    @classmethod
    def from_json(cls, d):
        return None if d is None else cls(d["value"], tuple(d["bracket"]))


@dataclass(frozen=True)
class Event(EventValue):
    """An event as validation.analysis.critical finds it: value and bracket, the step at which the sweep
    first saw it, the bisection's number of relaxations, and ``coincides_with`` (the event it is
    read as, e.g. a split within the push that vanishes the vacancy) or None."""

    seen_at_step: int = 0
    bisection_trials: int = 0
    coincides_with: str | None = None

    def to_json(self) -> dict:
        d = dict(super().to_json(), seen_at_step=self.seen_at_step,
                 bisection_trials=self.bisection_trials)
        if self.coincides_with is not None:
            d["coincides_with"] = self.coincides_with
        return d

    @classmethod
    def from_json(cls, d):
        if d is None:
            return None
        return cls(d["value"], tuple(d["bracket"]), d["seen_at_step"], d["bisection_trials"],
                   d.get("coincides_with"))


@dataclass(frozen=True)
class EnergyDrop:
    """A fall of the energy between two recorded steps: the strain after it and its size."""

    strain: float
    drop: float

    def to_json(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class StoryFrame:
    """One story step kept for the figures: step, strain, height H, particle centres ``pos``
    [[x, y], ...] and per-particle energies ``e_n`` (lists, as stored)."""

    step: int
    strain: float
    H: float
    pos: list
    e_n: list

    def to_json(self) -> dict:
        return {"step": self.step, "strain": self.strain, "H": self.H, "pos": self.pos, "e_n": self.e_n}


@dataclass(frozen=True)
class Timing:
    """The analysis's own run time: the sweep, its topological reading, the bisections, in all,
    and the number of recorded steps."""

    run_s: float
    describe_s: float
    critical_s: float
    total_s: float
    n_steps: int

    def to_json(self) -> dict:
        return asdict(self)


#: the summary events, each the bisected event of the same name without its bookkeeping
SUMMARY_EVENTS = ("symmetry_break", "split", "vanish", "instability")


@dataclass(frozen=True, eq=False)
class SceneAnalysis:
    """One scene from sweep to verdict-ready numbers.

    ``scene``: the scene as analysed (``Scene.to_dict()``); ``steps``: one dict per recorded step
    (validation.analysis.topology.describe_sweep: strain, energy, is_minimum, n_rows, ...; the topology keys
    only where positions were recorded); ``events``: name -> :class:`Event` or None for each
    analysed event, ``reconfigurations``: the strains of the jumps before the instability (None
    when the instability was not analysed); ``eps_<event>``: the summary :class:`EventValue` of
    each (None when not seen or not analysed); ``energy_drop``: the drop between the two steps
    around the vanishing (or the instability); ``energy_drops``: every drop of the sweep;
    ``rows_before`` / ``rows_after``: rows at the first and last step; ``fits``:
    validation.analysis.energetics.branch_fits (a dict) or None; ``story``: label -> :class:`StoryFrame`;
    ``all_minima``: every recorded state a verified minimum. Compared by identity (a fresh
    record's steps may hold NaN); compare ``to_json()`` instead."""

    scene: dict
    scene_key: str
    code_version: str
    resolution: float
    steps: tuple
    events: dict
    reconfigurations: tuple | None
    eps_symmetry_break: EventValue | None
    eps_split: EventValue | None
    eps_vanish: EventValue | None
    eps_instability: EventValue | None
    energy_drop: float | None
    energy_drops: tuple
    rows_before: int | None
    rows_after: int | None
    fits: dict | None
    story: dict
    all_minima: bool
    timing: Timing | None = None

    def event_value(self, name: str) -> EventValue | None:
        """The summary value of event ``name`` (one of SUMMARY_EVENTS)."""
        return getattr(self, f"eps_{name}")

    def to_json(self) -> dict:
        events = {k: None if e is None else e.to_json() for k, e in self.events.items()}
        if self.reconfigurations is not None:
            events["reconfigurations"] = list(self.reconfigurations)
        return json_safe(dict(
            scene=self.scene, scene_key=self.scene_key, code_version=self.code_version,
            resolution=self.resolution, steps=list(self.steps), events=events,
            **{f"eps_{k}": None if self.event_value(k) is None else self.event_value(k).to_json()
               for k in SUMMARY_EVENTS},
            energy_drop=self.energy_drop, energy_drops=[d.to_json() for d in self.energy_drops],
            rows_before=self.rows_before, rows_after=self.rows_after, fits=self.fits,
            story={k: s.to_json() for k, s in self.story.items()}, all_minima=self.all_minima,
            timing=None if self.timing is None else self.timing.to_json()))

    @classmethod
    def from_json(cls, d: dict) -> SceneAnalysis:
        ev = dict(d["events"])
        reconf = ev.pop("reconfigurations", None)
        return cls(
            scene=d["scene"], scene_key=d["scene_key"], code_version=d["code_version"],
            resolution=d["resolution"], steps=tuple(d["steps"]),
            events={k: Event.from_json(e) for k, e in ev.items()},
            reconfigurations=None if reconf is None else tuple(reconf),
            **{f"eps_{k}": EventValue.from_json(d[f"eps_{k}"]) for k in SUMMARY_EVENTS},
            energy_drop=d["energy_drop"],
            energy_drops=tuple(EnergyDrop(x["strain"], x["drop"]) for x in d["energy_drops"]),
            rows_before=d["rows_before"], rows_after=d["rows_after"], fits=d["fits"],
            story={k: StoryFrame(**s) for k, s in d["story"].items()}, all_minima=d["all_minima"],
            timing=None if d.get("timing") is None else Timing(**d["timing"]))


@dataclass(frozen=True)
class AnalysisError:
    """A computation that failed: ``error`` (one line: the exception's type and text) and, when
    known, the scene it was for (``Scene.to_dict()``) and its key."""

    error: str
    scene: dict | None = None
    scene_key: str | None = None

    def to_json(self) -> dict:
        d = {"error": self.error}
        if self.scene is not None:
            d.update(scene=self.scene, scene_key=self.scene_key)
        return d

    @classmethod
    def from_json(cls, d: dict) -> AnalysisError:
        return cls(d["error"], d.get("scene"), d.get("scene_key"))


def ok(result) -> bool:
    """A result that was computed and did not fail (not None, not an :class:`AnalysisError`)."""
    return result is not None and not isinstance(result, AnalysisError)
