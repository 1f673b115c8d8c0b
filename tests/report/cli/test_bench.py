"""No command replaces committed or earlier results unless told to: a ``vacfrac bench`` writer
refuses, before any work and in one line naming the file, to replace a file in the committed
folder (report/out/bench) without --force; an explicit --out is written as asked; a benchmark
whose peer cannot run refuses before any work, naming the peer and ``make peers``;
``vacfrac report --out`` refuses a folder that holds files but no report."""
import hashlib
import sys
from pathlib import Path

import pytest

from report.cli import main
from tests import REPO

BENCH = REPO / "report" / "out" / "bench"

#: each writer, the file it would replace there, and the function doing its work
WRITERS = [
    (["bench", "accuracy"], "accuracy.json", "validation.bench.suite.accuracy.accuracy_benchmark"),
    (["bench", "scaling"], "scaling.json", "validation.bench.suite.scaling.scaling_benchmark"),
    (["bench", "peers", "--repeat", "0"], "peers.json", "validation.bench.peers.benchmark.peers_benchmark"),
    (["bench", "peers", "--m", "100", "--strain-max", "0.03"], "peers-m100-3pct.json",
     "validation.bench.peers.benchmark.peers_benchmark"),
    (["bench", "sizes"], "peers-sizes.json", "validation.bench.peers.sizes.size_summary_from"),
    (["bench", "costs"], "costs.json", "validation.bench.peers.costs.costs_benchmark"),
    (["bench", "slide", "--no-peer"], "slide.json", "validation.bench.peers.slide.slide_benchmark"),
    (["bench", "checkpoint"], "checkpoint.json", "validation.bench.suite.checkpoint.checkpoint_benchmark"),
    (["bench", "all"], "sweep.json", "validation.bench.suite.sweep.sweep_benchmark"),
]


class _Work(Exception):
    """Raised where a benchmark would start its work."""


def _boom(*a, **k):
    raise _Work


@pytest.fixture
def bench_dir(tmp_path, monkeypatch):
    """A copy of the committed report/out/bench standing in for it, and peers that can run."""
    import validation.bench.peers.benchmark
    import report.paths
    d = tmp_path / "bench"
    d.mkdir()
    for p in BENCH.glob("*.json"):
        (d / p.name).write_bytes(p.read_bytes())
    monkeypatch.setattr(report.paths, "BENCH_DIR", d)
    monkeypatch.setattr(validation.bench.peers.benchmark, "unavailable", lambda peers, *a, **k: {})
    return d


def _digests(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in Path(folder).rglob("*") if p.is_file()}


def _patch(monkeypatch, target):
    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(sys.modules[module] if module in sys.modules else __import__(module, fromlist=[name]),
                        name, _boom)


@pytest.mark.parametrize("argv, name, work", WRITERS, ids=[" ".join(w[0]) for w in WRITERS])
def test_a_bench_writer_never_replaces_a_committed_result_unasked(bench_dir, capsys, monkeypatch,
                                                                  tmp_path, argv, name, work):
    _patch(monkeypatch, work)
    before = _digests(bench_dir)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{bench_dir / name} exists" in err[0] and "--force" in err[0], err
    assert _digests(bench_dir) == before
    with pytest.raises(_Work):   # --force: past the check, into the work
        main(argv + ["--force"])
    out = tmp_path / "elsewhere"
    out.mkdir()
    if name != "peers-sizes.json":  # sizes reads the peers files where it writes
        with pytest.raises(_Work):   # an explicit --out: written as asked
            main(argv + ["--out", str(out)])
    assert _digests(bench_dir) == before


@pytest.mark.parametrize("argv", [["bench", "peers", "--repeat", "0", "--force"],
                                  ["bench", "peers", "--peers", "lammps", "--out", "OUT"],
                                  ["bench", "all", "--force"]])
@pytest.mark.parametrize("how", ["no interpreter", "not importable"])
def test_a_benchmark_without_its_peers_refuses_before_any_work(capsys, monkeypatch, tmp_path, argv, how):
    """The issue's case: ``vacfrac bench peers --repeat 0`` with no peer installed wrote
    peers.json down from 8388 lines to 43. Now: one line, exit 2, naming what is missing and
    ``make peers``, nothing run and nothing written."""
    import validation.bench.peers.benchmark
    import report.paths
    stub = tmp_path / "stub"
    for pkg in ("lammps", "jax"):
        (stub / pkg).mkdir(parents=True)
        (stub / pkg / "__init__.py").write_text(f"raise ImportError('{pkg} is not installed here')\n")
    if how == "no interpreter":
        monkeypatch.setenv("VACFRAC_PEERS_PYTHON", str(tmp_path / "no" / "python"))
    else:
        monkeypatch.setenv("VACFRAC_PEERS_PYTHON", sys.executable)
        monkeypatch.setenv("PYTHONPATH", str(stub))
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "peers.json").write_bytes((BENCH / "peers.json").read_bytes())
    monkeypatch.setattr(report.paths, "BENCH_DIR", bench)
    _patch(monkeypatch, "validation.bench.peers.benchmark.peers_benchmark")
    _patch(monkeypatch, "validation.bench.suite.sweep.sweep_benchmark")
    out = tmp_path / "out"
    before = _digests(bench)
    rc = main([str(out) if a == "OUT" else a for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert "make peers" in err[0] and "lammps" in err[0], err[0]
    assert ("no interpreter at" if how == "no interpreter" else "lammps is not installed here") in err[0]
    if "--peers" not in argv:
        assert "jax-md" in err[0]
    assert _digests(bench) == before and not out.exists()


def test_slide_needs_lammps_only_to_time_the_peers_fastest_setting(capsys, monkeypatch, tmp_path):
    import validation.bench.peers.slide
    monkeypatch.setenv("VACFRAC_PEERS_PYTHON", str(tmp_path / "no" / "python"))
    monkeypatch.setattr(validation.bench.peers.slide, "slide_benchmark", _boom)
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(_Work):  # no peers file there: no peer to time, nothing needed
        main(["bench", "slide", "--max-m", "20", "--out", str(out)])
    (out / "peers.json").write_bytes((BENCH / "peers.json").read_bytes())  # fastest: LAMMPS
    assert main(["bench", "slide", "--max-m", "20", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "lammps" in err and "make peers" in err and "--no-peer" in err
    with pytest.raises(_Work):
        main(["bench", "slide", "--max-m", "20", "--out", str(out), "--no-peer"])


def test_report_refuses_an_out_folder_that_holds_no_report(capsys, monkeypatch, tmp_path):
    import report.build
    monkeypatch.setattr(report.build, "build_report", _boom)
    foreign = tmp_path / "docs"
    (foreign / "figures").mkdir(parents=True)
    (foreign / "figures" / "mine.png").write_bytes(b"\x89PNG")
    (foreign / "index.html").write_text("my page")
    before = _digests(foreign)
    assert main(["report", "--quick", "--out", str(foreign)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "holds no vacfrac report" in err[0], err
    assert _digests(foreign) == before
    (tmp_path / "earlier").mkdir()
    (tmp_path / "earlier" / "REPORT.md").write_text("# an earlier report\n")
    for ok in (tmp_path / "earlier", tmp_path / "new", tmp_path / "empty"):
        if ok.name == "empty":
            ok.mkdir()
        with pytest.raises(_Work):
            main(["report", "--quick", "--out", str(ok), "--cache-dir", str(tmp_path / "c")])


def test_every_flag_has_a_checked_range():
    """Every option of the commands of this module's owner takes its value through a type that
    checks it (integer or real in a range, a non-empty path, one of a list, a peers list) or
    through choices; --moduli is parsed (and checked) by theory.anisotropic_summary."""
    from argparse import _StoreAction, _SubParsersAction

    from report.cli import parser
    checked = {"integer", "real", "path", "address", "name", "_peer_list"}
    free = {("theory", "--moduli")}
    unchecked = []

    def walk(ap, name):
        for a in ap._actions:
            if isinstance(a, _SubParsersAction):
                for key, child in a.choices.items():
                    walk(child, f"{name} {key}".strip())
            elif isinstance(a, _StoreAction) and name.split()[0] != "sweep":
                flag = a.option_strings[0] if a.option_strings else a.dest
                ok = a.choices is not None or getattr(a.type, "__name__", None) in checked
                if not ok and (name, flag) not in free:
                    unchecked.append(f"{name} {flag}")
    walk(parser(), "")
    assert not unchecked, unchecked
