"""Placement: does the event strain follow the vacancy or the box?

The one-point vacancy moved off the centre, along its row towards a side wall and across the rows
towards the floor (scans/placement.toml; the rows of m = 20 are scans/layers.toml), each box's
events beside the centred vacancy's and the perfect lattice's of the same box (the aspect map,
scans/aspect.toml). Read from the scan tables' rows (JSON), seed 0 only (the placement scans have
one seed; the layers scan's other seeds give the same events). Strains are fractions, positions
in R (the site's x and y in the stress-free lattice, sim.lattice.site_position).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim.lattice import centre_site, site_position

from ..record import Record, read_json

#: the scan tables read: the placements, the rows at m = 20, the perfect lattice's boxes
TABLES = ("placement", "layers")
PERFECT_TABLE = "aspect"


@dataclass(frozen=True)
class Placed(Record):
    """One placement: the box (m, n), the vacancy's site (row k, index j) and its position (x, y,
    R), whether it is the box's centre site, the split and vanish (value, lo, hi) or None."""

    TUPLES = ("site", "split", "vanish")

    m: int
    n: int
    site: tuple
    x: float
    y: float
    centred: bool
    split: tuple | None
    vanish: tuple | None


@dataclass(frozen=True)
class Placement(Record):
    """The placements (by box, then row, then x) and per box "m x n" the perfect lattice's first
    row drop (value, lo, hi) where the aspect map holds it."""

    NESTED = {"points": ("tuple", Placed)}
    TUPLES = ("perfect",)

    points: tuple
    perfect: dict

    def boxes(self) -> list:
        """The boxes (m, n) held, in order."""
        return sorted({(p.m, p.n) for p in self.points})

    def centre(self, m, n) -> Placed | None:
        return next((p for p in self.points if (p.m, p.n) == (m, n) and p.centred), None)

    def perfect_vanish(self, m, n):
        v = self.perfect.get(f"{m}x{n}")
        return None if v is None else v[0]

    def vanish_span(self, m, n) -> tuple | None:
        """(min, max) of eps_vanish over the box's placements, or None."""
        v = [p.vanish[0] for p in self.points if (p.m, p.n) == (m, n) and p.vanish]
        return (min(v), max(v)) if v else None


def _event(row, key):
    ev = row.get(key)
    if ev is None:
        return None
    return (float(ev["value"]), float(ev["bracket"][0]), float(ev["bracket"][1]))


def placed(row) -> Placed | None:
    """The :class:`Placed` of one scan row (JSON) of a single vacancy at seed 0, else None."""
    p = row["params"]
    vac = p.get("vacancies")
    if p.get("seed", 0) != 0 or not vac or len(vac) != 1:
        return None
    m = int(p.get("m", 20))
    n = int(p.get("n", m - 1))
    k, j = (int(v) for v in vac[0])
    x, y = site_position(k, j, m)
    return Placed(m, n, (k, j), float(x), float(y), (k, j) == tuple(centre_site(m, n)),
                  _event(row, "eps_split"), _event(row, "eps_vanish"))


def placement(rows, perfect_rows=()) -> Placement:
    """The :class:`Placement` of scan rows (JSON) with single vacancies and of the perfect
    lattice's rows (``perfect_rows``: base perfect, any boxes; seed 0 read)."""
    seen, pts = set(), []
    for r in rows:
        pl = placed(r)
        if pl is not None and (pl.m, pl.n, pl.site) not in seen:
            seen.add((pl.m, pl.n, pl.site))
            pts.append(pl)
    pts.sort(key=lambda p: (p.m, p.n, not p.centred, -p.site[0], -p.x))
    boxes = {(p.m, p.n) for p in pts}
    perfect = {}
    for r in perfect_rows:
        p = r["params"]
        m = int(p.get("m", 20))
        n = int(p.get("n", m - 1))
        if p.get("base", r["name"]) == "perfect" and p.get("seed", 0) == 0 and (m, n) in boxes:
            ev = _event(r, "eps_vanish")
            if ev is not None:
                perfect.setdefault(f"{m}x{n}", ev)
    return Placement(tuple(pts), perfect)


def read_placement(folder, tables=TABLES, perfect_table=PERFECT_TABLE) -> Placement | None:
    """The :class:`Placement` of the scan tables in ``folder`` (None when none is there)."""
    rows = []
    for name in tables:
        data = read_json(Path(folder) / f"{name}.json")
        if data is not None:
            rows.extend(data["rows"])
    if not rows:
        return None
    data = read_json(Path(folder) / f"{perfect_table}.json")
    return placement(rows, () if data is None else data["rows"])
