"""The records of one scene's analysis (:func:`validation.analysis.scene.analyse_scene`): frozen, read by attribute, written with ``to_json`` (the cache entry's JSON, the
numbers as computed) and read back with ``from_json``.

Strains are fractions, energies E R^2, times seconds. A record built from a fresh run keeps its
numbers as computed (a NaN asymmetry stays NaN); ``to_json`` makes them JSON-ready
(validation.record: NaN to None, tuples to lists), as the cache stores them.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..record import Record


@dataclass(frozen=True)
class EventValue(Record):
    """A bisected critical strain: ``value`` = (lo + hi)/2 and its ``bracket`` (lo, hi), the
    event not yet happened at lo and happened at hi."""

    TUPLES = ("bracket",)

    value: float
    bracket: tuple


@dataclass(frozen=True)
class Event(EventValue):
    """An event as validation.analysis.critical finds it: value and bracket, the step at which the sweep
    first saw it, the bisection's number of relaxations, and ``coincides_with`` (the event it is
    read as, e.g. a split within the push that vanishes the vacancy) or None."""

    SPARSE = ("coincides_with",)

    seen_at_step: int = 0
    bisection_trials: int = 0
    coincides_with: str | None = None


@dataclass(frozen=True)
class EnergyDrop(Record):
    """A fall of the energy between two recorded steps: the strain after it and its size."""

    strain: float
    drop: float


@dataclass(frozen=True)
class StoryFrame(Record):
    """One story step kept for the figures: step, strain, height H, particle centres ``pos``
    [[x, y], ...] and per-particle energies ``e_n`` (lists, as stored)."""

    step: int
    strain: float
    H: float
    pos: list
    e_n: list


@dataclass(frozen=True)
class Timing(Record):
    """The analysis's own run time: the sweep, its topological reading, the bisections, in all,
    and the number of recorded steps."""

    run_s: float
    describe_s: float
    critical_s: float
    total_s: float
    n_steps: int


@dataclass(frozen=True, eq=False)
class SceneAnalysis(Record):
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

    NESTED = {"events": ("dict", Event), "eps_symmetry_break": EventValue, "eps_split": EventValue,
              "eps_vanish": EventValue, "eps_instability": EventValue,
              "energy_drops": ("tuple", EnergyDrop), "story": ("dict", StoryFrame), "timing": Timing}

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
        """The summary value of event ``name`` (one of validation.vocabulary.EVENTS)."""
        return getattr(self, f"eps_{name}")

    def to_json(self) -> dict:
        """The record's JSON, the reconfigurations kept among the events (as the cache has them)."""
        d = super().to_json()
        reconf = d.pop("reconfigurations")
        if reconf is not None:
            d["events"]["reconfigurations"] = reconf
        return d

    @classmethod
    def _read(cls, name, v):
        if name in ("steps", "reconfigurations") and v is not None:
            return tuple(v)  # the steps stay the dicts they were
        return super()._read(name, v)

    @classmethod
    def from_json(cls, d: dict) -> SceneAnalysis:
        ev = dict(d["events"])
        reconf = ev.pop("reconfigurations", None)
        return super().from_json({**d, "events": ev, "reconfigurations": reconf})
