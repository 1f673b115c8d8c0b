"""validation.bench.records: every committed benchmark file reads back as its record, whose JSON
is the file's, byte for byte as `vacfrac bench` writes it; a file that fits no record is kept as
it is, and a record refuses a file with missing or unknown keys."""
import json

import pytest

from sim.store.files import json_safe
from validation.bench.records import (AccuracyResult, CostsResult, OtherBench, PeersResult,
                                      PeersSizes, ScalingResult, SlideResult, SweepSet, read_bench)
from report.paths import BENCH_DIR

KINDS = {"accuracy": AccuracyResult, "costs": CostsResult, "peers": PeersResult, "peers-m100-3pct": PeersResult,
         "peers-sizes": PeersSizes, "scaling": ScalingResult, "slide": SlideResult, "sweep": SweepSet}


@pytest.mark.parametrize("stem", sorted(KINDS))
def test_committed_bench_file_round_trips(stem):
    path = BENCH_DIR / f"{stem}.json"
    text = path.read_text()
    d = json.loads(text)
    rec = read_bench(d)
    assert type(rec) is KINDS[stem]
    assert rec.to_json() == d
    assert type(rec).from_json(rec.to_json()).to_json() == d
    assert json.dumps(json_safe(rec.to_json()), indent=1, sort_keys=True) + "\n" == text


def test_unknown_files_are_kept_and_records_refuse_other_keys():
    assert read_bench({"benchmark": "new", "x": 1}) == OtherBench({"benchmark": "new", "x": 1})
    assert read_bench([1, 2]).to_json() == [1, 2]
    d = json.loads((BENCH_DIR / "scaling.json").read_text())
    assert isinstance(read_bench({k: v for k, v in d.items() if k != "rows"}), OtherBench)
    with pytest.raises(ValueError, match="missing keys \\['rows'\\]"):
        ScalingResult.from_json({k: v for k, v in d.items() if k != "rows"})
    with pytest.raises(ValueError, match="unknown keys \\['extra'\\]"):
        ScalingResult.from_json(d | {"extra": 1})
    no_push = ScalingResult.from_json({k: v for k, v in d.items() if k != "big_push"})
    assert no_push.big_push is None and "big_push" not in no_push.to_json()
