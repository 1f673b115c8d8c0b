"""The paper's numbers against the readings of its relaxation: which runs reproduce each one.

A paper value is explained only by a run that reproduces it (issue 26). Each value carries its
own resolution (:func:`uncertainty`): the half-width of the spread the paper itself gives for
the same measurement, or half its last digit, whichever is larger. Table 1 lists eps_c twice at
tau = s = 0.001 (7 % and 9 %) and twice at s = 0.005 (8 % and 9 %): its values are read as
+-1 %. A run reproduces a value when its event lies within value +- uncertainty; over the jitter
seeds of a reading the count of those that do is the verdict's evidence ("8 of 8 seeds").

The runs are the rows of committed scan records (``scans/results/NAME.json``, written by
``vacfrac sweep --out``): :func:`reading_of` names a row's reading (push, push size, sweep order,
jitter, tau, s), :func:`group_readings` gathers the seeds of each reading, and
:func:`table1_matches` says, for every reading, which of Table 1's numbers it reproduces.
The event of a row is the push it was first seen at (the bracket's upper end, at resolution =
push), the paper's observable; ``event`` picks "eps_vanish" (the rows drop) or "eps_split".
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

from sim.scene import Scene

from ..scans.files import load_scan as load_sweep_file

#: Table 1 as printed (m = 20, n = 19): (tau, s, eps_c) in the order of its rows; tau varied at
#: s = 0.001 (left column), s varied at tau = 0.001 (right column, five rows for three values).
PAPER_TABLE1 = (
    (0.001, 0.001, 0.07), (0.005, 0.001, 0.08), (0.01, 0.001, 0.09), (0.05, 0.001, 0.09),
    (0.1, 0.001, 0.10),
    (0.001, 0.0005, 0.08), (0.001, 0.001, 0.09), (0.001, 0.005, 0.08), (0.001, 0.001, 0.09),
    (0.001, 0.005, 0.09),
)
#: where a row comes from: the tau column (rows 0-4) or the s column (rows 5-9)
TABLE1_COLUMN = ("tau",) * 5 + ("s",) * 5


def uncertainty(value: float, decimals: int, stated: tuple = ()) -> tuple[float, str]:
    """(u, why): the larger of half the last digit of ``value`` as printed with ``decimals``
    decimals (in the same units) and the half-width of the paper's own values ``stated`` for the
    same measurement.

    >>> uncertainty(0.07, 2, (0.07, 0.09))
    (0.01, "the paper's own spread at this setting (7 % to 9 %)")
    >>> uncertainty(0.048, 3)
    (0.0005, 'half its last digit')
    """
    half_digit = 0.5 * 10.0 ** (-decimals)
    spread = 0.5 * (max(stated) - min(stated)) if stated else 0.0
    if spread > half_digit:
        lo, hi = 100 * min(stated), 100 * max(stated)
        return round(spread, 12), f"the paper's own spread at this setting ({lo:g} % to {hi:g} %)"
    return round(half_digit, 12), "half its last digit"


def table1_uncertainty() -> tuple[float, str]:
    """The resolution of every Table 1 value: the widest spread the table gives at one setting
    (7 % and 9 % at tau = s = 0.001), against half its last digit (0.5 %)."""
    by_setting = {}
    for tau, s, v in PAPER_TABLE1:
        by_setting.setdefault((tau, s), []).append(v)
    widest = max(by_setting.values(), key=lambda vs: max(vs) - min(vs))
    return uncertainty(widest[0], 2, tuple(widest))


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's relaxation: how the piston is pushed (``push``), the push size
    (``step``, strain), the sweep order, the jitter (R), tau and s; ``minimizer`` and ``verify``
    say whether it is the paper's descent at all."""

    minimizer: str
    verify: bool
    push: str
    step: float
    sd_order: str
    jitter: float
    tau: float | None
    s: float | None
    m: int
    vacancies: tuple
    alpha: float

    def label(self) -> str:
        if self.minimizer != "sd":
            return (f"{self.minimizer}{', minimum checked' if self.verify else ''}, "
                    f"{self.push} pushes of {100 * self.step:g} %")
        j = "jitter 0" if self.jitter == 0 else f"jitter {self.jitter:g} R"
        ts = "" if self.tau is None else f", tau {self.tau:g}, s {self.s:g}"
        return (f"sd, {self.push} pushes of {100 * self.step:g} %, {self.sd_order} order, {j}"
                f"{ts}{', minimum checked' if self.verify else ''}")


#: every Scene field's default (a scene dict may leave out what it does not set)
SCENE_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Scene)}


def full_scene(scene: dict) -> dict:
    """``scene`` with every Scene field, the defaults where it has none."""
    return {**SCENE_DEFAULTS, **scene}


def reading_of(row: dict, scene: dict) -> Reading:
    """The :class:`Reading` of a scan row whose scene (``Scene.to_dict()`` of the point, or
    part of one: the defaults fill the rest) is ``scene``."""
    scene = full_scene(scene)
    return Reading(minimizer=scene["minimizer"], verify=bool(scene["verify"]),
                   push=scene.get("push", "affine"), step=float(scene["strain_step"]),
                   sd_order=scene.get("sd_order", "index"), jitter=float(scene["jitter"]),
                   tau=scene["tol_rel"] if scene["minimizer"] == "sd" else None,
                   s=scene["step_size"] if scene["minimizer"] == "sd" else None,
                   m=int(scene["m"]), vacancies=tuple(tuple(v) for v in scene["vacancies"]),
                   alpha=float(scene["alpha"]))


def load_record(path) -> dict:
    """A scan record (``vacfrac sweep --out`` writes NAME.json) as a dict."""
    return json.loads(Path(path).read_text(encoding="utf-8"))


def first_push(row: dict, event: str = "eps_vanish") -> float | None:
    """The strain of the first push at which ``event`` was seen in a scan row (the upper end of
    its bracket), or None if never."""
    ev = row.get(event)
    return None if ev is None else float(ev["bracket"][1])


def group_readings(rows, scenes) -> dict:
    """{Reading: [row, ...]}: the rows of each reading (its jitter seeds), ``scenes`` the rows'
    scene dicts in the same order."""
    out = {}
    for row, sc in zip(rows, scenes):
        out.setdefault(reading_of(row, sc), []).append(row)
    return out


@dataclass(frozen=True)
class Match:
    """How one reading's seeds compare with one paper value: the events (strain, None when not
    seen by the end of the sweep), how many lie within the value's uncertainty, and the verdict
    "reproduced" (all), "partly" (some) or "not reproduced" (none)."""

    paper: float
    uncertainty: float
    events: tuple
    n_within: int

    @property
    def verdict(self) -> str:
        n = len(self.events)
        return ("reproduced" if self.n_within == n and n else
                "partly" if self.n_within else "not reproduced")

    def text(self) -> str:
        seen = [e for e in self.events if e is not None]
        rng = ("not seen" if not seen else f"{100 * min(seen):g} %" if min(seen) == max(seen)
               else f"{100 * min(seen):g}-{100 * max(seen):g} %")
        return f"{rng}, {self.n_within} of {len(self.events)} seeds within {100 * self.paper:g} +- {100 * self.uncertainty:g} %"


def match(paper: float, u: float, events) -> Match:
    """The :class:`Match` of ``events`` (strains or None) against ``paper`` +- ``u``."""
    within = sum(1 for e in events if e is not None and abs(e - paper) <= u + 1e-12)
    return Match(paper, u, tuple(events), within)


def table1_matches(record: dict, scenes: list, event: str = "eps_vanish") -> dict:
    """{Reading (tau and s set to None): [(row index of PAPER_TABLE1, Match), ...]} for every
    reading of a Table-1 scan record with ``scenes`` the scene dicts of its rows: each reading's
    runs at the paper's (tau, s) against the printed value there."""
    u, _ = table1_uncertainty()
    groups = group_readings(record["rows"], scenes)
    by_protocol = {}
    for rd, rows in groups.items():
        key = dataclasses.replace(rd, tau=None, s=None)
        by_protocol.setdefault(key, {})[(rd.tau, rd.s)] = [first_push(r, event) for r in rows]
    out = {}
    for key, runs in by_protocol.items():
        rows = []
        for i, (tau, s, v) in enumerate(PAPER_TABLE1):
            got = next((ev for (t, ss), ev in runs.items()
                        if t is not None and math.isclose(t, tau) and math.isclose(ss, s)), None)
            if got is not None:
                rows.append((i, match(v, u, got)))
        out[key] = rows
    return out


def scenes_of(record: dict, sweep_file) -> list:
    """The scene dicts of a scan record's rows, rebuilt from the SWEEP.toml that made it (the
    rows follow its points' order); ValueError if a row's scene key is not its point's."""
    points = load_sweep_file(sweep_file).points
    rows = record["rows"]
    if len(points) != len(rows):
        raise ValueError(f"{sweep_file}: {len(points)} points, the record has {len(rows)} rows")
    out = []
    for p, row in zip(points, rows):
        if p.scene.key() != row["scene_key"]:
            raise ValueError(f"{sweep_file}: point {p.params} has scene key {p.scene.key()}, its "
                             f"row {row['scene_key']}: the record is not this file's")
        out.append(p.scene.to_dict())
    return out


def load_scan(name, scans_dir="scans") -> tuple[dict, list]:
    """(record, scene dicts) of the committed scan ``name``: scans/results/NAME.json and the
    scans/NAME.toml it came from."""
    d = Path(scans_dir)
    record = load_record(d / "results" / f"{name}.json")
    return record, scenes_of(record, d / f"{name}.toml")
