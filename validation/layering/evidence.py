"""The studies of issue 27 read back from their result files (scans/results, written by
``vacfrac studies``): one frozen :class:`Evidence` holding each study's record, None where its
file is not there. The report's picture (validation.layering.picture), its size-law section and
its study rows (validation.layering.verdicts) read nothing else.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis import glide_angles as GA
from ..record import read_json
from ..stress import passing_range as PR
from ..stress import sectors as SR
from . import box_scale as BS
from . import failure_site as FS
from . import hysteresis as HY
from . import rigidity as RG
from . import split_glide as SG
from .placement import Placement, read_placement

#: the scan tables of the rows on the push size and the contact law (E, alpha)
PUSHES_TABLE, STIFF_TABLE = "pushes", "stiff"


@dataclass(frozen=True, eq=False)
class Evidence:
    """Each study's record (None: its file is missing): ``box_scale`` (EventScale tuple),
    ``loops`` (Hysteresis tuple), ``sites`` (FailureSites), ``placement`` (Placement),
    ``split`` (SplitGlideStudy), ``rigidity`` (RigidityStudy), ``glide`` (GlideAngles),
    ``sectors`` (SectorResiduals), ``passing`` (PassingRange), ``pushes`` and ``stiff`` (the
    rows of those scan tables, JSON as written: validation.scans.table.PointResult's keys)."""

    box_scale: tuple | None = None
    loops: tuple | None = None
    sites: FS.FailureSites | None = None
    placement: Placement | None = None
    split: SG.SplitGlideStudy | None = None
    rigidity: RG.RigidityStudy | None = None
    glide: GA.GlideAngles | None = None
    sectors: SR.SectorResiduals | None = None
    passing: PR.PassingRange | None = None
    pushes: tuple | None = None
    stiff: tuple | None = None

    def scale(self, base, key):
        """The EventScale of ``base`` and event ``key``, or None."""
        return next((s for s in self.box_scale or () if s.base == base and s.key == key), None)

    def loop(self, base, m):
        """The Hysteresis loop of ``base`` at size m (n = m - 1), or None."""
        return next((lp for lp in self.loops or () if lp.name == base and lp.m == m), None)

    def site(self, base, m, n):
        """The FailureSite of ``base`` in the box m x n, or None."""
        sites = () if self.sites is None else self.sites.sites
        return next((s for s in sites if s.name == base and (s.m, s.n) == (m, n)), None)

    def rigidity_of(self, base, m):
        res = () if self.rigidity is None else self.rigidity.results
        return next((r for r in res if r.name == base and r.m == m), None)

    def split_of(self, m):
        res = () if self.split is None else self.split.results
        return next((r for r in res if r.m == m), None)


def _record(folder, name, cls):
    data = read_json(Path(folder) / name)
    return None if data is None else cls.from_json(data)


def _rows(folder, name):
    data = read_json(Path(folder) / f"{name}.json")
    return None if data is None else tuple(data["rows"])


def read_evidence(folder) -> Evidence:
    """The :class:`Evidence` of the result files in ``folder``."""
    folder = Path(folder)
    bs = read_json(folder / BS.RESULT_FILE)
    loops = HY.read_hysteresis(folder)
    return Evidence(
        box_scale=None if bs is None else tuple(BS.EventScale.from_json(x) for x in bs),
        loops=loops or None,
        sites=_record(folder, FS.RESULT_FILE, FS.FailureSites),
        placement=read_placement(folder),
        split=_record(folder, SG.RESULT_FILE, SG.SplitGlideStudy),
        rigidity=_record(folder, RG.RESULT_FILE, RG.RigidityStudy),
        glide=_record(folder, GA.RESULT_FILE, GA.GlideAngles),
        sectors=_record(folder, SR.RESULT_FILE, SR.SectorResiduals),
        passing=_record(folder, PR.RESULT_FILE, PR.PassingRange),
        pushes=_rows(folder, PUSHES_TABLE), stiff=_rows(folder, STIFF_TABLE))
