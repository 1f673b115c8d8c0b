"""The studies of the layering transition (issue 27), one entry each: its name, the result file it
writes, the scan tables it reads, what it computes and how long it takes (2 shared cores), and
its writer. ``vacfrac studies`` (report/cli/studies.py) and ``make studies`` run them into
scans/results, where the report reads them back (validation.layering.evidence).

Every writer is deterministic (seed 0, the scenes' defaults) and writes its file atomically, so
a study interrupted loses nothing already written, and a rerun at the same code version gives
the same numbers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..analysis import glide_angles as GA
from ..stress import passing_range as PR
from ..stress import sectors as SR
from . import box_scale as BS
from . import failure_site as FS
from . import hysteresis as HY
from . import rigidity as RG
from . import split_glide as SG


@dataclass(frozen=True)
class Study:
    """One study: ``run(out, source, progress)`` writes ``out/<file>`` (``source``: the folder
    of the scan tables in ``reads``; ``progress(text)`` after each unit of work where the study
    has several)."""

    name: str
    file: str
    reads: tuple
    what: str
    cost: str
    run: Callable


def _box_scale(out, source, progress):
    BS.write_box_scale(out, source)


def _hysteresis(out, source, progress):
    HY.write_hysteresis(out, progress=lambda lp: progress(
        f"{lp.name} m = {lp.m}: up {100 * lp.up.best:.3f} %, width "
        + ("-" if lp.width is None else f"{100 * lp.width:.3f} %")))


def _failure_sites(out, source, progress):
    FS.write_failure_sites(out, progress=lambda s: progress(
        f"{s.name} {s.m} x {s.n}: first failure at {100 * s.bracket[0]:.4f} %"))


def _split_glide(out, source, progress):
    SG.write_split_glide(out)


def _rigidity(out, source, progress):
    RG.write_rigidity(out)


def _glide_angles(out, source, progress):
    GA.write_glide_angles(out)


def _sectors(out, source, progress):
    SR.write_sector_residuals(out)


def _passing(out, source, progress):
    PR.write_passing_range(out, source=source)


STUDIES = (
    Study("box-scale", BS.RESULT_FILE, BS.TABLES, "exponents against H0 and W apart, the "
          "two-length law", "1 s", _box_scale),
    Study("hysteresis", HY.RESULT_FILE, (), "the layering loop unloaded, its ends and Maxwell "
          "strain, m = 10..80", "~2-8 min", _hysteresis),
    Study("failure-sites", FS.RESULT_FILE, (), "where the perfect and the vacancy lattice first "
          "give way, with snapshots", "~1 min", _failure_sites),
    Study("split-glide", SG.RESULT_FILE, (), "eps_split against its distance threshold, the "
          "coexisting-minima check", "~10 s", _split_glide),
    Study("rigidity", RG.RESULT_FILE, (), "dP/deps either side of the row drop, window errors",
          "~1 min", _rigidity),
    Study("glide-angles", GA.RESULT_FILE, (), "each dislocation's glide angle", "~30 s",
          _glide_angles),
    Study("sector-residuals", SR.RESULT_FILE, (), "Kirsch and the anisotropic hole by "
          "0/30/60/90-degree sectors", "~1 min", _sectors),
    Study("passing-range", PR.RESULT_FILE, PR.TABLES, "the passing estimate over its readings, "
          "its 1/n_v prediction", "~1 min", _passing),
)
NAMES = tuple(s.name for s in STUDIES)


def study(name) -> Study:
    """The :class:`Study` called ``name`` (ValueError listing the names otherwise)."""
    for s in STUDIES:
        if s.name == name:
            return s
    raise ValueError(f"no study {name!r}; the studies are {', '.join(NAMES)}")
