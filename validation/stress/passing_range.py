"""The passing estimate of eps_c as a range over its readings, and what it predicts for larger
vacancies.

The paper's estimate (theory.dislocation.passing): the resolved shear of the box on the glide plane reaches
the passing stress tau_P = K b / (8 pi h) of a dislocation dipole of height h. Its readings:

- the dipole height: h = b (the paper, and the suite so far), or h = sqrt(3) R from the missing
  area of a monovacancy, b h = 2 sqrt(3) R^2 with b = 2 R (h / b = sqrt(3) / 2);
- the energy factor K: the paper's mu / (1 - nu) with the 2D nu = 1/3; the 2D isotropic solid's
  K = mu (1 + nu) (the paper's times 1 - nu^2 = 8/9); the anisotropic packing's K(60 deg) with
  the vacancy far-field tangent, self-consistent in strain (validation.stress.anisotropic); and
  the exact pair field of that solid along the partner's path (same).

The range of the estimate is taken over both heights and the two energy factors of a 2D solid
(isotropic 2D and anisotropic K(60 deg)); the paper's factor and the exact pair field are given
beside it. For a vacancy of n_v sites the missing area is n_v times larger, h = n_v sqrt(3) R (or
n_v b on the paper's reading), and the estimate falls as 1 / n_v (exactly for the isotropic
readings; the anisotropic self-consistent ones are recomputed at each h). It is set against the
measured split and vanishing of the one-, two- and three-point vacancies and of two one-point
vacancies (which the estimate reads as n_v = 1 each) from scan tables.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from sim.contact import Law
from sim.scene import named_scene
from sim.version import code_version
from theory.dislocation.passing import passing_strain

from ..record import Record, read_json, write_json
from .anisotropic import anisotropic_passing, measured_tangents
from .particles import FAR_RADIUS
from .linear_regime import PASSING_STRAINS, relaxed_states, vacancy_centre

#: the dipole heights h / b of a one-point vacancy
HEIGHTS = (("h = b", 1.0), ("h = sqrt(3) R", math.sqrt(3.0) / 2.0))
NU = 1.0 / 3.0
#: the estimates that make the range (a 2D solid's energy factor) and the others given beside it
IN_RANGE = ("isotropic 2D", "anisotropic K(60)")
BESIDE = ("paper mu/(1-nu)", "exact pair field")
#: (base name, n_v read by the estimate) of the scan rows compared
CASES = (("one-point", 1), ("two-point", 2), ("three-point", 3), ("two-vacancies", 1))


def isotropic_estimates(h_over_b, nu=NU) -> dict:
    """The paper's and the 2D isotropic passing strains at dipole height h / b."""
    paper = float(passing_strain(nu, h_over_b))
    return {"paper mu/(1-nu)": paper, "isotropic 2D": paper * (1.0 - nu * nu)}


def packing_tangents(m=20, n=19, strains=PASSING_STRAINS, far_radius=FAR_RADIUS) -> dict:
    """{strain: tangents} of the perfect and the one-point-vacancy lattices along the protocol
    (what validation.stress.linear_regime.anisotropic_passing_strain computes before its estimate), so that the
    estimate can be taken at several heights from one set of relaxations."""
    perfect = named_scene("perfect", m=m, n=n)
    vac = named_scene("one-point", m=m, n=n)
    law = Law.from_scene(vac)
    st_p = {s["strain"]: s for s in relaxed_states(perfect, strains)}
    out = {}
    for sv in relaxed_states(vac, strains):
        centre = vacancy_centre(vac, sv["pos_n2"], sv["H"])
        out[sv["strain"]] = measured_tangents({"perfect": st_p[sv["strain"]], "vacancy": sv}, law,
                                              vac.W, centre, far_radius)
    return out


def anisotropic_estimates(tangents, h_over_b, m=20, n=19) -> dict:
    """The self-consistent anisotropic estimates (vacancy far-field tangent) at h / b."""
    ap = anisotropic_passing(tangents, m, n, h_over_b)
    return {"anisotropic K(60)": ap.value("vacancy", "estimate"),
            "exact pair field": ap.value("vacancy", "pair")}


@dataclass(frozen=True)
class Estimate(Record):
    """The estimates (name -> strain or None) for n_v sites at one height reading."""

    n_v: int
    height: str
    h_over_b: float
    values: dict


@dataclass(frozen=True)
class Measured(Record):
    """A scan's measured events for one case: its base, the n_v the estimate reads, m, and the
    split and vanish strains over the seeds (min, max)."""

    TUPLES = ("split", "vanish")

    base: str
    n_v: int
    m: int
    split: tuple | None
    vanish: tuple | None


@dataclass(frozen=True)
class PassingRange(Record):
    """The estimates per n_v and height, the range of the in-range estimates per n_v (lo, hi),
    and the measured cases."""

    NESTED = {"estimates": ("tuple", Estimate), "measured": ("tuple", Measured)}
    KEYED = {"ranges": int}
    TUPLES = ("ranges",)
    SPARSE = ("code_version",)
    DERIVED = ("in_range", "beside")

    m: int
    n: int
    estimates: tuple
    ranges: dict
    measured: tuple
    code_version: str | None = None

    @property
    def in_range(self) -> tuple:
        """The estimates the range is taken over (IN_RANGE)."""
        return IN_RANGE

    @property
    def beside(self) -> tuple:
        """The estimates given beside the range (BESIDE)."""
        return BESIDE


def measured_cases(rows, cases=CASES) -> tuple:
    """:class:`Measured` per (base, m) of scan rows (JSON) of the cases' bases."""
    by = {}
    for r in rows:
        p = r["params"]
        base = p.get("base", r["name"])
        nv = dict(cases).get(base)
        if nv is None:
            continue
        d = by.setdefault((base, int(p.get("m", 20))), {"split": [], "vanish": []})
        for k in ("split", "vanish"):
            ev = r.get(f"eps_{k}")
            if ev is not None:
                d[k].append(float(ev["value"]))
    out = []
    for (base, m), d in sorted(by.items(), key=lambda kv: (kv[0][1], dict(cases)[kv[0][0]])):
        span = {k: (min(v), max(v)) if v else None for k, v in d.items()}
        out.append(Measured(base, dict(cases)[base], m, span["split"], span["vanish"]))
    return tuple(out)


def passing_range(rows=(), m=20, n=19, n_vs=(1, 2, 3), tangents=None) -> PassingRange:
    """The :class:`PassingRange` (module docstring); ``rows``: scan rows (JSON) with the cases'
    measured events; ``tangents``: from :func:`packing_tangents` (computed when None)."""
    tangents = packing_tangents(m, n) if tangents is None else tangents
    ests, ranges = [], {}
    for nv in n_vs:
        vals = []
        for label, hb in HEIGHTS:
            v = isotropic_estimates(nv * hb) | anisotropic_estimates(tangents, nv * hb, m, n)
            ests.append(Estimate(nv, label, nv * hb, v))
            vals += [v[k] for k in IN_RANGE if v.get(k) is not None]
        ranges[nv] = (min(vals), max(vals)) if vals else None
    return PassingRange(m, n, tuple(ests), ranges, measured_cases(rows))


RESULT_FILE = "passing-range.json"
TABLES = ("vacancy-count",)


def write_passing_range(folder, tables=TABLES, source=None) -> PassingRange:
    """``folder/passing-range.json`` from the scan tables ``tables`` in ``source`` (default
    ``folder``)."""
    rows = []
    for name in tables:
        data = read_json(Path(folder if source is None else source) / f"{name}.json")
        if data is not None:
            rows += data["rows"]
    pr = replace(passing_range(rows), code_version=code_version())
    write_json(Path(folder) / RESULT_FILE, pr)
    return pr
