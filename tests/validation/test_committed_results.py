"""Every result file the repository commits stays readable: each JSON file of scans/results and
report/out/bench reads back into its record, key-checked, and writes back to what the file holds;
every scan table's scene keys are those its sweep file builds today (a change of Scene.key or of a
scene's defaults would orphan every stored point and cache entry)."""
import json

import pytest

from tests import REPO
from validation.analysis.glide_angles import GlideAngles
from validation.bench.records import OtherBench, read_bench
from validation.layering.box_scale import EventScale
from validation.layering.failure_site import FailureSites
from validation.layering.hysteresis import HysteresisStudy
from validation.layering.rigidity import RigidityStudy
from validation.layering.split_glide import SplitGlideStudy
from validation.record import plain
from validation.scans.files import load_scan
from validation.scans.table import ScanTable
from validation.scans.size_law import SizeLaw
from validation.stress.passing_range import PassingRange
from validation.stress.sectors import SectorResiduals
from validation.vocabulary import CLAIM_COLUMNS as COLUMNS

RESULTS = REPO / "scans" / "results"
BENCH = REPO / "report" / "out" / "bench"
#: the record of each committed study file of scans/results (the scan tables and claims aside)
STUDIES = {"box-scale.json": None, "failure-sites.json": FailureSites,
           "glide-angles.json": GlideAngles, "hysteresis.json": HysteresisStudy,
           "passing-range.json": PassingRange, "rigidity.json": RigidityStudy,
           "sector-residuals.json": SectorResiduals, "size-law.json": SizeLaw,
           "split-glide.json": SplitGlideStudy}


def _files(folder):
    files = sorted(folder.glob("*.json"))
    assert files, folder
    return files


def _read(path):
    return json.loads(path.read_text())


def test_every_results_file_is_known():
    known = set(STUDIES)
    for p in _files(RESULTS):
        d = _read(p)
        assert p.name in known or p.name.endswith("-claims.json") or "rows" in d, p.name


@pytest.mark.parametrize("path", _files(RESULTS), ids=lambda p: p.name)
def test_result_file_reads_back(path):
    d = _read(path)
    if path.name.endswith("-claims.json"):
        assert d and all({"claim", "verdict"} <= set(row) <= set(COLUMNS) for row in d)
    elif path.name == "box-scale.json":
        assert [EventScale.from_json(x).to_json() for x in d] == d
    elif path.name in STUDIES:
        assert plain(STUDIES[path.name].from_json(d).to_json()) == d
    else:
        assert ScanTable.from_json(d).to_json() == d


@pytest.mark.parametrize("path", [p for p in _files(RESULTS) if "rows" in _read(p)],
                         ids=lambda p: p.name)
def test_scene_keys_unchanged(path):
    """The table's rows are its sweep file's points, in order, by scene key."""
    table = ScanTable.from_json(_read(path))
    sweep = load_scan(REPO / "scans" / f"{table.name}.toml")
    assert [r.scene_key for r in table.rows] == [p.scene.key() for p in sweep.points]


@pytest.mark.parametrize("path", _files(BENCH), ids=lambda p: p.name)
def test_bench_file_reads_back(path):
    d = _read(path)
    rec = read_bench(d)
    assert not isinstance(rec, OtherBench), path.name
    assert plain(rec.to_json()) == d
