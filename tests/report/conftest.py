"""Fixtures shared by several test modules."""
import json

import pytest

from report.cli import main
from tests.reference import file_hashes


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """Two quick builds of the report into the same folder with one cache, once per test session
    (tests/report/test_build.py, tests/report/test_pages.py): (out dir, info of build 1, info of build 2,
    REPORT.md after build 1, index.html after build 1, cache dir)."""
    root = tmp_path_factory.mktemp("report")
    out, cache = root / "out", root / "cache"
    args = ["report", "--quick", "--out", str(out), "--cache-dir", str(cache), "--jobs", "2"]
    assert main(args) == 0
    info1 = json.loads((out / "timing.json").read_text())
    md1, html1 = (out / "REPORT.md").read_text(), (out / "index.html").read_text()
    info1["files"] = file_hashes(out)  # every file of the first build, for the warm build to match
    assert main(args) == 0
    info2 = json.loads((out / "timing.json").read_text())
    return out, info1, info2, md1, html1, cache
