"""Every ``--json`` of the command line and every JSON file its commands write is valid JSON
(RFC 8259: no NaN, Infinity or -Infinity tokens), read back here by a strict parser; a number
that is not finite becomes null (report.cli.output)."""
import json
import math
import shutil

import numpy as np
import pytest

from report.cli import main
from report.cli.output import dumps
from tests import REPO

TINY = 'm = 4\nn = 3\nstrain_step = 2e-3\nstrain_max = 4e-3\n'
BENCH = REPO / "report" / "out" / "bench"


def _refuse(token):
    raise ValueError(f"not JSON: {token}")


def strict(text):
    """json.loads that refuses NaN, Infinity and -Infinity (Python's json accepts them)."""
    return json.loads(text, parse_constant=_refuse)


def test_strict_parser_refuses_what_python_writes_for_nan():
    for bad in (json.dumps(math.nan), json.dumps([math.inf]), json.dumps({"a": -math.inf})):
        with pytest.raises(ValueError, match="not JSON"):
            strict(bad)


def test_non_finite_numbers_become_null():
    obj = {"a": math.nan, "b": [1.0, math.inf, -math.inf, (2, np.float64(np.nan))],
           "d": np.int64(3), "e": np.float32(0.5), "s": "NaN", "n": None}
    out = strict(dumps(obj))
    assert out == {"a": None, "b": [1.0, None, None, [2, None]], "d": 3, "e": 0.5, "s": "NaN",
                   "n": None}
    assert dumps({"x": 0.1}, indent=1) == json.dumps({"x": 0.1}, indent=1)


def _json_of(capsys, argv):
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return strict(cap.out)


@pytest.mark.parametrize("argv", [
    ["theory", "--json"],
    ["theory", "--json", "--nu", "0.999999", "--h-over-b", "1e-6"],
    ["theory", "--json", "--nu", "-0.999999", "--h-over-b", "1e6"],
    ["theory", "--json", "--moduli", "3,3,1,1"],
    ["theory", "--json", "--moduli", "3e200,3e200,1e200,1e200", "--h-over-b", "1e-6"],
    ["theory", "--json", "--moduli", "1e6,1,0,1"],
], ids=lambda a: " ".join(a[1:]))
def test_theory_json_is_strict(capsys, argv):
    out = _json_of(capsys, argv)
    assert all(v is None or isinstance(v, (str, float, int)) for v in out.values())


def test_a_non_finite_theory_number_prints_as_null(capsys, monkeypatch):
    import theory.summary
    real = theory.summary.theory_numbers
    monkeypatch.setattr(theory.summary, "theory_numbers",
                        lambda **kw: real(**kw) | {"passing_strain": math.inf, "x": math.nan})
    out = _json_of(capsys, ["theory", "--json"])
    assert out["passing_strain"] is None and out["x"] is None


def test_run_validate_branches_json_are_strict(capsys, tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(TINY)
    out = _json_of(capsys, ["run", str(scene), "--out", str(tmp_path / "r"), "--quiet", "--json"])
    assert out["finished"] is True
    strict((tmp_path / "r" / "summary.json").read_text())
    out = _json_of(capsys, ["validate", str(scene), "--json"])
    assert out["eps_vanish"] is None  # not seen in two pushes: null
    out = _json_of(capsys, ["branches", "--scene", "one-point", "--m", "6", "--json"])
    assert out["fold_symmetric"]["value"] == pytest.approx(0.17507688830, abs=1e-9)


def test_bench_json_and_files_are_strict(capsys, tmp_path):
    """The bench subcommands that run in seconds on a small case: their stdout and the files they
    write into an explicit --out. (accuracy takes 3 minutes and peers needs the peers: both write
    through the same report.cli.bench_commands._write.)"""
    shutil.copy(BENCH / "peers.json", tmp_path / "peers.json")
    out = str(tmp_path)
    for argv in (["bench", "sweep", "--m", "4", "--repeat", "1", "--json"],
                 ["bench", "fold", "--m", "8", "--repeat", "1", "--json"],
                 ["bench", "sizes", "--out", out, "--json"],
                 ["bench", "costs", "--max-m", "20", "--out", out, "--json"],
                 ["bench", "slide", "--max-m", "20", "--no-peer", "--out", out, "--json"],
                 ["bench", "scaling", "--max-m", "23", "--big-m", "20", "--no-push", "--out", out,
                  "--json"]):
        assert isinstance(_json_of(capsys, argv), dict)
    written = sorted(p.name for p in tmp_path.glob("*.json"))
    assert written == ["costs.json", "peers-sizes.json", "peers.json", "scaling.json", "slide.json"]
    for p in tmp_path.glob("*.json"):
        strict(p.read_text())


def test_committed_result_files_are_strict():
    """The committed outputs of vacfrac bench and vacfrac report (claims.json, peers.json; and
    timing.json where a build left one, not committed)."""
    files = sorted(BENCH.glob("*.json")) + sorted(BENCH.parent.glob("*.json"))
    assert {"claims.json", "peers.json"} <= {p.name for p in files}
    for p in files:
        strict(p.read_text())
